# libFuzzer targets for every loader of external data (docs/reliability.md). Built only with -DDUET_FUZZ=ON
# and clang; tools/fuzz.sh configures, builds and runs them. The libraries are instrumented by
# cmake/DuetSanitizers.cmake (ASan + UBSan + coverage); only these executables link libFuzzer's main.
#
# Seed corpora are assembled at configure time from robots/ into <build>/fuzz/seeds/<target>/ (plus the
# hand-written seeds in fuzz/seeds/). The URDF target's input starts with a "<base_link> <tip_link>" line,
# taken from the setups that use each URDF.

set(_robots "${DUET_ROBOTS_DIR}")
set(_seeds "${CMAKE_CURRENT_BINARY_DIR}/seeds")
file(REMOVE_RECURSE "${_seeds}")

function(duet_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(duet_fuzz_${name} ${name}_fuzz.cpp)
  target_link_libraries(duet_fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(duet_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(duet_fuzz_${name} PRIVATE DUET_ROBOTS_DIR="${_robots}")
  duet_set_warnings(duet_fuzz_${name})
  set_target_properties(duet_fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fuzz")
  file(MAKE_DIRECTORY "${_seeds}/${name}")
endfunction()

duet_fuzz_target(urdf LIBS duet_kinematics)
duet_fuzz_target(setup LIBS duet_kinematics)
duet_fuzz_target(scene LIBS duet_collision)
duet_fuzz_target(mesh LIBS duet_collision)
duet_fuzz_target(query LIBS duet_engine nlohmann_json::nlohmann_json)

# urdf: every (URDF, base, tip) chain a shipped setup uses; URDFs no setup uses get the chain of a setup URDF
# with the same link names (iiwa14_primitive shares iiwa14_convex's).
file(GLOB _setups "${_robots}/setups/*.json")
set(_chains "")
foreach(setup ${_setups})
  file(READ "${setup}" _json)
  foreach(arm left right)
    string(JSON _urdf GET "${_json}" arms ${arm} urdf)
    string(JSON _base GET "${_json}" arms ${arm} base_link)
    string(JSON _tip GET "${_json}" arms ${arm} ee_link)
    get_filename_component(_urdf_name "${_urdf}" NAME)
    list(APPEND _chains "${_urdf_name}|${_base}|${_tip}")
  endforeach()
endforeach()
list(REMOVE_DUPLICATES _chains)
file(GLOB _urdfs "${_robots}/urdf/*.urdf")
foreach(urdf ${_urdfs})
  get_filename_component(_urdf_name "${urdf}" NAME)
  file(READ "${urdf}" _xml)
  set(_found FALSE)
  foreach(chain ${_chains})
    string(REPLACE "|" ";" _parts "${chain}")
    list(GET _parts 0 _n)
    list(GET _parts 1 _base)
    list(GET _parts 2 _tip)
    if(_n STREQUAL _urdf_name OR (NOT _found AND _xml MATCHES "<link name=\"${_base}\"" AND _xml MATCHES "<link name=\"${_tip}\""))
      file(WRITE "${_seeds}/urdf/${_urdf_name}-${_tip}.txt" "${_base} ${_tip}\n${_xml}")
      set(_found TRUE)
    endif()
  endforeach()
endforeach()

# setup, scene, mesh, query: the shipped files (queries: the single queries, not the bench query sets).
file(COPY ${_setups} DESTINATION "${_seeds}/setup")
file(GLOB _scenes "${_robots}/scenes/*.json" "${CMAKE_CURRENT_SOURCE_DIR}/seeds/scene_*.json")
file(COPY ${_scenes} DESTINATION "${_seeds}/scene")
file(GLOB_RECURSE _meshes "${_robots}/meshes/*.obj")
file(COPY ${_meshes} DESTINATION "${_seeds}/mesh")
file(GLOB _queries "${_robots}/queries/demo_*.json" "${_robots}/queries/iiwa_*.json"
     "${CMAKE_CURRENT_SOURCE_DIR}/seeds/query_*.json")
file(COPY ${_queries} DESTINATION "${_seeds}/query")
