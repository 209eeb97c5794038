#!/usr/bin/env bash
# silo's CPU engine against LAMMPS on the same settled sphere bed (issue 27): particle-steps/s
# per core of LAMMPS (serial: one MPI rank, one thread) and of `silo simulate --threads 1` and
# `--threads 2`, on the static bed and during a discharge, alternating, REPEATS times each.
#
#   bench/vs_lammps.sh [STATE.ckpt] [--silo PATH] [--steps N] [--repeats K] [--orifice-mm D] [--hz F]
#
# STATE: a settled silo sphere state (default bench/states/spheres_n2000_seed1.ckpt), written for
# LAMMPS with `silo export`. silo: an already built silo (default build/app/silo). Installs
# Debian's lammps if `lmp` is missing, nothing else. dt = 1e-6 s, the paper's contact law on both
# (validation/lammps/in.common: LAMMPS's gamma = silo's gamma_n over the contact's effective
# mass). Static bed: silo's plate with a 5 mm hole (no sphere passes, f = 0), LAMMPS's zplane
# wall; discharge: the orifice of D mm (default 60) and rotation F Hz (default 0.64) on both,
# LAMMPS's plate the cone region of validation/lammps/in.discharge. Each code times its own step
# loop (LAMMPS: "Loop time"; silo: result.json's wall_seconds); particle-steps = particles at the
# start x steps on both.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
state="$root/bench/states/spheres_n2000_seed1.ckpt"
silo="build/app/silo"
steps=20000
repeats=3
orifice_mm=60
hz=0.64
while [[ $# -gt 0 ]]; do
  case "$1" in
    --silo) silo="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --orifice-mm) orifice_mm="$2"; shift 2 ;;
    --hz) hz="$2"; shift 2 ;;
    -*) echo "vs_lammps.sh: unknown option '$1' (allowed: --silo, --steps, --repeats, --orifice-mm, --hz)" >&2; exit 2 ;;
    *) state="$1"; shift ;;
  esac
done
[[ -x "$silo" ]] || { echo "vs_lammps.sh: --silo '$silo' is not an executable silo (build it first)" >&2; exit 2; }
[[ -f "$state" ]] || { echo "vs_lammps.sh: STATE '$state' is not a file" >&2; exit 2; }
[[ "$steps" =~ ^[1-9][0-9]*$ ]] || { echo "vs_lammps.sh: --steps '$steps' must be a positive integer" >&2; exit 2; }
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || { echo "vs_lammps.sh: --repeats '$repeats' must be a positive integer" >&2; exit 2; }
if ! command -v lmp >/dev/null; then
  echo "vs_lammps.sh: installing Debian's lammps" >&2
  if [[ $(id -u) -eq 0 ]]; then apt-get install -y lammps >/dev/null; else sudo apt-get install -y lammps >/dev/null; fi
fi
silo="$(cd "$(dirname "$silo")" && pwd)/$(basename "$silo")"
state="$(cd "$(dirname "$state")" && pwd)/$(basename "$state")"
shown="${state#"$root"/}"  # the state as printed: relative to the project where it lies inside it
work="$(mktemp -d "${TMPDIR:-/tmp}/silo_vs_lammps.XXXXXX")"
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1

summary="$("$silo" export "$state" --format lammps-data --out "$work/bed.data")"
read -r atoms diameter density silo_radius < <(python3 - "$summary" <<'PY'
import re, sys
m = re.search(r'wrote (\d+) atoms .* d = (\S+) m, density (\S+) kg/m\^3, silo radius (\S+) m', sys.argv[1])
print(*m.groups())
PY
)
dt=1e-6
read -r kn kt gn_pair gn_wall < <(python3 - "$diameter" "$density" <<'PY'
import math, sys
d, rho = map(float, sys.argv[1:3])
g, factor, e = 9.8, 2e5, 0.9
m = rho * math.pi / 6 * d ** 3
kn = factor * m * g / d
gamma_n = math.sqrt(2 * kn * m / ((math.pi / math.log(e)) ** 2 + 1))
print(f'{kn!r} {2 / 7 * kn!r} {gamma_n / (m / 2)!r} {gamma_n / m!r}')
PY
)
skin=$(python3 -c "print(0.15 * $diameter)")
orifice_radius=$(python3 -c "print($orifice_mm / 2000)")

