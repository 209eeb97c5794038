#!/usr/bin/env bash
# Packs the CUDA build (silo, bench_gpu, the engine test binaries) and the shared libraries they
# need that the GPU machine's image lacks into .device/ (ignored by git), for the `device` tool's
# `carry`. .device/state (settled packings brought back from the GPU) is kept.
# Usage: scripts/pack_device.sh [BUILD_DIR] [--silo-only | --checks-only]
#   --silo-only: only silo and its libraries (~30 MB), leaving room in the 64 MB a call carries
#   for campaign state (bench/paper_slice_device.sh: .device/paper-slice.tar.gz, fill states).
#   --checks-only: what bench/device_check.sh runs (bench_gpu and the test binaries with /cuda
#   instances; ~50 MB with the fill state and a baseline bench_gpu in .device/base/).
# Binaries are stripped (the 64 MB include the working tree).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-cuda
only_silo=0
checks_only=0
for a in "$@"; do
  case $a in
    --silo-only) only_silo=1 ;;
    --checks-only) checks_only=1 ;;
    *) build=$a ;;
  esac
done
rm -rf .device/bin .device/lib && mkdir -p .device/lib .device/bin .device/state
if [ $only_silo = 1 ]; then
  exes=("$build/app/silo")  # move .device/state aside too if the campaign state needs its 12 MB
elif [ $checks_only = 1 ]; then
  exes=("$build/bench_gpu")
  for t in collisions friction rotation walls runs; do exes+=("$build/tests/engine/test_$t"); done
else
  exes=("$build/app/silo" "$build/bench_gpu" "$build"/tests/engine/test_*)
fi
for exe in "${exes[@]}"; do
  [ -x "$exe" ] && [ -f "$exe" ] && cp "$exe" .device/bin/
done
strip --strip-unneeded .device/bin/* 2>/dev/null || true
for exe in .device/bin/*; do
  ldd "$exe" | awk '/=> \//{print $3}'
done | sort -u | grep -v -E '/(libc|libm|libpthread|libdl|librt|ld-linux)[.-]' | xargs -I{} cp -L {} .device/lib/
du -sh .device
