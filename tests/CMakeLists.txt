find_package(Catch2 2.13 REQUIRED)

# One Catch2 main and the allocation counter, compiled once and shared by every test executable.
add_library(duet_test_support STATIC support/catch_main.cpp support/alloc_counter.cpp support/test_paths.cpp)
target_include_directories(duet_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(duet_test_support PUBLIC Catch2::Catch2 Eigen3::Eigen)
target_compile_definitions(duet_test_support PRIVATE DUET_ROBOTS_DIR="${DUET_ROBOTS_DIR}"
                           DUET_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DUET_BINARY_DIR="${PROJECT_BINARY_DIR}")

# tests/<module>/*.cpp -> duet_tests_<module>, linked against duet_<module>.
foreach(module kinematics collision trajectory engine tools)
  file(GLOB test_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp")
  if(NOT test_srcs)
    continue()
  endif()
  if(module STREQUAL "tools")
    set(lib duet_engine)
  else()
    set(lib duet_${module})
  endif()
  add_executable(duet_tests_${module} ${test_srcs})
  target_link_libraries(duet_tests_${module} PRIVATE duet_test_support ${lib} nlohmann_json::nlohmann_json)
  duet_set_warnings(duet_tests_${module})
  if(module STREQUAL "engine")
    # Two ctest entries of about equal length (by source file), so that a parallel ctest (CI's 2 cores, the
    # sanitizer builds above all) runs them side by side; hidden tests ([.]) stay out of both.
    set(planning "[#planner_test]~[.],[#route_search_test]~[.],[#path_tightening_test]~[.]")
    add_test(NAME engine_planning COMMAND duet_tests_${module} "-#" "${planning}")
    add_test(NAME engine COMMAND duet_tests_${module} "-#" "~[#planner_test]~[#route_search_test]~[#path_tightening_test]~[.]")
  elseif(module STREQUAL "tools")
    # Path-quality comparisons (many full pipelines, nothing a sanitizer learns more from) are their own ctest
    # entry, which tools/sanitize.sh leaves out.
    add_test(NAME ${module} COMMAND duet_tests_${module} "~[quality]")
    add_test(NAME ${module}_quality COMMAND duet_tests_${module} "[quality]")
  else()
    add_test(NAME ${module} COMMAND duet_tests_${module})
  endif()
endforeach()
# The tools tests run the built duet program.
if(TARGET duet_tests_tools AND TARGET duet_cli)
  add_dependencies(duet_tests_tools duet_cli)
endif()

# Per-test-directory CMake fragments (consumer build, CLI tests, ...).
file(GLOB extra_cmake CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cmake")
foreach(f ${extra_cmake})
  include(${f})
endforeach()
