#!/usr/bin/python3
# Usage: tests/benchmarks/bay_spin_budget.py CAMPAIGN_DIR [LABEL] (reads CAMPAIGN_DIR/runs/run_*.h5)
"""Per-run rotational-energy budget of the body holding the equipped bay, from 72 km to the end of the run."""
import glob, sys
import h5py, numpy as np

SOURCES = ['work_aero_moment_J', 'work_held_moment_J', 'energy_contacts_rotation_J',
           'energy_mass_loss_rotation_J', 'energy_rotation_residual_J']

def chain(f):
    """The bodies holding equipped_bay, in time order."""
    b = f['bodies']
    names = [n for n in b if 'equipped_bay' in n.split('+')]
    return sorted(names, key=lambda n: b[n]['t_s'][0])

def rate_at(f, names, alt_km):
    for n in names:
        g = f['bodies'][n]
        h = g['altitude_m'][()] / 1e3
        w = np.linalg.norm(g['omega_B_rad_s'][()], axis=1) * 180 / np.pi
        if h[0] >= alt_km >= h[-1]:
            return float(np.interp(-alt_km, -h, w))
    return float('nan')

def budget(path, start_km=72.0):
    f = h5py.File(path, 'r')
    names = chain(f)
    parts = dict.fromkeys(SOURCES + ['split'], 0.0)
    e_start = None
    prev_e_end = None
    for n in names:
        g = f['bodies'][n]
        h = g['altitude_m'][()] / 1e3
        e = g['energy_rotation_J'][()]
        idx = np.nonzero(h <= start_km)[0]
        if len(idx) == 0:
            continue
        i0 = idx[0]
        if e_start is None:
            e_start = e[i0]
        elif i0 == 0:
            parts['split'] += g['energy_rotation_created_J'][0] - prev_e_end
        for s in SOURCES:
            col = g[s][()]
            parts[s] += col[-1] - col[i0]
        prev_e_end = e[-1]
    total = prev_e_end - e_start
    rates = [rate_at(f, names, a) for a in (72, 70, 68, 66, 64)]
    return e_start, prev_e_end, total, parts, rates

rows = []
for path in sorted(glob.glob(sys.argv[1] + '/runs/run_*.h5')):
    rows.append((int(path[-9:-3]),) + budget(path))
label = sys.argv[2] if len(sys.argv) > 2 else ''
print(f'# {label}: rotational energy of the body holding equipped_bay from 72 km to the end [kJ], by source; |omega| [deg/s]')
print('run,E72_kJ,Eend_kJ,dE_kJ,aero_moment_kJ,held_moment_kJ,contacts_kJ,mass_loss_kJ,split_kJ,residual_kJ,w72,w70,w68,w66,w64')
for run, e0, e1, tot, p, r in rows:
    print(f"{run},{e0/1e3:.3f},{e1/1e3:.3f},{tot/1e3:.3f},{p['work_aero_moment_J']/1e3:.3f},{p['work_held_moment_J']/1e3:.3f},"
          f"{p['energy_contacts_rotation_J']/1e3:.3f},{p['energy_mass_loss_rotation_J']/1e3:.3f},{p['split']/1e3:.3f},"
          f"{p['energy_rotation_residual_J']/1e3:.4f}," + ','.join(f'{x:.1f}' for x in r))
A = np.array([[p['work_aero_moment_J'], p['work_held_moment_J'], p['energy_contacts_rotation_J'],
               p['energy_mass_loss_rotation_J'], p['split'], tot] for _, _, _, tot, p, _ in rows]) / 1e3
print(f'# n = {len(rows)}; median over runs [kJ]: aero {np.median(A[:,0]):.2f} held {np.median(A[:,1]):.2f} contacts {np.median(A[:,2]):.2f} '
      f'mass_loss {np.median(A[:,3]):.2f} split {np.median(A[:,4]):.2f} total {np.median(A[:,5]):.2f}')
print(f'# sum over runs [kJ]: aero {A[:,0].sum():.1f} held {A[:,1].sum():.1f} contacts {A[:,2].sum():.1f} mass_loss {A[:,3].sum():.1f} split {A[:,4].sum():.1f} total {A[:,5].sum():.1f}')
print(f'# runs where the aero moment is the largest positive source: {int(np.sum((A[:,0] >= A[:,1]) & (A[:,0] >= A[:,2]) & (A[:,0] > 0)))} of {len(rows)}')
W = np.array([r for *_, r in rows])
for k, a in enumerate((72, 70, 68, 66, 64)):
    w = W[:, k][np.isfinite(W[:, k])]
    print(f'# |omega| at {a} km over {len(w)} runs: median {np.median(w):.1f} p84.1 {np.percentile(w, 84.1):.1f} p97.7 {np.percentile(w, 97.7):.1f} max {w.max():.1f} deg/s')
