#!/usr/bin/env bash
# Installs duet's build dependencies from Debian 12 packages (only what is missing), then configures and
# builds. Usage: tools/setup.sh [build-dir] [extra cmake args...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build}"
shift || true

pkgs=(build-essential cmake pkg-config libeigen3-dev libfcl-dev libccd-dev liburdfdom-dev
      liburdfdom-headers-dev catch2 libbenchmark-dev nlohmann-json3-dev libcli11-dev libqhull-dev
      chromium fonts-dejavu-core clang libclang-rt-14-dev
      liborocos-kdl-dev libkdl-parser-dev python3 libbenchmark-tools python3-scipy python3-numpy)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The trajectory viewer's npm packages (pinned by package-lock.json). Node 20 and npm come with the machine;
# Debian's own npm package would pull in Node 18, too old for playwright-core.
viewer="$here/tools/viewer"
if command -v npm >/dev/null 2>&1; then
  if [ ! -d "$viewer/node_modules" ] || [ "$viewer/package-lock.json" -nt "$viewer/node_modules/.package-lock.json" ]; then
    (cd "$viewer" && npm ci --no-audit --no-fund --loglevel=error)
  fi
else
  echo "setup: npm not found; the trajectory viewer is not built" >&2
fi

cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"
