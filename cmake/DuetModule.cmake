# duet_add_module(<name> DEPS <targets...>): a static library duet_<name> (exported as duet::<name>) built
# from <name>/src/*.cpp with public headers in <name>/include.
function(duet_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                         -Wnon-virtual-dtor -Woverloaded-virtual)
  if(DUET_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(duet_add_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
  if(NOT srcs)
    # A module that is still header-only.
    add_library(duet_${name} INTERFACE)
    set(scope INTERFACE)
  else()
    add_library(duet_${name} STATIC ${srcs})
    set(scope PUBLIC)
    target_link_libraries(duet_${name} PRIVATE ${ARG_PRIVATE_DEPS})
    duet_set_warnings(duet_${name})
  endif()
  add_library(duet::${name} ALIAS duet_${name})
  set_target_properties(duet_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(duet_${name} ${scope}
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(duet_${name} ${scope} ${ARG_DEPS})
  target_compile_features(duet_${name} ${scope} cxx_std_20)
  install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/" DESTINATION include)
endfunction()
