#!/usr/bin/env bash
# One `device` call's worth of GPU checks (run on the GPU machine from the repository root, after
# scripts/pack_device.sh --checks-only here): bench_gpu for the default step (the persistent kernel: the
# figures of bench/RESULTS.md), for the conditional-graph and whole-table variants and for a
# baseline binary (.device/base/bench_gpu_*, an A/B on the same card), the /cuda instances of the
# physics and run tests (the run and collision tests with each variant too), compute-sanitizer, Nsight Compute
# over the step's kernels, as far as SILO_DEVICE_BUDGET_S allows (below); SILO_DEVICE_VARIANTS=1
# adds the older plain-graph and unfused variants. Results: $OUT/device_check.tgz.
set -u
export LD_LIBRARY_PATH=$PWD/.device/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
# The persistent kernel's phase stamps (stores by one thread; the medians go to each bench's .err,
# in the order floor, static, discharge, two determinism runs, batch member alone, batch).
export SILO_CUDA_PHASE_TIMES=${SILO_CUDA_PHASE_TIMES:-1}
B=.device/bin
OUT=${OUT:-/tmp/silo-device-out}
# Everything is written to /tmp/silo-device-check and packed into $OUT/device_check.tgz after each stage (at most 8
# files come back from a call, and a call cut short keeps what was packed).
FINAL_OUT=$OUT
OUT=/tmp/silo-device-check
mkdir -p "$OUT" "$FINAL_OUT"
# A call may run 10 minutes: stages that would not fit in SILO_DEVICE_BUDGET_S (default 540 s)
# are skipped, in this order of importance: fill (only without a settled packing), bench, onepass,
# barrier, graph, table and base benches, batches, tests, memcheck, ncu. SILO_DEVICE_STAGES (default
# "fill bench onepass barrier graph table base batches tests memcheck ncu") picks stages, e.g. "tests memcheck ncu" for a
# second call (bench/device_quick.sh: "fill bench onepass barrier base batches" and what it is asked for).
BUDGET=${SILO_DEVICE_BUDGET_S:-540}
STAGES=" ${SILO_DEVICE_STAGES:-fill bench onepass barrier graph table base batches tests memcheck ncu} "
# stage NAME SECONDS: true when NAME is asked for and SECONDS more fit in the budget.
stage() {
  case $STAGES in *" $1 "*) ;; *) return 1 ;; esac
  if [ $((SECONDS + $2)) -gt "$BUDGET" ]; then echo "skipped $1: ${SECONDS}s used of ${BUDGET}s"; return 1; fi
  echo "$(date -u +%T) $1 (${SECONDS}s)"
}
# Beside the archive only the tree's bench.json (a call brings back 8 files at most; five
# baselines and three batches would be more).
save() { tar czf "$FINAL_OUT/device_check.tgz" -C "$OUT" . ; cp "$OUT"/bench.json "$FINAL_OUT"/ 2>/dev/null; true; }
nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.sm,clocks.max.sm --format=csv > "$OUT/gpu.txt" 2>&1
cat "$OUT/gpu.txt"
state=.device/state/rods33-10k.ckpt
# No settled packing carried (a fresh checkout: .device/ is not kept): the tree's bench_gpu fills
# one on the GPU (about a minute; its own short bench is not kept) and it comes back in
# $OUT/state/, where scripts/save_device_results.sh picks it up for the next calls.
if [ ! -f "$state" ] && stage fill 150; then
  timeout $((BUDGET - SECONDS - 30)) "$B"/bench_gpu --out /tmp/bench-fill --steps 1000 > "$OUT/fill_bench.json" 2> "$OUT/fill_bench.err"
  echo "fill rc=$?"
  mkdir -p .device/state "$FINAL_OUT/state" && cp /tmp/bench-fill/fill/final_state.ckpt "$state" && cp "$state" "$FINAL_OUT/state/" &&
    cp /tmp/bench-fill/fill/result.json "$FINAL_OUT/state/fill_result.json"
fi
if stage bench 100; then
  timeout 200 "$B"/bench_gpu --out /tmp/bench-cond --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" > "$OUT/bench.json" 2> "$OUT/bench.err"
  echo "bench rc=$?"; cat "$OUT/bench.json"; tail -3 "$OUT/bench.err"; save
fi
# The one-pass step (SILO_CUDA_ONE_PASS=1, engine/core/one_pass_step.hpp): one grid barrier a step,
# every particle computing all of its contacts, one lane a particle (1) or four (4); its phase
# times are whole steps.
for lanes in 1 4; do
  stage onepass 100 || break
  SILO_CUDA_ONE_PASS=$lanes timeout 75 "$B"/bench_gpu --out /tmp/bench-onepass --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$OUT/bench_onepass$lanes.json" 2> "$OUT/bench_onepass$lanes.err"
  echo "bench onepass $lanes rc=$?"; cat "$OUT/bench_onepass$lanes.json"; tail -3 "$OUT/bench_onepass$lanes.err"; save
