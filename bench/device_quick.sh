#!/usr/bin/env bash
# A short device call (about 20 s on the card per binary and batch size): bench_gpu of .device/bin (packed by
# scripts/pack_device.sh --checks-only) and of every baseline in .device/base/, plus batches of 16 and
# 64; the JSON and the phase times straight to $OUT (file them with scripts/save_device_results.sh).
# Without .device/state/rods33-10k.ckpt the tree's bench fills it first and returns it in $OUT/state/.
# Run from the repository root on the GPU machine: bash bench/device_quick.sh [tests] [ncu]
#   tests: also the /cuda instances of the engine tests (about 60 s), verdicts in $OUT/tests.txt
#   ncu:   also Nsight Compute on the plain graph's k_pair and k_finish (a batch of 8 and the
#          discharge), warp stall reasons and the source lines they sit on, in $OUT/ncu_*.txt
#   SILO_QUICK_BUDGET_S (default 540): a stage that would not end inside it is skipped, so that the
#   outputs are packed before the call's limit.
export LD_LIBRARY_PATH=$PWD/.device/lib
budget=${SILO_QUICK_BUDGET_S:-540}
fits() { [ $((SECONDS + $1)) -lt $budget ]; }  # fits SECONDS_NEEDED
export SILO_CUDA_PHASE_TIMES=1
st=.device/state/rods33-10k.ckpt
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.sm,clocks.max.sm --format=csv > $OUT/gpu.txt 2>&1
if [ ! -f $st ]; then
  # No settled packing carried (a fresh checkout): the tree's bench fills one on the GPU first
  # (about a minute) and it comes back in $OUT/state/ for the next calls.
  timeout $((budget - 30)) .device/bin/bench_gpu --out /tmp/b0 --steps 20000 > $OUT/bench.json 2> $OUT/bench.err; echo "bench+fill rc=$?"
  mkdir -p .device/state $OUT/state && cp /tmp/b0/fill/final_state.ckpt $st && cp $st $OUT/state/ && cp /tmp/b0/fill/result.json $OUT/state/fill_result.json
else
  timeout 60 .device/bin/bench_gpu --out /tmp/b0 --fill-state $st --steps 20000 > $OUT/bench.json 2> $OUT/bench.err; echo "bench rc=$?"
fi
for b in .device/base/bench_gpu_*; do
  t=${b##*/bench_gpu_}
  fits 40 || { echo "base $t skipped (budget)"; continue; }
  timeout 60 $b --out /tmp/b_$t --fill-state $st --steps 20000 > $OUT/bench_base_$t.json 2> $OUT/bench_base_$t.err; echo "base $t rc=$?"
done
# Larger and smaller batches of the tree (does 32 fill the card?).
for nb in 16 64; do
  fits 150 || { echo "batch $nb skipped (budget)"; continue; }
  timeout 60 .device/bin/bench_gpu --out /tmp/bb$nb --fill-state $st --steps 20000 --batch $nb --batch-only > $OUT/bench_batch$nb.json 2> $OUT/bench_batch$nb.err; echo "batch $nb rc=$?"
done
# The batch of 32 with a contact kernel and a particle kernel per step (their own register budgets,
# so more warps per SM for the contact pass) instead of the persistent kernel.
fits 150 && SILO_CUDA_CONDITIONAL_GRAPH=1 timeout 60 .device/bin/bench_gpu --out /tmp/bbg --fill-state $st --steps 20000 --batch-only > $OUT/bench_graph.json 2> $OUT/bench_graph.err; echo "batch graph rc=$?"
grep -H "phase times" $OUT/*.err | sed 's/cuda phase times (median of//;s|.*/||'
if [[ " $* " == *" tests "* ]] && fits 100; then
  for t in .device/bin/test_*; do
    timeout $((budget - SECONDS - 30)) $t --gtest_filter='*/cuda:CpuAndGpu.*' > $OUT/$(basename $t).txt 2>&1 &
  done
  wait
  for f in $OUT/test_*.txt; do echo "$(basename $f .txt): $(grep -E '^\[  (PASSED|FAILED)' $f | tr '\n' ' ')"; done | tee $OUT/tests.txt
fi
if [[ " $* " == *" ncu "* ]] && command -v ncu > /dev/null && fits 120; then
  for what in "batch8:--batch 8 --batch-only" "discharge:--discharge-only"; do
    name=${what%%:*}
    fits 60 || continue
    SILO_CUDA_PLAIN_GRAPH=1 timeout $((budget - SECONDS - 15)) ncu --clock-control none --cache-control none -k 'regex:k_pair|k_finish' \
      --launch-skip 60 --launch-count 2 --section SpeedOfLight --section Occupancy --section WarpStateStats \
      --section MemoryWorkloadAnalysis --section SourceCounters --print-details all \
      .device/bin/bench_gpu --out /tmp/ncu_$name --fill-state $st --steps 300 --no-floor ${what#*:} > $OUT/ncu_$name.txt 2>&1
    echo "ncu $name rc=$?"
  done
fi
# At most 8 files come back from a call: everything but the state in one archive.
(cd $OUT && tar czf ../quick.tgz --exclude=state . && mv ../quick.tgz . && find . -maxdepth 1 -type f ! -name quick.tgz -delete)
ls -la $OUT $OUT/state 2>/dev/null
