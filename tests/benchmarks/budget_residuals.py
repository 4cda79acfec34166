#!/usr/bin/python3
# Usage: tests/benchmarks/budget_residuals.py CAMPAIGN_DIR [FIRST_N_RUNS]
"""Per run: the largest relative budget residual over bodies and samples, |residual| / (|created| + sum |source|),
scale at least 1e-9 (docs/campaign.md /runs/budget_residual), recomputed from the run files in Python."""
import glob, sys
import h5py, numpy as np

BUDGETS = {
    'translation': ('energy_translation_created_J', ['work_aero_force_J', 'work_gravity_J', 'work_frame_J', 'work_held_force_J',
                    'energy_contacts_translation_J', 'energy_mass_loss_translation_J'], 'energy_translation_residual_J'),
    'rotation': ('energy_rotation_created_J', ['work_aero_moment_J', 'work_held_moment_J', 'energy_contacts_rotation_J',
                 'energy_mass_loss_rotation_J'], 'energy_rotation_residual_J'),
    'angular momentum': ('angular_momentum_created_I_N_m_s', ['angular_impulse_aero_I_N_m_s', 'angular_impulse_held_I_N_m_s',
                         'angular_momentum_contacts_I_N_m_s', 'angular_momentum_mass_loss_I_N_m_s'], 'angular_momentum_residual_I_N_m_s'),
}

def mag(x):
    return np.abs(x) if x.ndim == 1 else np.linalg.norm(x, axis=1)

print('run,translation,rotation,angular_momentum,worst_body,worst_budget,worst_t_s')
runs = sorted(glob.glob(sys.argv[1] + '/runs/run_*.h5'))[: int(sys.argv[2]) if len(sys.argv) > 2 else None]
for path in runs:
    f = h5py.File(path, 'r')
    worst = {k: (0.0, '', 0.0) for k in BUDGETS}
    for name, g in f['bodies'].items():
        for part, (created, sources, residual) in BUDGETS.items():
            scale = mag(g[created][()]) + sum(mag(g[s][()]) for s in sources)
            rel = mag(g[residual][()]) / np.maximum(scale, 1e-9)
            i = int(np.argmax(rel))
            if rel[i] > worst[part][0]:
                worst[part] = (float(rel[i]), name, float(g['t_s'][i]))
    part = max(worst, key=lambda k: worst[k][0])
    print(f"{int(path[-9:-3])},{worst['translation'][0]:.2e},{worst['rotation'][0]:.2e},{worst['angular momentum'][0]:.2e},"
          f"{worst[part][1]},{part},{worst[part][2]:.2f}")
