#!/usr/bin/python3
# Usage: tests/benchmarks/tolerance_study.py LABEL=CAMPAIGN_DIR [LABEL=CAMPAIGN_DIR ...]
"""Per run of each campaign (same seed, different engine tolerances): wall time, accepted steps and aero
evaluations (from the run file: the cost that does not depend on the machine's load), the largest relative
budget residual (campaign.h5 /runs/budget_residual), and the rotation rates the study's argument reads:
|omega| of the REBR and of the equipped bay at 66 km and their peaks below 72 km [deg/s]. Prints CSV."""
import sys
import h5py, numpy as np


def rate_at(f, body, run, altitude_km):
    if body not in f['bodies']:
        return float('nan'), float('nan')
    g = f['bodies'][body]
    lo, hi = g['run_offset'][run], g['run_offset'][run + 1]
    if hi - lo < 2:
        return float('nan'), float('nan')
    h_km = g['altitude_m'][lo:hi] / 1e3
    w = np.degrees(np.linalg.norm(g['omega_B_rad_s'][lo:hi], axis=1))
    below = h_km <= 72.0
    peak = float(w[below].max()) if below.any() else float('nan')
    order = np.argsort(h_km)
    at = float(np.interp(altitude_km, h_km[order], w[order], left=np.nan, right=np.nan))
    return at, peak


print('label,run,status,wall_s,steps_accepted,aero_evaluations,budget_residual,budget_residual_body,rebr_omega_66km_deg_s,rebr_peak_deg_s,'
      'equipped_bay_omega_66km_deg_s,equipped_bay_peak_deg_s')
for arg in sys.argv[1:]:
    label, path = arg.split('=', 1)
    f = h5py.File(path + '/campaign.h5', 'r')
    runs = f['runs']
    for i, run in enumerate(runs['run_id'][()]):
        status = runs['status'][i]
        status = status.decode() if isinstance(status, bytes) else str(status)
        body = runs['budget_residual_body'][i]
        body = body.decode() if isinstance(body, bytes) else str(body)
        with h5py.File(f'{path}/runs/run_{run:06d}.h5', 'r') as run_file:
            steps, evaluations = run_file.attrs['steps_accepted'], run_file.attrs['aero_evaluations']
        rebr = rate_at(f, 'rebr', i, 66.0)
        bay = rate_at(f, 'equipped_bay', i, 66.0)
        print(f'{label},{run},{status},{runs["wall_s"][i]:.2f},{int(steps)},{int(evaluations)},{runs["budget_residual"][i]:.3e},{body},'
              f'{rebr[0]:.1f},{rebr[1]:.1f},{bay[0]:.1f},{bay[1]:.1f}')
