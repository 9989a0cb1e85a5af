# Sanitizer and fuzzing instrumentation (docs/reliability.md). Included by the top-level CMakeLists.txt before
# any target is defined, so every library, test and fuzz target of the build is instrumented alike.
#
#   DUET_SANITIZE=address,undefined   AddressSanitizer + UndefinedBehaviorSanitizer (gcc or clang)
#   DUET_SANITIZE=thread              ThreadSanitizer
#   DUET_FUZZ=ON                      libFuzzer targets in fuzz/ (clang only); implies address,undefined unless
#                                     DUET_SANITIZE says otherwise
#
# Any UB report aborts (-fno-sanitize-recover=all), so a finding fails the test or the fuzz run instead of
# scrolling past. Third-party libraries (FCL, urdfdom, qhull, libstdc++) stay uninstrumented.

set(DUET_SANITIZE "" CACHE STRING "Sanitizers for the whole build: '', 'address,undefined' or 'thread'")
set_property(CACHE DUET_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")
option(DUET_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

if(DUET_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DUET_FUZZ=ON needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++; "
                        "this build uses ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(DUET_SANITIZE STREQUAL "")
    set(DUET_SANITIZE "address,undefined")
  endif()
endif()

if(NOT DUET_SANITIZE STREQUAL "")
  if(NOT DUET_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "DUET_SANITIZE='${DUET_SANITIZE}': expected 'address,undefined' or 'thread'")
  endif()
  message(STATUS "duet: sanitizers ${DUET_SANITIZE}")
  add_compile_options(-fsanitize=${DUET_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${DUET_SANITIZE})
  # The libraries under fuzzing get coverage instrumentation; only the fuzz executables link libFuzzer's main
  # (fuzz/CMakeLists.txt adds -fsanitize=fuzzer there).
  if(DUET_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()
