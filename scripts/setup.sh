#!/usr/bin/env bash
# One entry point for a fresh Debian machine:
#   scripts/setup.sh demo   install packages, build, run the demo campaign and its report
#   scripts/setup.sh test   install packages, build, run the whole test suite (ctest)
#   scripts/setup.sh build  install packages and build only
# Environment: BUILD_DIR (default build), JOBS (default nproc), SILO_CUDA (AUTO|ON|OFF).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-build}
build=${BUILD_DIR:-build}
jobs=${JOBS:-$(nproc)}

# clang-format: the format check of the test suite (scripts/check_format.sh).
packages=(build-essential cmake libeigen3-dev libhdf5-dev hdf5-tools libsqlite3-dev sqlite3
          nlohmann-json3-dev libcli11-dev libomp-dev googletest libgtest-dev gnuplot-nox
          libzstd-dev libarchive-dev libssl-dev pkg-config clang-format)
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DSILO_CUDA="${SILO_CUDA:-AUTO}"
cmake --build "$build" -j "$jobs"

case "$mode" in
  build) ;;
  test)
    cd "$build"
    ctest --output-on-failure -j "$jobs" --timeout 900
    ;;
  demo)
    exec scripts/demo.sh "$build"
    ;;
  *) echo "usage: scripts/setup.sh demo|test|build" >&2; exit 2 ;;
esac
