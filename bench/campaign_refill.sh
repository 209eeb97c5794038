#!/usr/bin/env bash
# What refilling batches gain a campaign (issue 40): the same mixed campaign of discharges that
# differ in length (spheres and L/d = 3.3 rods at D = 60 mm, f = 0 and 1.28 Hz, seeds 1 and 2:
# 8 discharges of N = 10000 at the paper's parameters, each to a fixed fraction out) run with
# fixed batches and with refilling ones, of the same size, from the same fills, on one device.
#   bench/campaign_refill.sh SILO [--backend cpu|cuda] [--batch-size 4] [--threads T] [--small]
#                            [--out DIR]
# Prints, per variant, the campaign's particle-steps (steps x N of every discharge, from the
# database) over the wall seconds of its `campaign run`, and the fraction of that time the batch
# was full (runs in flight from each one's start event to its result.json). The fills run once,
# alone, before either variant; OUT/fills is reused when run again with the same settings.
# --small: 500 grains in a 9 cm silo (D = 50 mm), dt = 1e-5 s, 50 grains out: a CPU test of
# the script (2 minutes on 2 busy cores, 3-4 with the fills), not a measurement.
# Needs python3 (its sqlite3 module) for the figures.
set -euo pipefail

usage() {
    echo "usage: bench/campaign_refill.sh SILO [--backend cpu|cuda] [--batch-size N] [--threads T] [--small] [--out DIR]" >&2
    exit 2
}
[ $# -ge 1 ] || usage
silo=$1
shift
backend=cpu batch_size=4 threads="" small=0 out=""
while [ $# -gt 0 ]; do
    case $1 in
        --backend) backend=${2:?}; shift 2 ;;
        --batch-size) batch_size=${2:?}; shift 2 ;;
        --threads) threads=${2:?}; shift 2 ;;
        --small) small=1; shift ;;
        --out) out=${2:?}; shift 2 ;;
        *) usage ;;
    esac
done
[ -x "$silo" ] || { echo "campaign_refill: '$silo' is not an executable silo binary" >&2; exit 2; }
case $backend in cpu | cuda) ;; *) echo "campaign_refill: --backend must be cpu or cuda" >&2; exit 2 ;; esac
[[ $batch_size =~ ^[0-9]+$ ]] && [ "$batch_size" -ge 2 ] || { echo "campaign_refill: --batch-size must be 2 or more" >&2; exit 2; }
command -v python3 > /dev/null || { echo "campaign_refill: python3 is needed for the figures" >&2; exit 2; }
silo=$(cd "$(dirname "$silo")" && pwd)/$(basename "$silo")
out=${out:-campaign-refill-$backend$([ $small = 1 ] && echo -small)}
mkdir -p "$out"
out=$(cd "$out" && pwd)

# Lengths: a sphere discharge at D = 60 mm reaches 400 grains out in about 0.55 s, a rod one in
# about 1.5 s (its flow starts later; results/paper-slice), so a fixed batch of 4 runs half
# empty for about a second of its 1.5; the 8 discharges make about 8e10 particle-steps.
if [ $small = 1 ]; then
    count=500 silo_d=0.09 orifice=50 dt=1e-5 stop=0.9 max_time=1.5
else
    count=10000 silo_d=0.19 orifice=60 dt=1e-6 stop=0.96 max_time=3.0
fi
cat > "$out/campaign.json" << EOF
{
  "name": "refill-bench",
  "description": "bench/campaign_refill.sh: spheres and rods whose discharges differ in length",
  "base": {
    "particles": {"density": 620, "count": $count},
    "silo": {"diameter": $silo_d},
    "time": {"dt": $dt, "sample_interval": 0.001, "snapshot_interval": 0, "checkpoint_wall_interval": 600}
  },
  "fill_runs": {"time": {"max_time": 30}},
  "discharge_runs": {"time": {"max_time": $max_time}, "discharge": {"stop_remaining_fraction": $stop}},
  "shapes": [
    {"label": "sphere", "particles": {"shape": "sphere", "diameter": 0.0099}},
    {"label": "rod3.3", "particles": {"shape": "spherocylinder", "length": 0.02, "aspect_ratio": 3.3}}
  ],
  "matrix": {"orifice_mm": [$orifice], "rotation_hz": [0, 1.28], "seeds": [1, 2]},
  "analysis": {"orifice": {"enabled": false}, "fields": {"enabled": false}}
}
EOF

run_args=(--backend "$backend" --workers 1 --batch-size "$batch_size" --progress lines)
[ -n "$threads" ] && run_args+=(--threads "$threads")

