#!/usr/bin/python3
# Usage: tests/benchmarks/bench_ab.py BASE_BENCH NEW_BENCH FILTER [--rounds 3] [--core 0]
"""Two builds of one Google Benchmark program, back to back: ROUNDS interleaved runs of each (base, new,
base, new, ...) pinned to one core, then per benchmark the median CPU time of each and their ratio, as
CSV on stdout. Interleaving makes a load that comes and goes on the machine fall on both builds alike.

The aerothermo_bench names read BM_x/frequency/regime[/scene]: the columns facets, regime and scene are
decoded from them (frequency 3, 6, 13, 71: 180, 720, 3,380, 100,820 facets; regime 0/1/2 continuum,
transitional, free molecular; scene 0-3 alone, pair, dented, tandem)."""
import argparse
import csv
import io
import statistics
import subprocess

FACETS = {'3': 180, '6': 720, '13': 3380, '71': 100820}
REGIMES = {'0': 'continuum', '1': 'transitional', '2': 'free_molecular'}
SCENES = {'0': 'alone', '1': 'pair', '2': 'dented', '3': 'tandem'}


def run(binary, bench_filter, core):
    out = subprocess.run(['taskset', '-c', str(core), binary, f'--benchmark_filter={bench_filter}',
                          '--benchmark_min_time=0.2', '--benchmark_format=csv'],
                         check=True, capture_output=True, text=True).stdout
    return {r['name']: float(r['cpu_time']) for r in csv.DictReader(io.StringIO(out[out.index('name,'):]))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('base')
    ap.add_argument('new')
    ap.add_argument('filter')
    ap.add_argument('--rounds', type=int, default=3)
    ap.add_argument('--core', type=int, default=0)
    args = ap.parse_args()
    times = {'base': {}, 'new': {}}
    for _ in range(args.rounds):
        for label in ('base', 'new'):
            for name, t in run(getattr(args, label), args.filter, args.core).items():
                times[label].setdefault(name, []).append(t)
    print('benchmark,facets,regime,scene,base_cpu_us,new_cpu_us,speedup')
    for name, base_times in times['base'].items():
        if name not in times['new']:
            continue
        parts = name.split('/')
        b = statistics.median(base_times)
        n = statistics.median(times['new'][name])
        scene = SCENES[parts[3]] if len(parts) > 3 else 'alone'
        print(f'{parts[0]},{FACETS.get(parts[1], parts[1])},{REGIMES.get(parts[2], parts[2])},{scene},'
              f'{b:.3f},{n:.3f},{b / n:.2f}')


if __name__ == '__main__':
    main()
