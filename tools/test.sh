#!/usr/bin/env bash
# Installs what is missing, builds duet (warnings are errors) and runs the whole test suite.
# Usage: tools/test.sh [build-dir]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
"$here/tools/setup.sh" "$build" -DDUET_WERROR=ON
ctest --test-dir "$build" --output-on-failure -j "$(nproc)"