# LAMMPS inputs: the bed as a data file (no contact histories: they start at zero), the contact
# law of validation/lammps/in.common, then the walls of the phase.
for phase in static discharge; do
  {
    echo "units si"; echo "atom_style sphere"; echo "atom_modify map array"; echo "boundary f f m"; echo "newton off"
    echo "read_data $work/bed.data"
    echo "include $root/validation/lammps/in.common"
    if [[ $phase == static ]]; then
      echo "fix bottom all wall/gran hooke/history $kn $kt $gn_wall $gn_wall 0.5 1 zplane 0.0 NULL"
    else
      echo "variable theta equal 2*PI*$hz*step*dt"
      echo "region plate cone z 0 0 $orifice_radius $(python3 -c "print($silo_radius + 0.01)") -1e-9 0 open 1 open 2 units box rotate v_theta 0 0 0 0 0 1"
      echo "fix plate all wall/gran/region hooke/history $kn $kt $gn_wall $gn_wall 0.5 1 region plate"
      echo "region deep block INF INF INF INF INF -$diameter units box"
      echo "fix remove all evaporate 1000 100000 deep 4242"
    fi
    echo "run $steps"
  } >"$work/in.$phase"
done
lammps_vars=(-var kn "$kn" -var kt "$kt" -var gn_pair "$gn_pair" -var gt_pair "$gn_pair" -var gn_wall "$gn_wall"
             -var gt_wall "$gn_wall" -var mu 0.5 -var dt "$dt" -var skin "$skin" -var silo_radius "$silo_radius")

# silo configs: the same particles and silo; the phase sets the orifice and the rotation.
for phase in static discharge; do
  if [[ $phase == static ]]; then d_orifice=0.005; f=0; else d_orifice=$(python3 -c "print($orifice_mm / 1000)"); f=$hz; fi
  cat >"$work/silo-$phase.json" <<JSON
{"name": "vs-lammps-$phase", "protocol": "discharge",
 "particles": {"shape": "sphere", "diameter": $diameter, "density": $density, "count": $atoms},
 "silo": {"diameter": $(python3 -c "print(2 * $silo_radius)"), "orifice_diameter": $d_orifice, "rotation_hz": $f},
 "time": {"dt": $dt, "max_time": $(python3 -c "print($steps * $dt)"), "snapshot_interval": 0},
 "discharge": {"initial_state": "$state"}}
JSON
done

results="$work/results"
run_lammps() {  # phase rep
  local log="$work/lammps-$1-$2.log"
  (cd "$work" && lmp -log "$log" -screen none -in "$work/in.$1" "${lammps_vars[@]}")
  python3 - "$log" "$1" <<'PY' >>"$results"
import re, sys
text = open(sys.argv[1]).read()
t, procs, steps, atoms = re.findall(r'Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms', text)[-1]
start = int(re.search(r'(\d+) atoms\n', text).group(1))
print('lammps', sys.argv[2], 1, int(steps), start, float(t))
PY
}
run_silo() {  # phase rep threads
  local out="$work/silo-$1-$2-t$3"
  "$silo" simulate "$work/silo-$1.json" --out "$out" --threads "$3" --quiet >"$out.log" 2>&1 || true
  python3 - "$out/result.json" "$1" "$3" "$atoms" <<'PY' >>"$results"
import json, sys
r = json.load(open(sys.argv[1]))
print('silo', sys.argv[2], sys.argv[3], r['steps'], sys.argv[4], r['wall_seconds'])
PY
}

load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
for rep in $(seq "$repeats"); do
  for phase in static discharge; do
    run_lammps "$phase" "$rep"
    run_silo "$phase" "$rep" 1
    run_silo "$phase" "$rep" 2
  done
done
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$results" "$shown" "$atoms" "$steps" "$load_before" "$load_after" <<'PY'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
print(f'state {sys.argv[2]}: {sys.argv[3]} spheres, {sys.argv[4]} steps of dt = 1e-6 s per run')
print(f'load average (1, 5, 15 min): before {sys.argv[5]}, after {sys.argv[6]}')
print(f"{'code':8} {'phase':10} {'threads':>7} {'runs':>4}  particle-steps/s per core (each run)          median")
rate = {}
for code, threads in (('lammps', '1'), ('silo', '1'), ('silo', '2')):
    for phase in ('static', 'discharge'):
        per_core = [int(r[3]) * int(r[4]) / float(r[5]) / int(threads)
                    for r in rows if r[0] == code and r[1] == phase and r[2] == threads]
        if not per_core:
            continue
        med = statistics.median(per_core)
        rate[code, threads, phase] = med
        each = ' '.join(f'{v:.3e}' for v in per_core)
        print(f'{code:8} {phase:10} {threads:>7} {len(per_core):>4}  {each:45} {med:.3e}')
for phase in ('static', 'discharge'):
    l, s1, s2 = (rate.get(k + (phase,)) for k in (('lammps', '1'), ('silo', '1'), ('silo', '2')))
    if l and s1 and s2:
        print(f'{phase}: silo/LAMMPS per core {s1 / l:.2f} (1 thread), {s2 / l:.2f} (2 threads); '
              f'silo 2 threads / 1 thread {2 * s2 / s1:.2f}x')
PY
