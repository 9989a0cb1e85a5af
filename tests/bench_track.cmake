# The performance tracking script (tools/bench_track.py, docs/results.md "Performance tracking"), tested on a
# tiny probe benchmark: it must name a deliberately slowed benchmark and pass an unchanged one. Needs Google
# Benchmark (already required by the benchmarks) and a python3 with Debian's compare.py and scipy.
find_package(benchmark QUIET)
find_program(DUET_PYTHON3 python3)
if(benchmark_FOUND AND DUET_PYTHON3)
  add_executable(duet_bench_probe ${CMAKE_CURRENT_LIST_DIR}/bench_track/probe.cpp)
  target_link_libraries(duet_bench_probe PRIVATE benchmark::benchmark)
  duet_set_warnings(duet_bench_probe)
  add_test(NAME bench_track
           COMMAND ${DUET_PYTHON3} ${CMAKE_CURRENT_LIST_DIR}/bench_track/bench_track_test.py
                   --script ${PROJECT_SOURCE_DIR}/tools/bench_track.py --probe $<TARGET_FILE:duet_bench_probe>
                   --work ${CMAKE_CURRENT_BINARY_DIR}/bench_track_work)
  set_tests_properties(bench_track PROPERTIES TIMEOUT 120)
endif()
