find_package(benchmark REQUIRED)
# benchmarks/bm_*.cpp -> one executable duet_benchmarks with stable benchmark names.
file(GLOB bench_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bm_*.cpp")
if(bench_srcs)
  add_executable(duet_benchmarks ${bench_srcs})
  target_link_libraries(duet_benchmarks PRIVATE duet::duet benchmark::benchmark benchmark::benchmark_main)
  # The test-only FK / Jacobian references (tests/support/fk_reference.hpp), timed beside the model.
  target_include_directories(duet_benchmarks PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(duet_benchmarks PRIVATE DUET_ROBOTS_DIR="${DUET_ROBOTS_DIR}")
  duet_set_warnings(duet_benchmarks)
endif()
