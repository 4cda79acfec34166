#!/usr/bin/python3
# Usage: tests/benchmarks/span_peak.py COMPONENT LABEL=CAMPAIGN_DIR [LABEL=CAMPAIGN_DIR ...]
"""Per run: the largest |omega| [deg/s] between 63 and 72 km (the REBR-4 record's span) of the body holding
COMPONENT (stitched through every split, like `component:COMPONENT`), one column per campaign. Prints CSV."""
import os, sys
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from component_tracks import component_tracks  # noqa: E402

SPAN_KM = (63.0, 72.0)


def span_peaks(path, component):
    peaks = []
    for track in component_tracks(path, component):
        inside = (track[0] >= SPAN_KM[0]) & (track[0] <= SPAN_KM[1]) if track is not None else None
        peaks.append(track[1][inside].max() if inside is not None and inside.any() else np.nan)
    return np.array(peaks)


if __name__ == '__main__':
    component = sys.argv[1]
    columns = [(a.split('=', 1)[0], span_peaks(a.split('=', 1)[1], component)) for a in sys.argv[2:]]
    print('run,' + ','.join(label for label, _ in columns))
    for run in range(len(columns[0][1])):
        print(f'{run},' + ','.join(f'{peaks[run]:.1f}' for _, peaks in columns))
