#!/usr/bin/env bash
# What the in-run analysis (docs/analysis-in-run.md) costs a run: the same discharge of a settled
# packing, once with the paper campaign's analysis (orifice averages, a_eff pairs and field maps
# every 50 ms) and once without, alternating, on one backend. Prints JSON: the driver's wall
# seconds of each run, their medians and the relative cost. Snapshots are off in both, as in the
# paper campaign, so the difference is the analysis alone.
#
#   bench/analysis_cost.sh SILO [--backend cuda|cpu] [--seconds S] [--repeats N]
#                          [--state STATE.ckpt] [--threads T] [--out DIR]
#
# Defaults: cuda, 0.2 s of discharge (2e5 steps at dt = 1e-6 s: four analysis instants and one
# field window open throughout), 2 repeats, the settled 10k-rod packing of bench/states, D = 60 mm,
# f = 0.32 Hz. DIR (default: a new temporary directory) keeps the runs.
set -euo pipefail

usage() { echo "usage: $0 SILO [--backend cuda|cpu] [--seconds S] [--repeats N] [--state STATE.ckpt] [--threads T] [--out DIR]" >&2; exit 2; }
[ $# -ge 1 ] || usage
silo=$1; shift
backend=cuda seconds=0.2 repeats=2 threads=0 out=""
state=$(cd "$(dirname "$0")" && pwd)/states/rods3.3_n10000_seed1.ckpt
while [ $# -gt 0 ]; do
    case "$1" in
        --backend) backend=$2 ;;
        --seconds) seconds=$2 ;;
        --repeats) repeats=$2 ;;
        --state) state=$2 ;;
        --threads) threads=$2 ;;
        --out) out=$2 ;;
        *) usage ;;
    esac
    shift 2 || usage
done
case "$backend" in cpu | cuda) ;; *) echo "--backend: '$backend' is not cpu or cuda" >&2; exit 2 ;; esac
[[ "$seconds" =~ ^[0-9]*\.?[0-9]+$ ]] || { echo "--seconds: '$seconds' is not a positive number" >&2; exit 2; }
[[ "$repeats" =~ ^[1-9][0-9]?$ ]] || { echo "--repeats: '$repeats' is not 1-99" >&2; exit 2; }
[[ "$threads" =~ ^[0-9]+$ ]] || { echo "--threads: '$threads' is not a whole number" >&2; exit 2; }
[ -f "$state" ] || { echo "--state: no file '$state'" >&2; exit 2; }
[ -x "$silo" ] || { echo "SILO: '$silo' is not an executable" >&2; exit 2; }
if [ -z "$out" ]; then out=$(mktemp -d); elif [ -e "$out" ]; then echo "--out: '$out' exists; nothing is overwritten" >&2; exit 2; fi
mkdir -p "$out"
state=$(cd "$(dirname "$state")" && pwd)/$(basename "$state")

# The paper campaign's discharge (configs/paper-campaign.json, rods L/d = 3.3) from the packing.
config() {  # $1: with (the in-run analysis) or without
    local analysis=""
    [ "$1" = with ] && analysis='"analysis": {"interval": 0.05,
      "orifice": {"height": 0.01, "aeff_bins": 20, "aeff_z_over_d_max": 5},
      "fields": {"nr": 40, "nz": 120, "half_width": 0.5, "times": [0.5, 2.5, 5.0]}},'
    cat <<EOF
{ "name": "analysis-cost-$1", "protocol": "discharge", $analysis
  "particles": {"shape": "spherocylinder", "aspect_ratio": 3.3, "length": 0.02, "count": 10000, "density": 620},
  "contact": {"friction": 0.5, "restitution": 0.9, "stiffness_factor": 2e5,
              "tangential_damping_ratio": 1.0, "tangential_stiffness_ratio": 0.2857142857142857},
  "silo": {"diameter": 0.19, "orifice_diameter": 0.06, "rotation_hz": 0.32},
  "time": {"dt": 1e-6, "max_time": $seconds, "snapshot_interval": 0, "sample_interval": 0.001},
  "discharge": {"initial_state": "$state", "stop_remaining_fraction": 0.55} }
EOF
}
config with > "$out/with.json"
config without > "$out/without.json"

thread_args=()
[ "$threads" -gt 0 ] && thread_args=(--threads "$threads")
wall() { sed -n 's/.*"wall_seconds": *\([0-9.eE+-]*\).*/\1/p' "$1/result.json"; }
declare -a with_s without_s
for r in $(seq 1 "$repeats"); do
    for v in without with; do
        "$silo" simulate "$out/$v.json" --out "$out/$v-$r" --backend "$backend" "${thread_args[@]}" --quiet > /dev/null
        if [ "$v" = with ]; then with_s+=("$(wall "$out/$v-$r")"); else without_s+=("$(wall "$out/$v-$r")"); fi
    done
done

median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
mw=$(median "${with_s[@]}")
mo=$(median "${without_s[@]}")
join() { local IFS=,; echo "$*"; }
cat <<EOF
{
  "backend": "$backend",
  "simulated_seconds": $seconds,
  "state": "$(basename "$state")",
  "wall_seconds_with_analysis": [$(join "${with_s[@]}")],
  "wall_seconds_without_analysis": [$(join "${without_s[@]}")],
  "median_with": $mw,
  "median_without": $mo,
  "relative_cost": $(awk -v a="$mw" -v b="$mo" 'BEGIN {printf "%.4f", a / b - 1}'),
  "runs": "$out"
}
EOF
