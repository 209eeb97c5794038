#!/usr/bin/env python3
"""Figures of the LAMMPS side-by-side comparison, computed by one rule for both codes.

Reads a work directory made by compare.sh: the settled beds as LAMMPS data files
(silo-fill/settled.data from `silo export`, lammps-fill/settled.data from LAMMPS's write_data)
and, per discharge case, silo's exit times (run.h5, via h5dump) and LAMMPS's exit counts
(exits.txt, one line per sample interval). Prints a Markdown table.

Definitions (the same for both codes):
  packing fraction  solid volume of the spheres inside the cylinder of the silo's radius between
                    z_lo and z_hi (each sphere cut exactly by the two planes) over that volume;
  fill height       2 <z> of the centres (a column of uniform packing from 0 to H has <z> = H/2),
                    and the mean top (z + r) of the highest 2.5 % of the particles;
  Q                 exits counted on one grid of sample times (LAMMPS prints its count every
                    sample interval; silo's exit times are counted on the same grid); the window
                    runs from the first sample with 10 % of the particles out to the first with
                    40 % out (or to the run's last sample, if it ended before); Q = exited mass in
                    the window / its duration; the error is the standard error of Q over 5 equal
                    time blocks of the window.
"""
import json
import math
import re
import subprocess
import sys


def read_data_atoms(path):
    """(diameter, density, x, y, z) of every atom of a LAMMPS data file (atom_style sphere)."""
    atoms = []
    section = None
    with open(path) as f:
        f.readline()
        for line in f:
            text = line.split('#')[0].strip()
            if not text:
                continue
            if re.match(r'^[A-Za-z]', text):
                section = text.split()[0]
                continue
            if section == 'Atoms':
                w = text.split()
                atoms.append(tuple(float(v) for v in w[2:7]))
    return atoms


def slab_volume(zc, r, lo, hi):
    """Volume of the sphere (centre height zc, radius r) between the planes z = lo and z = hi."""
    a, b = max(lo, zc - r) - zc, min(hi, zc + r) - zc
    if b <= a:
        return 0.0
    return math.pi * ((r * r * b - b ** 3 / 3.0) - (r * r * a - a ** 3 / 3.0))