done
# The persistent kernel with the two-level grid barrier (SILO_CUDA_TREE_BARRIER=1, grid_barrier.cuh)
# instead of cooperative_groups' grid.sync(): the floor and every figure, against the bench above.
if stage barrier 100; then
  SILO_CUDA_TREE_BARRIER=1 timeout 120 "$B"/bench_gpu --out /tmp/bench-barrier --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$OUT/bench_barrier.json" 2> "$OUT/bench_barrier.err"
  echo "bench barrier rc=$?"; cat "$OUT/bench_barrier.json"; tail -3 "$OUT/bench_barrier.err"; save
fi
# The conditional-graph variant (SILO_CUDA_CONDITIONAL_GRAPH=1, v3): same figures, same checks.
if stage graph 100; then
  SILO_CUDA_CONDITIONAL_GRAPH=1 timeout 120 "$B"/bench_gpu --out /tmp/bench-graph --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$OUT/bench_graph.json" 2> "$OUT/bench_graph.err"
  echo "bench graph rc=$?"; cat "$OUT/bench_graph.json"; tail -3 "$OUT/bench_graph.err"; save
fi
# The contact pass over the whole table instead of the work list (SILO_CUDA_TABLE=1).
if stage table 100; then
  SILO_CUDA_TABLE=1 timeout 120 "$B"/bench_gpu --out /tmp/bench-table --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$OUT/bench_table.json" 2> "$OUT/bench_table.err"
  echo "bench table rc=$?"; cat "$OUT/bench_table.json"; tail -3 "$OUT/bench_table.err"; save
