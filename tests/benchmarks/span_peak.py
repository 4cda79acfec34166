#!/usr/bin/python3
# Usage: tests/benchmarks/span_peak.py COMPONENT LABEL=CAMPAIGN_DIR [LABEL=CAMPAIGN_DIR ...]
"""Per run: the largest |omega| [deg/s] between 63 and 72 km (the REBR-4 record's span) of the body holding
COMPONENT (stitched through every split, like `component:COMPONENT`), one column per campaign. Prints CSV."""
import sys
import h5py, numpy as np

SPAN_KM = (63.0, 72.0)


def span_peaks(path, component):
    with h5py.File(path + '/campaign.h5', 'r') as f:
        n = len(f['runs']['run_id'])
        peaks = np.full(n, np.nan)
        for run in range(n):
            h, w = [], []
            for name, g in f['bodies'].items():
                if component not in name.split('+'):
                    continue
                lo, hi = g['run_offset'][run], g['run_offset'][run + 1]
                h.append(g['altitude_m'][lo:hi] / 1e3)
                w.append(np.degrees(np.linalg.norm(g['omega_B_rad_s'][lo:hi], axis=1)))
            if not h:
                continue
            h, w = np.concatenate(h), np.concatenate(w)
            inside = (h >= SPAN_KM[0]) & (h <= SPAN_KM[1])
            if inside.any():
                peaks[run] = w[inside].max()
    return peaks


if __name__ == '__main__':
    component = sys.argv[1]
    columns = [(a.split('=', 1)[0], span_peaks(a.split('=', 1)[1], component)) for a in sys.argv[2:]]
    print('run,' + ','.join(label for label, _ in columns))
    for run in range(len(columns[0][1])):
        print(f'{run},' + ','.join(f'{peaks[run]:.1f}' for _, peaks in columns))
