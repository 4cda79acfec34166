#!/usr/bin/python3
# Usage: tests/benchmarks/run_ab.py CASE NAME=BREAKUP [NAME=BREAKUP ...] [--rounds 3] [--core 1]
"""Builds of `breakup` on one case, back to back: ROUNDS rounds, each running every build once in the
order given (`breakup run CASE -o DIR --quiet`, pinned to one core), then per run the run file's phase
times, steps and ray counters as CSV on stdout, followed by per build the median of each time and its
ratio to the first build's median. Interleaving makes a load that comes and goes on the machine fall on
every build alike. Also reports whether each run's /bodies group is identical (h5diff) to that of the
build named by --same-as (default the first) in the same round."""
import argparse
import csv
import statistics
import subprocess
import sys
import tempfile

import h5py

TIMES = ['aero_time_s', 'shadow_time_s', 'collision_time_s', 'wall_time_s']
COUNTS = ['steps_accepted', 'steps_rejected', 'shadow_rays', 'shadow_rays_traced', 'shadow_rays_proved']


def run_once(binary, case, core, out_dir):
    subprocess.run(['taskset', '-c', str(core), binary, 'run', case, '-o', out_dir, '--quiet'], check=True,
                   stdout=subprocess.DEVNULL)
    with h5py.File(f'{out_dir}/run.h5', 'r') as f:
        row = {k: float(f.attrs[k]) for k in TIMES}
        row.update({k: int(f.attrs[k]) if k in f.attrs else '' for k in COUNTS})
    return row


def bodies_identical(a_dir, b_dir):
    return subprocess.run(['h5diff', '-q', f'{a_dir}/run.h5', f'{b_dir}/run.h5', '/bodies', '/bodies'],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('case')
    ap.add_argument('builds', nargs='+', help='NAME=PATH of a breakup executable')
    ap.add_argument('--rounds', type=int, default=3)
    ap.add_argument('--core', type=int, default=1)
    ap.add_argument('--same-as', help='NAME of the build whose /bodies the others are compared with')
    args = ap.parse_args()
    builds = [b.split('=', 1) for b in args.builds]
    names = [name for name, _ in builds]
    reference = names.index(args.same_as) if args.same_as else 0
    writer = csv.writer(sys.stdout, lineterminator='\n')
    writer.writerow(['round', 'build'] + TIMES + ['aero_plus_shadow_s'] + COUNTS + [f'bodies_identical_to_{names[reference]}'])
    times = {name: [] for name, _ in builds}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(1, args.rounds + 1):
            rows = []
            for k, (name, binary) in enumerate(builds):
                out_dir = f'{tmp}/{r}_{k}'
                row = run_once(binary, args.case, args.core, out_dir)
                row['aero_plus_shadow_s'] = row['aero_time_s'] + row['shadow_time_s']
                times[name].append(row)
                rows.append((name, row, out_dir))
            for k, (name, row, out_dir) in enumerate(rows):
                same = bodies_identical(rows[reference][2], out_dir) if k != reference else ''
                writer.writerow([r, name] + [f'{row[t]:.6f}' for t in TIMES + ['aero_plus_shadow_s']] +
                                [row[c] for c in COUNTS] + [same])
    writer.writerow([])
    writer.writerow(['median', 'build'] + [f'{t} (ratio to {builds[0][0]})' for t in TIMES + ['aero_plus_shadow_s']])
    first = builds[0][0]
    for name, _ in builds:
        cells = []
        for t in TIMES + ['aero_plus_shadow_s']:
            value = statistics.median(row[t] for row in times[name])
            base = statistics.median(row[t] for row in times[first])
            cells.append(f'{value:.4f} ({value / base:.3f})')
        writer.writerow(['median', name] + cells)


if __name__ == '__main__':
    main()
