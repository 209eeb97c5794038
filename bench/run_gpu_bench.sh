#!/usr/bin/env bash
# The GPU benchmark on any CUDA machine: bench_gpu (floor, one run static and discharging, a batch,
# determinism, CPU agreement) on a settled 10k-rod packing, twice, JSON into OUT_DIR.
#   bench/run_gpu_bench.sh BUILD_DIR OUT_DIR [SETTLED_STATE.ckpt]
# Without a state, bench_gpu fills one first (a minute or two on a current card) and the second
# run reuses it. Compare figures only between runs on the same card in the same job.
set -euo pipefail
build=${1:?usage: bench/run_gpu_bench.sh BUILD_DIR OUT_DIR [STATE]}
out=${2:?usage: bench/run_gpu_bench.sh BUILD_DIR OUT_DIR [STATE]}
state=${3:-}
bin=$build/bench_gpu
[ -x "$bin" ] || { echo "no $bin: configure with CUDA (cmake -S . -B $build -DCMAKE_CUDA_ARCHITECTURES=90)" >&2; exit 2; }
mkdir -p "$out"
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv > "$out/gpu.csv" || true
args=(--steps "${BENCH_STEPS:-10000}")
[ -n "$state" ] && args+=(--fill-state "$state")
"$bin" --out "$out/run1" "${args[@]}" > "$out/bench1.json"
[ -z "$state" ] && [ -f "$out/run1/fill/final_state.ckpt" ] && args+=(--fill-state "$out/run1/fill/final_state.ckpt")
"$bin" --out "$out/run2" "${args[@]}" > "$out/bench2.json"
cat "$out/gpu.csv" "$out/bench1.json" "$out/bench2.json"
