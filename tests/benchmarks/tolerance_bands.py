#!/usr/bin/python3
# Usage: tests/benchmarks/tolerance_bands.py LABEL=CAMPAIGN_DIR LABEL=CAMPAIGN_DIR
"""The rotation-rate bands the study's argument reads, from two campaigns of one seed that differ only in
the engine's tolerances: percentiles (50, 84.1, 97.7 %) across runs of |omega| [deg/s] at 70, 68, 66 and
64 km, of the REBR and of the body holding component equipped_bay (stitched through every split, like
`component:equipped_bay`), each with a 90 % bootstrap interval over runs (2,000 resamples, seed 1), and the
bootstrap interval of the difference between the two campaigns. Prints CSV."""
import os, sys
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from component_tracks import component_tracks  # noqa: E402

ALTITUDES_KM = [70.0, 68.0, 66.0, 64.0]
PERCENTILES = [50.0, 84.1, 97.7]


def rates(path, component):
    """|omega| [deg/s] at ALTITUDES_KM per run, of the body holding `component` at each sample."""
    tracks = component_tracks(path, component)
    out = np.full((len(tracks), len(ALTITUDES_KM)), np.nan)
    for run, track in enumerate(tracks):
        if track is None:
            continue
        h, w = track
        order = np.argsort(h)
        out[run] = np.interp(ALTITUDES_KM, h[order], w[order], left=np.nan, right=np.nan)
    return out


def percentile_with_ci(values, p, rng, resamples=2000):
    v = values[np.isfinite(values)]
    if len(v) < 2:
        return np.nan, np.nan, np.nan, v
    boot = [np.percentile(rng.choice(v, len(v)), p) for _ in range(resamples)]
    return np.percentile(v, p), np.percentile(boot, 5), np.percentile(boot, 95), v


(label_a, path_a), (label_b, path_b) = (a.split('=', 1) for a in sys.argv[1:3])
print(f'body,altitude_km,percentile,n_{label_a},{label_a}_deg_s,{label_a}_ci90_low,{label_a}_ci90_high,'
      f'n_{label_b},{label_b}_deg_s,{label_b}_ci90_low,{label_b}_ci90_high,difference_ci90_low,difference_ci90_high')
for component in ['rebr', 'equipped_bay']:
    ra, rb = rates(path_a, component), rates(path_b, component)
    for j, h in enumerate(ALTITUDES_KM):
        for p in PERCENTILES:
            rng = np.random.default_rng(1)
            a, alo, ahi, va = percentile_with_ci(ra[:, j], p, rng)
            b, blo, bhi, vb = percentile_with_ci(rb[:, j], p, rng)
            diff = [np.percentile(rng.choice(vb, len(vb)), p) - np.percentile(rng.choice(va, len(va)), p)
                    for _ in range(2000)] if len(va) > 1 and len(vb) > 1 else [np.nan]
            print(f'{component},{h:.0f},{p},{len(va)},{a:.1f},{alo:.1f},{ahi:.1f},{len(vb)},{b:.1f},{blo:.1f},{bhi:.1f},'
                  f'{np.percentile(diff, 5):.1f},{np.percentile(diff, 95):.1f}')
