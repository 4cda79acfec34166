#!/usr/bin/python3
# Usage: tests/benchmarks/shadow_step_convergence.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]
"""|omega| [deg/s] of the body holding component equipped_bay at given flight times, one column per run
directory (runs of one case that differ only in engine.dt_max_s, engine.rtol/atol or engine.shadowing).
Shadow flags are computed once per step, so a run with shadowing converges in the step length, not in the
integrator's tolerance. Prints CSV."""
import sys
import h5py, numpy as np

TIMES_S = [20.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0]


def rate_against_time(path):
    t, w = [], []
    with h5py.File(path + '/run.h5', 'r') as f:
        for name, g in f['bodies'].items():
            if 'equipped_bay' in name.split('+'):
                t.append(g['t_s'][()])
                w.append(np.degrees(np.linalg.norm(g['omega_B_rad_s'][()], axis=1)))
    t, w = np.concatenate(t), np.concatenate(w)
    order = np.argsort(t, kind='stable')
    return t[order], w[order]


columns = [(a.split('=', 1)[0], rate_against_time(a.split('=', 1)[1])) for a in sys.argv[1:]]
print('t_s,' + ','.join(f'{label}_omega_deg_s' for label, _ in columns))
for time_s in TIMES_S:
    values = []
    for _, (t, w) in columns:
        values.append(f'{np.interp(time_s, t, w):.7f}' if t[0] <= time_s <= t[-1] else '')
    print(f'{time_s:.0f},' + ','.join(values))
