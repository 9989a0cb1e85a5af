#!/usr/bin/env bash
# Runs the independent trajectory checker (../shared/verify: KDL + FCL, no duet code) on what duet exports:
# every committed query, the demo, and every verified run of the quick benchmarks (each platform cell, the iiwa
# shelves). Builds the checker out of tree first. Exits non-zero when any trajectory fails a check.
# Usage: tools/verify_exports.sh [build-dir] [verify-source-dir]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
vsrc="${2:-$here/../shared/verify}"
duet="$build/bin/duet"
if [ ! -f "$vsrc/CMakeLists.txt" ]; then
  echo "verify_exports: no checker at $vsrc" >&2
  exit 2
fi
cmake -S "$vsrc" -B "$build/verify" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build/verify" -j "$(nproc)" >/dev/null
checker="$build/verify/verify_traj"
specs="$vsrc/specs"
out="$build/verify_exports"
rm -rf "$out"
mkdir -p "$out/queries" "$out/platforms" "$out/iiwa"

# The committed queries and the demo, as a user runs them.
for q in "$here"/robots/queries/iiwa_*.json "$here"/robots/queries/demo_tray.json; do
  name="$(basename "$q" .json)"
  "$duet" plan "$q" --out "$out/queries/$name" >"$out/queries/$name.log" 2>&1 || {
    cat "$out/queries/$name.log" >&2
    echo "verify_exports: duet plan $q did not verify" >&2
    exit 1
  }
done
# The quick benchmarks, writing every verified duet trajectory.
"$duet" bench iiwa-shelves --quick --trajectories "$out/iiwa" >"$out/iiwa.md" 2>"$out/iiwa.log"
"$duet" bench platforms --quick --threads 2 --time-limit 5 --trajectories "$out/platforms" >"$out/platforms.md" \
  2>"$out/platforms.log"

spec_of() {  # trajectory file -> spec file
  local base
  base="$(basename "$1" .csv)"
  case "$base" in
    iiwa_shelves__*|iiwa_*) echo "$specs/iiwa_shelves.json" ;;
    demo_tray) echo "$specs/dual_gen3_sparse_T2.json" ;;
    *) echo "$specs/${base%%__*}.json" ;;
  esac
}

checked=0
failed=0
declare -A per_spec=()
check() {  # csv spec label
  local rc=0
  "$checker" --spec "$2" --traj "$1" --pos-tol 1e-10 --rot-tol 1e-10 --quiet >"${1%.csv}.report.json" 2>&1 || rc=$?
  checked=$((checked + 1))
  per_spec[$(basename "$2" .json)]=1
  if [ "$rc" -ne 0 ]; then
    failed=$((failed + 1))
    echo "verify_exports: FAIL ($rc) $3 against $(basename "$2")" >&2
    "$checker" --spec "$2" --traj "$1" --pos-tol 1e-10 --rot-tol 1e-10 2>&1 >/dev/null | grep -E "FAIL|first" >&2 || true
  fi
}
for d in "$out"/queries/*/; do
  name="$(basename "$d")"
  check "$d/trajectory.csv" "$(spec_of "$name.csv")" "duet plan robots/queries/$name.json"
done
for f in "$out"/iiwa/*.csv "$out"/platforms/*.csv; do
  [ -e "$f" ] || continue
  check "$f" "$(spec_of "$f")" "bench run $(basename "$f" .csv)"
done
cells=$(ls "$out"/platforms/*.csv 2>/dev/null | sed 's/__q[0-9]*\.csv$//' | sort -u | wc -l)
echo "verify_exports: $checked trajectories checked ($cells platform cells, ${#per_spec[@]} specs), $failed failed"
if [ "$cells" -lt 18 ]; then
  echo "verify_exports: only $cells of 18 platform cells have a verified trajectory to check" >&2
  exit 1
fi
[ "$failed" -eq 0 ]
