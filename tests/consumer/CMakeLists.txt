# An outside project that embeds duet through its installed CMake package. The robot data comes from the
# package's duet_ROBOTS_DIR, as it would for a controller: a wrong directory there fails this test.
cmake_minimum_required(VERSION 3.22)
project(duet_consumer LANGUAGES CXX)
find_package(duet CONFIG REQUIRED)
if(NOT IS_ABSOLUTE "${duet_ROBOTS_DIR}" OR NOT EXISTS "${duet_ROBOTS_DIR}/setups/dual_ur5.json")
  message(FATAL_ERROR "duet_ROBOTS_DIR from the installed package is not the installed robot data: '${duet_ROBOTS_DIR}'")
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE duet::duet)
target_compile_definitions(consumer PRIVATE CONSUMER_ROBOTS_DIR="${duet_ROBOTS_DIR}")
