# An outside project that embeds duet through its installed CMake package.
cmake_minimum_required(VERSION 3.22)
project(duet_consumer LANGUAGES CXX)
find_package(duet CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE duet::duet)
