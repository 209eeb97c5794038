#!/usr/bin/env bash
# LAMMPS side by side (docs/validation.md, "LAMMPS side by side"): both codes from the same
# initial lattice of 2000 spheres, the same contact law and walls; prints the settled bed (fill
# height, packing fraction) and the discharge rate Q with its error for each rotation case.
#
#   validation/lammps/compare.sh [--silo PATH] [--work DIR] [--threads N] [--cases "0.64 0"]
#
# silo: an already built silo (default build/app/silo). LAMMPS: Debian's `lmp` (apt-get install
# lammps, GRANULAR package), serial. The two codes of one stage run at the same time (one core
# each on a 2-core machine); the stages run one after the other. Nothing is written outside WORK.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
silo=build/app/silo
work=lammps-compare
threads=1
cases="0.64 0"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --silo) silo="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --cases) cases="$2"; shift 2 ;;
    *) echo "compare.sh: unknown argument '$1' (allowed: --silo PATH, --work DIR, --threads N, --cases LIST)" >&2; exit 2 ;;
  esac
done
[[ -x "$silo" ]] || { echo "compare.sh: --silo '$silo' is not an executable silo (build it first)" >&2; exit 2; }
command -v lmp >/dev/null || { echo "compare.sh: lmp not found (apt-get install -y lammps)" >&2; exit 2; }
command -v h5dump >/dev/null || { echo "compare.sh: h5dump not found (apt-get install -y hdf5-tools)" >&2; exit 2; }
[[ -e "$work" ]] && { echo "compare.sh: --work '$work' exists; choose a new directory" >&2; exit 2; }
silo="$(cd "$(dirname "$silo")" && pwd)/$(basename "$silo")"
mkdir -p "$work/configs"
work="$(cd "$work" && pwd)"
cp "$here"/silo-*.json "$work/configs/"

# The model's numbers (PHYSICS.md; engine/physics/contact_params.hpp): d, density, g, k_n factor,
# restitution; LAMMPS's damping is gamma (1/s) times the contact's effective mass (m/2 for a pair,
# m for a wall), silo's gamma_n is in kg/s for both.
read -r mass kn kt gn_pair gn_wall settle_energy < <(python3 - <<'PY'
import math
d, rho, g, factor, e, kt_ratio = 0.0099, 620.0, 9.8, 2e5, 0.9, 2.0 / 7.0
m = rho * math.pi / 6 * d ** 3
kn = factor * m * g / d
gamma_n = math.sqrt(2 * kn * m / ((math.pi / math.log(e)) ** 2 + 1))
print(f'{m!r} {kn!r} {kt_ratio * kn!r} {gamma_n / (m / 2)!r} {gamma_n / m!r} {1e-4 * m * g * d!r}')
PY
)
dt=5e-6
sample_steps=200   # 1 ms: silo's sample_interval, the exit-count grid of both
common=(-var here "$here" -var kn "$kn" -var kt "$kt" -var gn_pair "$gn_pair" -var gt_pair "$gn_pair"
        -var gn_wall "$gn_wall" -var gt_wall "$gn_wall" -var mu 0.5 -var dt "$dt" -var skin 0.001485
        -var silo_radius 0.0475 -var sample_steps "$sample_steps")
echo "m = $mass kg, k_n = $kn N/m, k_t = $kt N/m, LAMMPS gamma: pair $gn_pair 1/s, wall $gn_wall 1/s; dt = $dt s"

timed() {  # timed NAME COMMAND...: runs it with its output in WORK/NAME.log, records the wall time
  local name="$1"; shift
  local t0=$SECONDS
  if "$@" >"$work/$name.log" 2>&1; then :; else echo "$name: exit $? (see $work/$name.log)" >>"$work/failures"; fi
  echo "$name $((SECONDS - t0)) s" >>"$work/times"
}

# 1. The initial lattice: silo's fill gas after one step, written for LAMMPS.
"$silo" simulate "$work/configs/silo-lattice.json" --out "$work/silo-lattice" --threads 1 --quiet >/dev/null 2>&1 || true
"$silo" export "$work/silo-lattice/final_state.ckpt" --format lammps-data --out "$work/lattice.data"

# 2. Both fills at once.
mkdir -p "$work/lammps-fill"
timed silo-fill "$silo" simulate "$work/configs/silo-fill.json" --out "$work/silo-fill" --threads "$threads" --quiet &
timed lammps-fill lmp -log "$work/lammps-fill/log.lammps" -screen none -in "$here/in.fill" "${common[@]}" \
  -var lattice "$work/lattice.data" -var out "$work/lammps-fill" -var max_time 3.0 -var settle_energy "$settle_energy" &
wait
"$silo" export "$work/silo-fill/final_state.ckpt" --format lammps-data --out "$work/silo-fill/settled.data" >/dev/null

# 3. The discharges, one case at a time, both codes at once.
for f in $cases; do
  max_time=$(python3 -c "import json; print(json.load(open('$work/configs/silo-discharge-f$f.json'))['time']['max_time'])")
  mkdir -p "$work/lammps-discharge-f$f"
  timed "silo-discharge-f$f" "$silo" simulate "$work/configs/silo-discharge-f$f.json" --out "$work/silo-discharge-f$f" \
    --threads "$threads" --quiet &
  timed "lammps-discharge-f$f" lmp -log "$work/lammps-discharge-f$f/log.lammps" -screen none -in "$here/in.discharge" \
    "${common[@]}" -var restart "$work/lammps-fill/settled.restart" -var out "$work/lammps-discharge-f$f" \
    -var orifice_radius 0.02 -var rotation_hz "$f" -var max_time "$max_time" -var stop_exits 800 &
  wait
done

echo "wall times:"; cat "$work/times"
[[ -f "$work/failures" ]] && cat "$work/failures"
grep -h "FILL END\|DISCHARGE END" "$work"/lammps-*/log.lammps || true
python3 "$here/analyse.py" "$work" 0.0475 0.02 0.12 "$mass" $cases | tee "$work/summary.md"