def bed_figures(path, silo_radius, z_lo, z_hi):
    atoms = read_data_atoms(path)
    solid = sum(slab_volume(z, d / 2, z_lo, z_hi) for d, _, _, _, z in atoms)
    phi = solid / (math.pi * silo_radius ** 2 * (z_hi - z_lo))
    zs = sorted(z for _, _, _, _, z in atoms)
    top = zs[-max(1, len(zs) // 40):]
    r = atoms[0][0] / 2
    return {
        'n': len(atoms),
        'phi': phi,
        'h_mean': 2.0 * sum(zs) / len(zs),
        'h_top': sum(top) / len(top) + r,
    }


def silo_exit_times(h5_path):
    out = subprocess.run(['h5dump', '-d', '/exits/time', '-y', '-w', '0', h5_path], check=True,
                         capture_output=True, text=True).stdout
    body = out.split('DATA {', 1)[1].split('}', 1)[0]
    return sorted(float(v) for v in body.replace(',', ' ').split())


def lammps_exit_counts(path):
    rows = []
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) == 2 and not line.startswith('#'):
                rows.append((float(w[0]), int(float(w[1]))))
    return rows


def counts_on_grid(times, grid):
    counts, k = [], 0
    for t in grid:
        while k < len(times) and times[k] <= t + 1e-12:
            k += 1
        counts.append(k)
    return counts


def flow_rate(grid, counts, n0, mass, lo_frac=0.1, hi_frac=0.4, blocks=5):
    def first_at(frac):
        for t, c in zip(grid, counts):
            if c >= frac * n0:
                return t, c
        return None

    a, b = first_at(lo_frac), first_at(hi_frac)
    if a is not None and b is None and grid:
        b = (grid[-1], counts[-1])  # the run ended first (max_time): the window ends with it
    result = {'exited': counts[-1] if counts else 0, 'end_time': grid[-1] if grid else 0.0}
    if a is None or b is None or b[0] <= a[0]:
        result['q'] = None
        return result
    (ta, ca), (tb, cb) = a, b
    result.update(q=mass * (cb - ca) / (tb - ta), t_begin=ta, t_end=tb)
    qs = []
    for j in range(blocks):
        t0, t1 = ta + (tb - ta) * j / blocks, ta + (tb - ta) * (j + 1) / blocks
        c0, c1 = counts_on_grid_at(grid, counts, t0), counts_on_grid_at(grid, counts, t1)
        qs.append(mass * (c1 - c0) / (t1 - t0))
    mean = sum(qs) / blocks
    result['q_err'] = math.sqrt(sum((q - mean) ** 2 for q in qs) / (blocks - 1) / blocks)
    return result


def counts_on_grid_at(grid, counts, t):
    c = 0
    for g, n in zip(grid, counts):
        if g <= t + 1e-12:
            c = n
    return c


def fmt(v, digits=4):
    return '-' if v is None else f'{v:.{digits}g}'


def main():
    if len(sys.argv) < 7:
        print('usage: analyse.py WORK SILO_RADIUS Z_LO Z_HI MASS CASE...', file=sys.stderr)
        return 2
    work, silo_radius, z_lo, z_hi, mass = sys.argv[1], *map(float, sys.argv[2:6])
    cases = sys.argv[6:]
    beds = {code: bed_figures(f'{work}/{code}-fill/settled.data', silo_radius, z_lo, z_hi)
            for code in ('silo', 'lammps')}
    print(f'| settled bed | silo | LAMMPS | LAMMPS / silo - 1 |')
    print('|---|---|---|---|')
    print(f"| particles | {beds['silo']['n']} | {beds['lammps']['n']} | |")
    for key, label in (('phi', f'packing fraction, {z_lo:g} m < z < {z_hi:g} m'),
                       ('h_mean', 'fill height 2<z> (m)'), ('h_top', 'top of the highest 2.5 % (m)')):
        s, l = beds['silo'][key], beds['lammps'][key]
        print(f'| {label} | {s:.4f} | {l:.4f} | {100 * (l / s - 1):+.2f} % |')
    print()
    print('| discharge | code | exited | end (s) | window (s) | Q (kg/s) | error (kg/s) |')
    print('|---|---|---|---|---|---|---|')
    for case in cases:
        lam = lammps_exit_counts(f'{work}/lammps-discharge-f{case}/exits.txt')
        silo_times = silo_exit_times(f'{work}/silo-discharge-f{case}/run.h5')
        with open(f'{work}/silo-discharge-f{case}/result.json') as f:
            silo_end = json.load(f)['simulated_time']
        # silo's grid: the sample times of LAMMPS's, up to the end of silo's run.
        step = lam[1][0] - lam[0][0]
        silo_grid = [step * (k + 1) for k in range(int(round(silo_end / step)))]
        n0 = beds['silo']['n']
        res = {'silo': flow_rate(silo_grid, counts_on_grid(silo_times, silo_grid), n0, mass),
               'LAMMPS': flow_rate([t for t, _ in lam], [c for _, c in lam], beds['lammps']['n'], mass)}
        for code, r in res.items():
            window = f"{r['t_begin']:.3f}-{r['t_end']:.3f}" if r.get('q') else '-'
            print(f"| f = {case} Hz | {code} | {r['exited']} | {r['end_time']:.3f} | {window} | "
                  f"{fmt(r.get('q'))} | {fmt(r.get('q_err'), 2)} |")
        s, l = res['silo'], res['LAMMPS']
        if s.get('q') and l.get('q'):
            diff = l['q'] - s['q']
            err = math.hypot(s['q_err'], l['q_err'])
            print(f"| f = {case} Hz | LAMMPS - silo | | | | {diff:+.4g} | {err:.2g} "
                  f"({abs(diff) / err if err > 0 else float('inf'):.1f} sigma) |")
    return 0


if __name__ == '__main__':
    sys.exit(main())