fi
# A baseline binary (an older commit's bench_gpu, copied to .device/base/ by hand): an A/B on
# the same card in the same call.
for base in .device/base/bench_gpu_*; do
  [ -x "$base" ] || continue
  stage base 100 || break
  tag=${base##*/bench_gpu_}
  timeout 120 "$base" --out /tmp/bench-base --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" \
    > "$OUT/bench_base_$tag.json" 2> "$OUT/bench_base_$tag.err"
  echo "bench base $tag rc=$?"; cat "$OUT/bench_base_$tag.json"; save
done
# Smaller and larger batches of the tree (does 32 fill the card?), and the batch of 32 with the
# conditional graph's two kernels (their own register budgets: more warps per SM for the contact
# pass than the persistent kernel's).
if stage batches 90; then
  for nb in 16 64; do
    timeout 60 "$B"/bench_gpu --out /tmp/bench-batch$nb --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" --batch $nb --batch-only \
      > "$OUT/bench_batch$nb.json" 2> "$OUT/bench_batch$nb.err"
    echo "bench batch $nb rc=$?"
  done
  SILO_CUDA_CONDITIONAL_GRAPH=1 timeout 60 "$B"/bench_gpu --out /tmp/bench-batch-graph --fill-state "$state" --steps "${SILO_BENCH_STEPS:-20000}" --batch-only \
    > "$OUT/bench_batch_graph.json" 2> "$OUT/bench_batch_graph.err"
  echo "bench batch graph rc=$?"; save
fi
if stage tests 120; then
  # Every test binary at once: their one- and two-particle cases run at the launch floor for 1e5+
  # steps (FreeSymmetricTop ~160 s alone), so they overlap on one GPU; a test cut off by the
  # budget shows as killed, not as failed.
  left=$((BUDGET - SECONDS - 15))
  for t in "$B"/test_*; do
    timeout "$left" "$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/$(basename "$t").txt" 2>&1 &
  done
  # ...and the run tests (resume exactness, CPU agreement) and collisions with the conditional
  # graph, with the whole-table contact pass, with the two-level grid barrier and with the one-pass step.
  for t in test_runs test_collisions; do
    SILO_CUDA_ONE_PASS=1 timeout "$left" "$B/$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/onepass1_$t.txt" 2>&1 &
    SILO_CUDA_ONE_PASS=4 timeout "$left" "$B/$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/onepass4_$t.txt" 2>&1 &
    SILO_CUDA_TREE_BARRIER=1 timeout "$left" "$B/$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/barrier_$t.txt" 2>&1 &
    SILO_CUDA_CONDITIONAL_GRAPH=1 timeout "$left" "$B/$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/graph_$t.txt" 2>&1 &
    SILO_CUDA_TABLE=1 timeout "$left" "$B/$t" --gtest_filter="${SILO_TEST_FILTER:-*/cuda:CpuAndGpu.*}" > "$OUT/table_$t.txt" 2>&1 &
  done
  wait
  for name in $(cd "$OUT" && ls test_*.txt graph_*.txt table_*.txt barrier_*.txt onepass*_*.txt | sed 's/\.txt$//'); do
    echo "$name $(grep -E '^\[  (PASSED|FAILED) ' "$OUT/$name.txt" | tr '\n' ' ')"
    grep -E '^\[  FAILED  \]|Failure|SKIPPED|exception' "$OUT/$name.txt" | head -5
    grep -q '^\[  PASSED  \]\|^\[  FAILED  \]' "$OUT/$name.txt" || echo "  (no verdict: cut off or crashed; last line: $(tail -1 "$OUT/$name.txt"))"
  done
  save
fi
# Out-of-bounds and uninitialised accesses of the kernels, on the small collision tests.
if command -v compute-sanitizer > /dev/null && stage memcheck 60; then
  timeout $((BUDGET - SECONDS - 5)) compute-sanitizer --tool memcheck --error-exitcode 9 "$B"/test_collisions --gtest_filter='*/cuda' \
    > "$OUT/sanitizer.txt" 2>&1
  echo "memcheck rc=$?"; grep -E 'ERROR SUMMARY|Invalid|PASSED|FAILED' "$OUT/sanitizer.txt" | head -8; save
fi
if [ -n "${SILO_DEVICE_VARIANTS:-}" ]; then  # the earlier graph variants (bench/RESULTS.md has them)
  echo "$(date -u +%T) comparison variants"
  SILO_CUDA_PLAIN_GRAPH=1 "$B"/bench_gpu --out /tmp/bench-plain --fill-state "$state" --steps 10000 --batch 8 > "$OUT/bench_plain.json" 2> "$OUT/bench_plain.err"
  echo "bench plain rc=$?"; cat "$OUT/bench_plain.json"
  SILO_CUDA_UNFUSED=1 "$B"/bench_gpu --out /tmp/bench-unfused --fill-state "$state" --steps 10000 --batch 8 > "$OUT/bench_unfused.json" 2> "$OUT/bench_unfused.err"
  echo "bench unfused rc=$?"; cat "$OUT/bench_unfused.json"; save
fi
# Per-kernel time and memory throughput of the step's kernels, and for the batch and the
# discharge the warp stall reasons by source line (-lineinfo) in full (Nsight Compute on graph kernel
# nodes; --clock-control none and --cache-control none keep the card's clocks and warm caches, as in
# the timings above). ncu cannot
# profile the kernel nodes of a graph with conditional nodes: the plain graph runs the same
# pair and finish kernels (unfused: k_begin and k_finish apart).
if command -v ncu > /dev/null && stage ncu 90; then
  SILO_CUDA_PLAIN_GRAPH=1 timeout $((BUDGET - SECONDS - 5)) ncu --clock-control none --cache-control none -k 'regex:k_pair|k_finish|k_begin|k_rb_half|k_rb_reverse' \
    --launch-skip 400 --launch-count 8 --section SpeedOfLight --section LaunchStats --section Occupancy \
    --section WarpStateStats --section SchedulerStats --section ComputeWorkloadAnalysis --section MemoryWorkloadAnalysis \
    "$B"/bench_gpu --out /tmp/bench-ncu --fill-state "$state" --steps 1000 --batch 1 --no-floor > "$OUT/ncu.txt" 2>&1
  echo "ncu rc=$?"
  # The same kernels in a batch of 8 (throughput, not latency: the batch target).
  SILO_CUDA_PLAIN_GRAPH=1 timeout $((BUDGET - SECONDS - 5)) ncu --clock-control none --cache-control none -k 'regex:k_pair|k_finish|k_begin' \
    --launch-skip 60 --launch-count 6 --section SpeedOfLight --section LaunchStats --section Occupancy \
    --section WarpStateStats --section MemoryWorkloadAnalysis --section SourceCounters --print-details all \
    "$B"/bench_gpu --out /tmp/bench-ncu-batch --fill-state "$state" --steps 1000 --batch 8 --batch-only > "$OUT/ncu_batch.txt" 2>&1
  echo "ncu batch rc=$?"
  # ...and of the discharging run (orifice open, bottom rotating: slower than the static packing).
  SILO_CUDA_PLAIN_GRAPH=1 timeout $((BUDGET - SECONDS - 5)) ncu --clock-control none --cache-control none -k 'regex:k_pair|k_finish|k_begin' \
    --launch-skip 400 --launch-count 6 --section SpeedOfLight --section LaunchStats --section Occupancy \
    --section WarpStateStats --section SchedulerStats --section MemoryWorkloadAnalysis --section SourceCounters --print-details all \
    "$B"/bench_gpu --out /tmp/bench-ncu-dis --fill-state "$state" --steps 1000 --discharge-only > "$OUT/ncu_discharge.txt" 2>&1
  echo "ncu discharge rc=$?"
  grep -E '^  k_|Duration|DRAM Throughput|L2 Hit|Compute \(SM\) Throughput|Registers Per|Achieved Occupancy|Theoretical Occupancy|Warp Cycles Per Issued|Stall|One or More Eligible' "$OUT/ncu.txt" | head -90
fi
grep -H "phase times" "$OUT"/*.err 2>/dev/null | sed "s|$OUT/||"
save
