#!/usr/bin/env bash
# Installs what is missing, builds duet (warnings are errors), runs the whole test suite and the independent
# trajectory checker on duet's exports (tools/verify_exports.sh).
# Usage: tools/test.sh [build-dir]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
"$here/tools/setup.sh" "$build" -DDUET_WERROR=ON
ctest --test-dir "$build" --output-on-failure -j "$(nproc)"
# The independent trajectory checker (KDL + FCL, no duet code) on what duet exports: the committed queries, the
# demo and the quick benchmarks. It lives beside the project, in ../shared/verify.
if [ -f "$here/../shared/verify/CMakeLists.txt" ]; then
  "$here/tools/verify_exports.sh" "$build" "$here/../shared/verify"
elif [ "${DUET_REQUIRE_CHECKER:-0}" = 1 ]; then
  echo "test: the trajectory checker ../shared/verify is missing" >&2
  exit 1
else
  echo "test: ../shared/verify not found beside the project: the independent trajectory checker was not run" >&2
fi
