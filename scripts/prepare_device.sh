#!/usr/bin/env bash
# Prepares .device/ (ignored by git, lost with the checkout) for a bench/device_quick.sh call:
# builds the CUDA tree (sm_90) into build-cuda, packs bench_gpu and the engine test binaries
# (scripts/pack_device.sh --checks-only), and builds bench_gpu of each baseline commit in a
# worktree beside the checkout, stripped into .device/base/bench_gpu_<commit>. The settled
# packing (.device/state/rods33-10k.ckpt) is kept when present; without it the call fills one.
# Usage: scripts/prepare_device.sh [BASELINE_COMMIT...]   (about 1.5 min per build on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
cuda_cfg=(-DCMAKE_BUILD_TYPE=Release -DSILO_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90)
cmake -S . -B build-cuda "${cuda_cfg[@]}" > /dev/null
cmake --build build-cuda -j "$(nproc)" --target bench_gpu test_collisions test_friction test_walls test_rotation test_runs > /dev/null
scripts/pack_device.sh --checks-only > /dev/null
mkdir -p .device/base
for c in "$@"; do
  wt="$root/../silo-base-$c"
  [ -d "$wt" ] || git worktree add -f "$wt" "$c" > /dev/null 2>&1
  cmake -S "$wt" -B "$wt/build-cuda" "${cuda_cfg[@]}" > /dev/null
  cmake --build "$wt/build-cuda" -j "$(nproc)" --target bench_gpu > /dev/null
  cp "$wt/build-cuda/bench_gpu" ".device/base/bench_gpu_$c"
  strip --strip-unneeded ".device/base/bench_gpu_$c"
done
ls .device/bin .device/base
du -sh .device  # with the tracked tree, at most 64 MiB travel
