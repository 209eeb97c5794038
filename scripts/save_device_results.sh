#!/usr/bin/env bash
# Files the results of one bench/device_check.sh call into bench/results/: the bench JSON of
# each variant and baseline, the test verdicts and the Nsight Compute extracts, named
# gpu-<card>-<variant>-<commit>.*, and prints the figures of each bench as one line.
# Usage: scripts/save_device_results.sh FILES_AT COMMIT   (FILES_AT: the run's files_at folder,
# from bench/device_check.sh or bench/device_quick.sh)
set -euo pipefail
from=$1
commit=$2
cd "$(dirname "$0")/.."
work=$(mktemp -d)
# device_check.sh (also through bench/device_quick.sh) packs its files into device_check.tgz.
if [ -f "$from/device_check.tgz" ]; then tar xzf "$from/device_check.tgz" -C "$work"; else cp "$from"/* "$work"/; fi
# A settled packing filled on the card (device_check.sh's fill stage) goes where the next call reads it.
if [ -f "$from/state/rods33-10k.ckpt" ] && [ ! -f .device/state/rods33-10k.ckpt ]; then
  mkdir -p .device/state && cp "$from/state/rods33-10k.ckpt" .device/state/
fi
card=$(grep -qi h200 "$work/gpu.txt" && echo h200 || echo h100)
dest=bench/results
save() { [ -f "$work/$1" ] && cp "$work/$1" "$dest/gpu-$card-$2-$commit.${1##*.}"; true; }
[ -f "$from/state/fill_result.json" ] && cp "$from/state/fill_result.json" "$dest/gpu-$card-fill-$commit.json"
save bench.json persistent
save bench_barrier.json tree-barrier
save bench_onepass1.json one-pass1
save bench_onepass4.json one-pass4
save bench_graph.json graph
save bench_table.json table
for f in "$work"/bench_base_*.json; do
  [ -f "$f" ] || continue
  tag=$(basename "$f" .json); save "$(basename "$f")" "${tag#bench_}"
done
for f in "$work"/bench_batch*.json; do  # device_check.sh's batches stage
  [ -f "$f" ] || continue
  tag=$(basename "$f" .json)
  case $tag in
    bench_batch_graph) save "$(basename "$f")" graph-batch32 ;;
    *) save "$(basename "$f")" "persistent-${tag#bench_}" ;;
  esac
done
for f in "$work"/*test_*.txt; do
  [ -f "$f" ] || continue
  echo "$(basename "$f"): $(grep -E '^\[  (PASSED|FAILED) ' "$f" | tr '\n' ' ')"
done > "$dest/gpu-$card-tests-$commit.txt"
grep -h "ERROR SUMMARY" "$work"/sanitizer*.txt >> "$dest/gpu-$card-tests-$commit.txt" 2>/dev/null || true
extract() {  # the per-kernel headline metrics of an ncu report
  grep -E "^  [^ ].*\(|Duration|Elapsed Cycles|SM Active|DRAM Throughput|L2 Hit|Registers Per|Achieved Occ|Active Threads|Warp Cycles" "$1" || true
}
grep -H "phase times" "$work"/*.err 2>/dev/null | sed "s|$work/||" > "$dest/gpu-$card-phases-$commit.txt" || rm -f "$dest/gpu-$card-phases-$commit.txt"
[ -f "$work/ncu.txt" ] && extract "$work/ncu.txt" > "$dest/gpu-$card-ncu-static-$commit.txt"
[ -f "$work/ncu_discharge.txt" ] && extract "$work/ncu_discharge.txt" > "$dest/gpu-$card-ncu-discharge-$commit.txt"
[ -f "$work/ncu_batch.txt" ] && extract "$work/ncu_batch.txt" > "$dest/gpu-$card-ncu-batch8-$commit.txt"
for f in "$work"/ncu_batch.txt "$work"/ncu_discharge.txt; do  # the whole report: stalls by source line
  [ -f "$f" ] && cp "$f" "$dest/gpu-$card-ncu-full-$(basename "$f" .txt | sed 's/ncu_//')-$commit.txt"
done
python3 - "$work" <<'PY'
import glob, json, os, sys
for f in sorted(glob.glob(os.path.join(sys.argv[1], "bench*.json"))):
    try:
        d = json.load(open(f))
    except ValueError:
        print(os.path.basename(f), "unreadable"); continue
    b, s, q = d.get("batch", {}), d.get("single_static", {}), d.get("single_discharge", {})
    print(f"{os.path.basename(f):28s} {d.get('device','?')}: floor {d.get('floor_step_us',0):.2f} us, "
          f"static {s.get('us_per_step',0):.2f} us, discharge {q.get('us_per_step',0):.2f} us, "
          f"batch {b.get('particle_steps_per_s',0):.3e}, {b.get('gpu_mb_per_run',0):.1f} MB/run, "
          f"batch==alone {b.get('run1_equals_alone')}, deterministic {d.get('gpu_deterministic')}, "
          f"cpu-gpu {d.get('cpu_gpu_max_position_difference_m')} m")
PY
cat "$dest/gpu-$card-tests-$commit.txt"
rm -rf "$work"
