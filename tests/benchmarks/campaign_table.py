#!/usr/bin/env python3
"""Per-run table of an ATV-3 campaign directory: deepest interpenetration (the engine's monitor), wall
time, steps, contact steps, and whether the REBR leaves its bay.

Usage: /usr/bin/python3 tests/benchmarks/campaign_table.py DIR [DIR2]
With two directories the rows are put side by side (before / after). "Leaves" means the REBR's centre of
mass ends more than 4 m from the equipped bay's (the bay's radius is 2.25 m; the REBR sits 1.6 m from the
bay's centre of mass when released) or its final shadowed fraction is below 0.5.
"""
import glob
import os
import sys

import h5py
import numpy as np


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def run_row(path):
    with h5py.File(path, "r") as f:
        a = f.attrs
        bodies = f["bodies"]
        leaves = "-"
        if "rebr" in bodies and "equipped_bay" in bodies:
            rebr = bodies["rebr"]
            bay = bodies["equipped_bay"]
            gap_m = np.linalg.norm(rebr["r_BF_F_m"][-1] - bay["r_BF_F_m"][-1])
            shadowed = rebr["shadowed_fraction"][-1]
            leaves = "leaves" if gap_m > 4.0 or shadowed < 0.5 else "stays"
            leaves += f" ({gap_m:.1f} m, {shadowed:.2f})"
        pair = ""
        if a.get("max_interpenetration_m", 0.0) > 0.0 and "deepest_interpenetration_body_inside" in a:
            pair = (f"{text(a['deepest_interpenetration_body_inside'])} in "
                    f"{text(a['deepest_interpenetration_body_solid'])} at "
                    f"{a['deepest_interpenetration_t_s']:.1f} s")
        return {
            "run": int(a["run_id"]) if "run_id" in a else -1,
            "status": text(a["status"]),
            "depth_m": float(a.get("max_interpenetration_m", float("nan"))),
            "pair": pair,
            "wall_s": float(a["wall_time_s"]),
            "steps": int(a["steps_accepted"]),
            "contact_steps": int(a["contact_steps"]),
            "leaves": leaves,
        }


def table(directory):
    return {r["run"]: r for r in map(run_row, sorted(glob.glob(os.path.join(directory, "runs", "run_*.h5"))))}


def main():
    dirs = sys.argv[1:]
    tables = [table(d) for d in dirs]
    runs = sorted(set().union(*tables))
    for d in dirs:
        print(f"# {d}")
    header = "| run |" + "|".join(
        f" depth_m {i} | wall_s {i} | steps {i} | contact steps {i} | REBR {i} | status {i} |" for i in range(len(dirs)))
    print(header)
    print("|" + "---|" * (1 + 6 * len(dirs)))
    for run in runs:
        cells = [f"| {run} |"]
        for t in tables:
            r = t.get(run)
            if r is None:
                cells.append(" - | - | - | - | - | - |")
                continue
            cells.append(f" {r['depth_m']:.4f} | {r['wall_s']:.1f} | {r['steps']} | {r['contact_steps']} | "
                         f"{r['leaves']} | {r['status']} |")
        print("".join(cells))
    for i, t in enumerate(tables):
        rows = list(t.values())
        depths = np.array([r["depth_m"] for r in rows])
        walls = np.array([r["wall_s"] for r in rows])
        print(f"# {dirs[i]}: {len(rows)} runs, {np.sum(depths > 0.02)} deeper than 2 cm, deepest {depths.max():.4f} m; "
              f"wall sum {walls.sum():.1f} s, median {np.median(walls):.1f} s, max {walls.max():.1f} s; "
              f"REBR leaves in {sum(r['leaves'].startswith('leaves') for r in rows)}")
        for r in rows:
            if r["pair"] and r["depth_m"] > 0.02:
                print(f"#   run {r['run']}: {r['depth_m']:.3f} m, {r['pair']}")


if __name__ == "__main__":
    main()
