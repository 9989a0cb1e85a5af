#!/usr/bin/env bash
# Runs the test suite under sanitizers (docs/reliability.md), each in its own build directory:
#   asan  every test executable under AddressSanitizer + UndefinedBehaviorSanitizer (gcc), build-asan/
#   tsan  the multi-threaded tests (parallel planners, cancellation, shared trees and worlds) under
#         ThreadSanitizer (gcc), build-tsan/
# Any report fails the run: UB does not recover, ASan/TSan halt on the first error.
# Usage: tools/sanitize.sh [asan|tsan|all]   (default all)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
what="${1:-all}"
jobs="$(nproc)"

# Asserts stay on (no NDEBUG) and -O1 keeps the build and the tests quick enough for CI.
common=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g" -DDUET_WERROR=ON
        -DDUET_BUILD_BENCHMARKS=OFF)
# The tools tests run the duet program (bad-input matrix), so it is built and instrumented too.
test_targets=(duet_tests_kinematics duet_tests_collision duet_tests_trajectory duet_tests_engine duet_tests_tools duet_cli)

# Catch2 test specs of the multi-threaded tests (OR of tags and name patterns).
tsan_engine_spec='[threads],*thread*,*cancel*'
tsan_collision_spec='*thread*'

export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$here/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"

stamp() { date +%s; }

run_asan() {
  local b="$here/build-asan" t0
  t0=$(stamp)
  cmake -S "$here" -B "$b" "${common[@]}" -DDUET_SANITIZE=address,undefined >/dev/null
  cmake --build "$b" --target "${test_targets[@]}" -j "$jobs"
  # consumer_build installs and builds an outside project (a packaging check, nothing to instrument);
  # the viewer browser tests are JavaScript in Chromium and bench_track a Python script over an uninstrumented
  # probe (nothing to instrument; viewer_demo_plan, which runs the instrumented duet program, stays);
  # tools_quality compares path lengths over many full pipelines (the same code paths as the tools suite).
  ctest --test-dir "$b" --output-on-failure -j "$jobs" -E '^(consumer_build|bench_track|tools_quality|viewer_browser|viewer_.*_browser)$'
  echo "sanitize: asan+ubsan passed in $(( $(stamp) - t0 )) s"
}

run_tsan() {
  local b="$here/build-tsan" t0
  t0=$(stamp)
  cmake -S "$here" -B "$b" "${common[@]}" -DDUET_BUILD_TOOLS=OFF -DDUET_SANITIZE=thread >/dev/null
  cmake --build "$b" --target duet_tests_engine duet_tests_collision -j "$jobs"
  "$b/tests/duet_tests_engine" "$tsan_engine_spec"
  "$b/tests/duet_tests_collision" "$tsan_collision_spec"
  echo "sanitize: tsan passed in $(( $(stamp) - t0 )) s"
}

start=$(stamp)
case "$what" in
  asan) run_asan ;;
  tsan) run_tsan ;;
  all) run_asan; run_tsan ;;
  *) echo "usage: tools/sanitize.sh [asan|tsan|all]" >&2; exit 2 ;;
esac
echo "sanitize: total $(( $(stamp) - start )) s"
