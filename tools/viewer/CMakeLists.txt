# The trajectory viewer template (docs/viewer.md): a node script bundles the viewer and three.js into one
# HTML file with a data placeholder; the duet program fills it with a trajectory at run time.
# Needs node and tools/viewer/node_modules (`npm ci` in tools/viewer); without them the target and the
# browser test are skipped with a message, and nothing else in the build depends on them.

set(DUET_VIEWER_TEMPLATE "${PROJECT_BINARY_DIR}/viewer/viewer_template.html")
set(_viewer_dir "${CMAKE_CURRENT_SOURCE_DIR}")

find_program(DUET_NODE_EXECUTABLE NAMES node nodejs DOC "node.js, for building the trajectory viewer")
if(NOT DUET_NODE_EXECUTABLE)
  message(STATUS "duet viewer: node not found; viewer template not built")
  return()
endif()
if(NOT EXISTS "${_viewer_dir}/node_modules/three/package.json" OR NOT EXISTS "${_viewer_dir}/node_modules/esbuild/package.json")
  message(STATUS "duet viewer: ${_viewer_dir}/node_modules missing (run `npm ci` there); viewer template not built")
  return()
endif()

file(GLOB _viewer_sources CONFIGURE_DEPENDS "${_viewer_dir}/src/*")
add_custom_command(
  OUTPUT "${DUET_VIEWER_TEMPLATE}"
  COMMAND "${DUET_NODE_EXECUTABLE}" "${_viewer_dir}/build.mjs" "${DUET_VIEWER_TEMPLATE}"
  DEPENDS "${_viewer_dir}/build.mjs" "${_viewer_dir}/package-lock.json" ${_viewer_sources}
  WORKING_DIRECTORY "${_viewer_dir}"
  COMMENT "Building the trajectory viewer template"
  VERBATIM)
add_custom_target(duet_viewer ALL DEPENDS "${DUET_VIEWER_TEMPLATE}")
install(FILES "${DUET_VIEWER_TEMPLATE}" DESTINATION share/duet/viewer OPTIONAL)

# Visible to tools/CMakeLists.txt after add_subdirectory(viewer).
set(DUET_VIEWER_TEMPLATE "${DUET_VIEWER_TEMPLATE}" PARENT_SCOPE)
set(DUET_VIEWER_AVAILABLE ON PARENT_SCOPE)

# Browser test: headless Chromium through playwright-core.
set(DUET_CHROMIUM_EXECUTABLE "/usr/bin/chromium" CACHE FILEPATH "Chromium used by the viewer browser test")
if(NOT DUET_BUILD_TESTS)
  return()
endif()
if(NOT EXISTS "${DUET_CHROMIUM_EXECUTABLE}" OR NOT EXISTS "${_viewer_dir}/node_modules/playwright-core/package.json")
  message(STATUS "duet viewer: ${DUET_CHROMIUM_EXECUTABLE} or playwright-core missing; viewer tests (viewer_browser, viewer_demo_plan, viewer_demo_browser) not registered")
  return()
endif()

# tools/ is added before the top level calls enable_testing(), so a test added in this directory would
# be dropped; register the tests in the top-level directory once that directory has been processed.
#   viewer_browser       the browser test on the committed sample data
#   viewer_demo_plan     `duet demo` into <build>/tools/viewer/demo (fixture viewer_demo)
#   viewer_demo_browser  the browser test on the page that run wrote, with its trajectory JSON as the
#                        source of the expected plot series and time span
function(duet_viewer_register_test node script dir out chromium template)
  add_test(NAME viewer_browser
           COMMAND "${node}" "${script}" "${dir}/test/sample_data.json" "${out}/viewer_test.html"
                   --screenshot "${out}/viewer_test.png"
           WORKING_DIRECTORY "${dir}")
  set_tests_properties(viewer_browser PROPERTIES
                       TIMEOUT 90 LABELS viewer RESOURCE_LOCK duet_chromium ENVIRONMENT "DUET_CHROMIUM=${chromium}")
  if(NOT TARGET duet_cli)
    return()
  endif()
  set(demo "${out}/demo")
  add_test(NAME viewer_demo_plan
           COMMAND "${CMAKE_COMMAND}" "-DDUET=$<TARGET_FILE:duet_cli>" "-DOUT=${demo}" "-DTEMPLATE=${template}"
                   -P "${dir}/test/run_demo.cmake")
  set_tests_properties(viewer_demo_plan PROPERTIES TIMEOUT 120 LABELS viewer FIXTURES_SETUP viewer_demo)
  add_test(NAME viewer_demo_browser
           COMMAND "${node}" "${script}" --page "${demo}/trajectory.html" --trajectory "${demo}/trajectory.json"
                   --screenshot "${demo}/viewer_demo.png"
           WORKING_DIRECTORY "${dir}")
  set_tests_properties(viewer_demo_browser PROPERTIES
                       TIMEOUT 90 LABELS viewer FIXTURES_REQUIRED viewer_demo RESOURCE_LOCK duet_chromium
                       ENVIRONMENT "DUET_CHROMIUM=${chromium}")
endfunction()
cmake_language(EVAL CODE
  "cmake_language(DEFER DIRECTORY [[${PROJECT_SOURCE_DIR}]] CALL duet_viewer_register_test
     [[${DUET_NODE_EXECUTABLE}]] [[${_viewer_dir}/test/viewer.test.mjs]] [[${_viewer_dir}]]
     [[${CMAKE_CURRENT_BINARY_DIR}]] [[${DUET_CHROMIUM_EXECUTABLE}]] [[${DUET_VIEWER_TEMPLATE}]])")
