#!/usr/bin/env bash
# Packs the CUDA build (silo, bench_gpu) and the shared libraries it needs that the GPU machine's
# image lacks into .device/ (ignored by git), for the `device` tool's `carry`.
# Usage: scripts/pack_device.sh [BUILD_DIR]   (default build-cuda)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-cuda}
# .device/state (settled packings brought back from the GPU) is kept.
rm -rf .device/bin .device/lib && mkdir -p .device/lib .device/bin .device/state
for exe in "$build/app/silo" "$build/bench_gpu" "$build"/tests/engine/test_*; do
  [ -x "$exe" ] && cp "$exe" .device/bin/
done
for exe in .device/bin/*; do
  ldd "$exe" | awk '/=> \//{print $3}'
done | sort -u | grep -v -E '/(libc|libm|libpthread|libdl|librt|ld-linux)[.-]' | xargs -I{} cp -L {} .device/lib/
du -sh .device