# The fills, once: claimed first, so --max-tasks with their number runs exactly them.
if ! cmp -s "$out/campaign.json" "$out/fills/.fills-done" 2> /dev/null; then
    rm -rf "$out/fills"
    "$silo" campaign init "$out/campaign.json" --dir "$out/fills" > "$out/fills-init.log"
    fills=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute(\"SELECT COUNT(*) FROM tasks WHERE kind = 'fill'\").fetchone()[0])" "$out/fills/campaign.db")
    echo "fills: $fills, run once" >&2
    "$silo" campaign run "$out/fills" "${run_args[@]}" --max-tasks "$fills" > "$out/fills-run.log" 2>&1
    done_fills=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute(\"SELECT COUNT(*) FROM tasks WHERE kind = 'fill' AND state = 'done'\").fetchone()[0])" "$out/fills/campaign.db")
    [ "$done_fills" = "$fills" ] || { echo "campaign_refill: only $done_fills of $fills fills finished (see $out/fills-run.log)" >&2; exit 1; }
    cp "$out/campaign.json" "$out/fills/.fills-done"  # the campaign file these fills are of
fi

device=$(uname -n)
if [ "$backend" = cuda ] && command -v nvidia-smi > /dev/null; then
    visible=${CUDA_VISIBLE_DEVICES:-0}  # the runner's one worker takes the first visible device
    device=$(nvidia-smi --query-gpu=name --format=csv,noheader -i "${visible%%,*}" 2> /dev/null || echo "GPU ${visible%%,*}")
fi
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for variant in fixed refill; do
    dir=$out/$variant
    rm -rf "$dir"
    cp -a "$out/fills" "$dir"
    extra=()
    [ $variant = fixed ] && extra=(--fixed-batches)
    echo "$variant batches: running the discharges" >&2
    start=$(date +%s.%N)
    "$silo" campaign run "$dir" "${run_args[@]}" "${extra[@]}" > "$out/$variant-run.log" 2>&1 ||
        { echo "campaign_refill: the $variant run failed (see $out/$variant-run.log)" >&2; exit 1; }
    end=$(date +%s.%N)
    echo "$start $end" > "$dir/.wall"
done

load_after=$(cut -d' ' -f1-3 /proc/loadavg)

python3 - "$out" "$batch_size" "$backend" "$device" "$load_before" "$load_after" << 'EOF'
import datetime, json, os, sqlite3, sys

out, batch_size, backend, device = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]

def epoch(iso):
    return datetime.datetime.strptime(iso, "%Y-%m-%dT%H:%M:%S.%fZ").replace(tzinfo=datetime.timezone.utc).timestamp()

def figures(variant):
    d = os.path.join(out, variant)
    start, end = (float(x) for x in open(os.path.join(d, ".wall")).read().split())
    db = sqlite3.connect(os.path.join(d, "campaign.db"))
    rows = db.execute(
        "SELECT t.id, t.run_dir, json_extract(t.params, '$.run.particles.count'), json_extract(r.json, '$.run.steps'), "
        "(SELECT MAX(e.at) FROM events e WHERE e.task_id = t.id AND e.kind = 'started') "
        "FROM tasks t JOIN results r ON r.task_id = t.id WHERE t.kind = 'discharge'").fetchall()
    pending = db.execute("SELECT COUNT(*) FROM tasks WHERE kind = 'discharge' AND state <> 'done'").fetchone()[0]
    particle_steps = sum(n * steps for _, _, n, steps, _ in rows)
    # Each run in flight from its start (spawned with its batch, or joined) to its result.json.
    marks = []
    for _, run_dir, _, _, started in rows:
        marks.append((epoch(started), 1))
        marks.append((os.path.getmtime(os.path.join(d, run_dir, "run", "result.json")), -1))
    marks.sort()
    full = 0.0
    in_flight, last = 0, start
    for t, change in marks:
        t = min(max(t, start), end)
        if in_flight >= batch_size:
            full += t - last
        in_flight, last = in_flight + change, t
    wall = end - start
    return {"variant": variant, "discharges": len(rows), "not_done": pending, "particle_steps": particle_steps,
            "wall_seconds": round(wall, 2), "particle_steps_per_second": particle_steps / wall,
            "fraction_of_time_full": round(full / wall, 3)}

# The load average beside the figures: on a shared CPU they follow it.
result = {"backend": backend, "device": device, "batch_size": batch_size,
          "load_average_before_after": [sys.argv[5], sys.argv[6]],
          "variants": [figures("fixed"), figures("refill")]}
f, r = result["variants"]
result["refill_over_fixed"] = r["particle_steps_per_second"] / f["particle_steps_per_second"]
print(json.dumps(result, indent=2))
EOF
