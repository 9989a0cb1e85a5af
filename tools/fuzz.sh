#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) in build-fuzz/ and runs each for a bounded time
# (docs/reliability.md), as many at once as there are cores. Prints executions per second and total executions
# per target; fails when a target finds a crash, a leak, a sanitizer report or a hang (the input is saved under
# build-fuzz/fuzz/artifacts/ and named in the output).
# Usage: tools/fuzz.sh [seconds-per-target] [target...]   (default 60 s; targets: urdf setup scene mesh query)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
shift || true
targets=("$@")
[ "${#targets[@]}" -gt 0 ] || targets=(urdf setup scene mesh query)
build="$here/build-fuzz"
jobs="$(nproc)"
start=$(date +%s)

cxx="$(command -v clang++ || true)"
[ -n "$cxx" ] || { echo "fuzz: clang++ not found (tools/setup.sh installs clang and libclang-rt-dev)" >&2; exit 2; }
cmake -S "$here" -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g" -DDUET_FUZZ=ON -DDUET_WERROR=ON \
      -DDUET_BUILD_TESTS=OFF -DDUET_BUILD_BENCHMARKS=OFF -DDUET_BUILD_TOOLS=OFF >/dev/null
cmake --build "$build" --target "${targets[@]/#/duet_fuzz_}" -j "$jobs"
built=$(date +%s)

fz="$build/fuzz"
mkdir -p "$fz/corpus" "$fz/artifacts" "$fz/logs"
dict_of() {
  case "$1" in
    urdf) echo "$here/fuzz/urdf.dict" ;;
    mesh) echo "$here/fuzz/obj.dict" ;;
    *) echo "$here/fuzz/json.dict" ;;
  esac
}
export ASAN_OPTIONS="abort_on_error=0:detect_leaks=1"
export LSAN_OPTIONS="suppressions=$here/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"

run_one() {
  local t="$1"
  mkdir -p "$fz/corpus/$t"
  # corpus/<t> collects new inputs across runs; seeds/<t> is rebuilt from robots/ at configure time.
  "$fz/duet_fuzz_$t" -max_total_time="$seconds" -timeout=25 -rss_limit_mb=2560 -print_final_stats=1 \
      -dict="$(dict_of "$t")" -artifact_prefix="$fz/artifacts/$t-" "$fz/corpus/$t" "$fz/seeds/$t" \
      >"$fz/logs/$t.log" 2>&1 && echo 0 >"$fz/logs/$t.rc" || echo $? >"$fz/logs/$t.rc"
}

for t in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  rm -f "$fz/logs/$t.rc"
  run_one "$t" &
done
wait

failed=0
printf '%-8s %10s %14s %8s\n' target exec/s executions result
for t in "${targets[@]}"; do
  rc=$(cat "$fz/logs/$t.rc" 2>/dev/null || echo 99)
  log="$fz/logs/$t.log"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  result=ok
  if [ "$rc" -ne 0 ]; then result="FAILED($rc)"; failed=1; fi
  printf '%-8s %10s %14s %8s\n' "$t" "${rate:-?}" "${execs:-?}" "$result"
  if [ "$rc" -ne 0 ]; then
    echo "---- $t: last lines of $log" >&2
    tail -n 40 "$log" >&2
    grep -h "Test unit written to" "$log" >&2 || true
  fi
done
end=$(date +%s)
echo "fuzz: build $(( built - start )) s, fuzzing $(( end - built )) s, total $(( end - start )) s (${seconds} s per target, ${jobs} at a time)"
exit "$failed"
