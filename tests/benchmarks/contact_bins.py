#!/usr/bin/python3
# Usage: tests/benchmarks/contact_bins.py CAMPAIGN_DIR [BINS]
"""How the two-hypothesis result moves with the contact model, for a campaign that samples `restitution` and
`friction` (configs/atv3/study_contact.toml). Per run: the largest |omega| [deg/s] between 63 and 72 km of
the body holding the REBR and of the body holding the equipped bay (tests/benchmarks/span_peak.py), and
whether each reaches the REBR-4 record's 300 deg/s. Per restitution bin (BINS equal widths on [0, 1],
default 3): runs, runs of each track reaching 300 deg/s, and the ratio of those fractions (the likelihood
ratio of a lower-bound row, docs/statistics.md). Then the Spearman rank correlation of each track's peak
with restitution and with friction. Prints CSV blocks."""
import os, sys
import h5py, numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from span_peak import span_peaks  # noqa: E402

RECORD_DEG_S = 300.0


def ranks(x):
    order = np.argsort(x, kind='stable')
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    return r


def spearman(x, y):
    ok = np.isfinite(x) & np.isfinite(y)
    return float(np.corrcoef(ranks(x[ok]), ranks(y[ok]))[0, 1]), int(ok.sum())


directory = sys.argv[1]
bins = int(sys.argv[2]) if len(sys.argv) > 2 else 3
with h5py.File(directory + '/campaign.h5', 'r') as f:
    restitution = f['inputs/restitution'][()].reshape(-1)
    friction = f['inputs/friction'][()].reshape(-1)
    status = f['runs/status'][()]
rebr, bay = span_peaks(directory, 'rebr'), span_peaks(directory, 'equipped_bay')
completed = status == 0
print('run,restitution,friction,status,rebr_peak_deg_s,equipped_bay_peak_deg_s')
for k in range(len(status)):
    print(f'{k},{restitution[k]:.4f},{friction[k]:.4f},{status[k]},{rebr[k]:.1f},{bay[k]:.1f}')
print()
print('restitution_low,restitution_high,completed_runs,rebr_reaching,equipped_bay_reaching,ratio_of_fractions')
edges = np.linspace(0.0, 1.0, bins + 1)
for low, high in zip(edges[:-1], edges[1:]):
    inside = completed & (restitution >= low) & (restitution < high if high < 1.0 else restitution <= high)
    n = int(inside.sum())
    a = int((rebr[inside] >= RECORD_DEG_S).sum())
    b = int((bay[inside] >= RECORD_DEG_S).sum())
    ratio = (a / b) if b > 0 else float('inf')
    print(f'{low:.3f},{high:.3f},{n},{a},{b},{ratio:.3g}')
print()
print('track,input,spearman_rho,runs')
for track, peaks in (('rebr', rebr), ('equipped_bay', bay)):
    for name, values in (('restitution', restitution), ('friction', friction)):
        rho, n = spearman(values[completed], peaks[completed])
        print(f'{track},{name},{rho:.3f},{n}')
