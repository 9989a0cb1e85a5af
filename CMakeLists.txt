cmake_minimum_required(VERSION 3.22)
project(duet VERSION 0.1.0 DESCRIPTION "Fast coordinated bimanual motion planning with hard constraints"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DUET_WERROR "Treat warnings as errors (CI)" OFF)
option(DUET_BUILD_TESTS "Build the Catch2 test suite" ON)
option(DUET_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(DUET_BUILD_TOOLS "Build the duet command-line program" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(DuetModule)
include(DuetSanitizers)  # DUET_SANITIZE, DUET_FUZZ (docs/reliability.md)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
find_package(Qhull REQUIRED)

# Absolute path of the shipped robot data, so tests and tools find it from any working directory.
set(DUET_ROBOTS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/robots")

add_subdirectory(kinematics)
add_subdirectory(collision)
add_subdirectory(trajectory)
add_subdirectory(engine)

add_library(duet_duet INTERFACE)
set_target_properties(duet_duet PROPERTIES EXPORT_NAME duet)
target_link_libraries(duet_duet INTERFACE duet_kinematics duet_collision duet_trajectory duet_engine)
add_library(duet::duet ALIAS duet_duet)

if(DUET_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(DUET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DUET_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(DUET_FUZZ)
  add_subdirectory(fuzz)
endif()

include(DuetInstall)
