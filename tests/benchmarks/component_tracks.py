"""The per-run track of the body holding a component, read from a campaign's campaign.h5 (the Python twin of
`component:X`, docs/statistics.md): each body whose '+'-joined name holds the component contributes its
samples of the run, so the track runs through every split."""
import h5py, numpy as np


def component_tracks(path, component):
    """Per run of DIR/campaign.h5: (altitude [km], |omega| [deg/s]) of the body holding `component`, or None
    for a run with fewer than two samples (a failed run keeps no track)."""
    with h5py.File(path + '/campaign.h5', 'r') as f:
        bodies = [g for name, g in f['bodies'].items() if component in name.split('+')]
        offsets = [g['run_offset'][()] for g in bodies]
        altitude = [g['altitude_m'][()] / 1e3 for g in bodies]
        omega = [np.degrees(np.linalg.norm(g['omega_B_rad_s'][()], axis=1)) for g in bodies]
        runs = len(f['runs']['run_id'])
    tracks = []
    for run in range(runs):
        pieces = [(a[o[run]:o[run + 1]], w[o[run]:o[run + 1]]) for o, a, w in zip(offsets, altitude, omega)]
        h = np.concatenate([p[0] for p in pieces]) if pieces else np.zeros(0)
        w = np.concatenate([p[1] for p in pieces]) if pieces else np.zeros(0)
        tracks.append((h, w) if len(h) >= 2 else None)
    return tracks
