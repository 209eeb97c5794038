#!/usr/bin/env bash
# The shortest useful device call (about 2 minutes on the card, for a session with little device
# time left): bench_gpu of the tree, of the one-pass step with one and four lanes, of the two-level
# grid barrier and of each baseline in .device/base/, on the settled packing in .device/state/
# (required: no fill here), each cut off after SILO_SHORT_TIMEOUT_S (default 30 s). Results:
# $OUT/device_check.tgz, packed after every bench (file them with scripts/save_device_results.sh).
# Run from the repository root on the GPU machine: bash bench/device_short.sh
set -u
export LD_LIBRARY_PATH=$PWD/.device/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
export SILO_CUDA_PHASE_TIMES=${SILO_CUDA_PHASE_TIMES:-1}
B=.device/bin
state=.device/state/rods33-10k.ckpt
limit=${SILO_SHORT_TIMEOUT_S:-30}
FINAL_OUT=${OUT:-/tmp/silo-device-out}
work=/tmp/silo-device-check
rm -rf "$work" && mkdir -p "$work" "$FINAL_OUT"
[ -f "$state" ] || { echo "no settled packing at $state: use bench/device_quick.sh (it fills one)"; exit 2; }
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.sm,clocks.max.sm --format=csv > "$work/gpu.txt" 2>&1
cat "$work/gpu.txt"
# bench NAME BINARY [VAR=VALUE...]: one bench_gpu run into $work/NAME.json and .err, then pack.
bench() {
  local name=$1 bin=$2; shift 2
  echo "$(date -u +%T) $name (${SECONDS}s)"
  env "$@" timeout "$limit" "$bin" --out "/tmp/bench-$name" --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$work/$name.json" 2> "$work/$name.err"
  echo "$name rc=$?"; cat "$work/$name.json"; tail -2 "$work/$name.err"
  tar czf "$FINAL_OUT/device_check.tgz" -C "$work" .
}
bench bench "$B/bench_gpu"
bench bench_onepass1 "$B/bench_gpu" SILO_CUDA_ONE_PASS=1
bench bench_onepass4 "$B/bench_gpu" SILO_CUDA_ONE_PASS=4
bench bench_barrier "$B/bench_gpu" SILO_CUDA_TREE_BARRIER=1
for base in .device/base/bench_gpu_*; do
  [ -x "$base" ] && bench "bench_base_${base##*/bench_gpu_}" "$base"
done
echo "done (${SECONDS}s)"
