# The installed package works for an outside project: install duet into a scratch prefix, then configure,
# build and run tests/consumer against it with find_package(duet CONFIG REQUIRED).
add_test(NAME consumer_build
  COMMAND ${CMAKE_COMMAND}
    -DDUET_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DDUET_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_build PROPERTIES TIMEOUT 600)
