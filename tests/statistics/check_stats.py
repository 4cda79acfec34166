#!/usr/bin/python3
"""Independent numpy recomputation of /stats in DIR/campaign.h5 (docs/statistics.md), exit status 1 on any
mismatch. Bands: per run, values on the fixed grids (linear interpolation in time; the first descending
crossing in altitude), then count, mean, std (ddof 1), min, max and np.percentile (linear = Hyndman-Fan type 7)
per grid point; pair bands against time and against altitude (at the first body's crossing time); np.histogram
per time bin. Scalars: count, mean, std, min, max, the 95 % t-interval of the mean (the Student-t quantile by
bisection on the regularised incomplete beta function, so no scipy) and np.percentile. Values agree to 1e-12
relative to the largest magnitude of the values summarised (angles: 180 deg), as sums and interpolations
round differently in numpy; counts exactly."""
import math
import sys

import h5py
import numpy as np

PROBABILITIES = np.array([0.0013498980316301, 0.0227501319481792, 0.1586552539314571, 0.5, 0.8413447460685429,
                          0.9772498680518208, 0.9986501019683699])
RELATIVE = 1e-12
failures = []


def euler_deg(q, lat_deg, lon_deg):
    """3-2-1 roll, pitch, yaw of R_NB = R_NF R_FB."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    r_fb = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    p, l = np.radians(lat_deg), np.radians(lon_deg)
    north = np.stack([-np.sin(p) * np.cos(l), -np.sin(p) * np.sin(l), np.cos(p)], -1)
    east = np.stack([-np.sin(l), np.cos(l), np.zeros_like(l)], -1)
    down = np.stack([-np.cos(p) * np.cos(l), -np.cos(p) * np.sin(l), -np.sin(p)], -1)
    r_nf = np.stack([north, east, down], -2)
    r = r_nf @ r_fb
    roll = np.arctan2(r[:, 2, 1], r[:, 2, 2])
    pitch = np.arcsin(np.clip(-r[:, 2, 0], -1, 1))
    yaw = np.arctan2(r[:, 1, 0], r[:, 0, 0])
    return np.degrees(roll), np.degrees(pitch), np.degrees(yaw)


def sample_track(track, index, weight):
    """Values of the checked quantities at (index, weight) locations (index < 0: not live)."""
    live = index >= 0
    i = np.where(live, index, 0)
    j = np.minimum(i + 1, len(track["t_s"]) - 1)
    w = np.where(live, weight, 0.0)

    def lerp(column):
        a, b = column[i], column[j]
        if column.ndim == 2:
            return (1 - w)[:, None] * a + w[:, None] * b
        return (1 - w) * a + w * b

    omega = np.degrees(lerp(track["omega_B_rad_s"]))
    q0, q1 = track["q_FB_wxyz"][i], track["q_FB_wxyz"][j]
    sign = np.where(np.sum(q0 * q1, axis=1) < 0, -1.0, 1.0)
    q = (1 - w)[:, None] * q0 + (w * sign)[:, None] * q1
    lon0, lon1 = track["longitude_deg"][i], track["longitude_deg"][j]
    dlon = lon1 - lon0
    dlon -= 360.0 * np.round(dlon / 360.0)
    roll, pitch, yaw = euler_deg(q, lerp(track["latitude_deg"]), lon0 + w * dlon)
    values = {
        "omega_norm_deg_s": np.linalg.norm(omega, axis=1),
        "omega_x_deg_s": omega[:, 0], "omega_y_deg_s": omega[:, 1], "omega_z_deg_s": omega[:, 2],
        "roll_deg": roll, "pitch_deg": pitch, "yaw_deg": yaw,
        "speed_m_s": lerp(track["speed_m_s"]), "temperature_K": lerp(track["temperature_K"]),
        "heat_flux_max_W_m2": lerp(track["heat_flux_max_W_m2"]), "drag_N": lerp(track["drag_N"]),
        "mass_kg": lerp(track["mass_kg"]),
    }
    return {k: np.where(live, v, np.nan) for k, v in values.items()}


def sample_names():
    return ("omega_norm_deg_s", "omega_x_deg_s", "omega_y_deg_s", "omega_z_deg_s", "roll_deg", "pitch_deg", "yaw_deg",
            "speed_m_s", "temperature_K", "heat_flux_max_W_m2", "drag_N", "mass_kg")


def time_locations(t, grid):
    index = np.full(grid.shape, -1)
    weight = np.zeros(grid.shape)
    if len(t) == 0:
        return index, weight
    live = (grid >= t[0]) & (grid <= t[-1])
    i = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 1)
    at_end = i == len(t) - 1
    nxt = np.minimum(i + 1, len(t) - 1)
    span = np.where(at_end, 1.0, t[nxt] - t[i])
    weight = np.where(at_end, 0.0, (grid - t[i]) / span)
    return np.where(live, i, -1), np.where(live, weight, 0.0)


def altitude_locations(h, grid):
    index = np.full(grid.shape, -1)
    weight = np.zeros(grid.shape)
    for g, level in enumerate(grid):
        below = np.nonzero(h <= level)[0]
        if len(below) == 0:
            continue
        first = below[0]
        if first == 0:
            if h[0] == level:
                index[g], weight[g] = 0, 0.0
            continue
        index[g] = first - 1
        weight[g] = (h[first - 1] - level) / (h[first - 1] - h[first])
    return index, weight


def compare(label, got, expected, exact=False, scale=None):
    """Exact, or within RELATIVE * scale (default: the largest magnitude in expected)."""
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if got.shape != expected.shape:
        failures.append(f"{label}: shape {got.shape} != {expected.shape}")
        return
    if exact:
        bad = ~((got == expected) | (np.isnan(got) & np.isnan(expected)))
    else:
        if scale is None:
            finite = expected[np.isfinite(expected)]
            scale = np.max(np.abs(finite)) if finite.size else 0.0
        tolerance = RELATIVE * scale
        with np.errstate(invalid="ignore"):
            bad = ~((np.abs(got - expected) <= tolerance) | (np.isnan(got) & np.isnan(expected)))
    if np.any(bad):
        where = np.argwhere(bad)[:3].tolist()
        failures.append(f"{label}: mismatch at {where}: {got[bad][:3]} != {expected[bad][:3]}")


def lerp_at(t, column, x):
    """column at times x by (1 - w) a + w b between the samples around x (NaN outside [t0, t_end])."""
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 1)
    j = np.minimum(i + 1, len(t) - 1)
    span = np.where(j > i, t[j] - t[i], 1.0)
    w = np.where((j > i) & (x != t[i]), (x - t[i]) / span, 0.0)
    if column.ndim == 2:
        value = (1 - w)[:, None] * column[i] + w[:, None] * column[j]
    else:
        value = (1 - w) * column[i] + w * column[j]
    live = (x >= t[0]) & (x <= t[-1])
    return np.where(live[:, None] if column.ndim == 2 else live, value, np.nan)


def incomplete_beta(a, b, x):
    """Regularised I_x(a, b) by the continued fraction (modified Lentz), Numerical Recipes 6.4."""
    if x <= 0.0 or x >= 1.0:
        return 0.0 if x <= 0.0 else 1.0
    if x > (a + 1.0) / (a + b + 2.0):
        return 1.0 - incomplete_beta(b, a, 1.0 - x)
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)) / a
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    f = d
    for m in range(1, 10000):
        for numerator in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                          -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            f *= c * d
        if abs(c * d - 1.0) < 1e-16:
            break
    return front * f


def student_t_quantile(p, degrees):
    """t with P(T <= t) = p (p > 0.5) by bisection; P(T > t) = I_{nu / (nu + t^2)}(nu / 2, 1 / 2) / 2."""
    low, high = 0.0, 1e3
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high):
            break
        upper_tail = 0.5 * incomplete_beta(0.5 * degrees, 0.5, degrees / (degrees + middle * middle))
        low, high = (middle, high) if 1.0 - upper_tail < p else (low, middle)
    return 0.5 * (low + high)


def check_scalars(f, stats):
    names = [n.decode() for n in stats["scalars/names"][:]]
    completed = f["runs/status"][:] == 0
    got = {key: stats[f"scalars/{key}"][:] for key in
           ("count", "mean", "std", "min", "max", "mean_low", "mean_high", "percentiles")}
    for s, name in enumerate(names):
        v = f[f"scalars/{name}"][:]
        v = v[completed & np.isfinite(v)]
        n = len(v)
        compare(f"scalars/{name}/count", got["count"][s], n, exact=True)
        if n < 2:
            continue
        mean, std = np.mean(v), np.std(v, ddof=1)
        half = student_t_quantile(0.975, n - 1) * std / math.sqrt(n)
        scale = np.max(np.abs(v))  # the mean may be near zero: tolerances relative to the values
        for key, expected in (("mean", mean), ("std", std), ("min", np.min(v)), ("max", np.max(v)),
                              ("mean_low", mean - half), ("mean_high", mean + half)):
            if abs(got[key][s] - expected) > RELATIVE * scale:
                failures.append(f"scalars/{name}/{key}: {got[key][s]!r} != {expected!r}")
        compare(f"scalars/{name}/percentiles", got["percentiles"][s], np.percentile(v, PROBABILITIES * 100),
                scale=scale)
    return len(names)


def check_band(label, band, values):
    """values [G, runs] with NaN where not live. Tolerances relative to the largest run value, and for angles
    to 180 deg (an angle that is 0 exactly comes out as rounding noise of asin/atan2 in both codes)."""
    live = np.sum(~np.isnan(values), axis=1)
    compare(label + "/live", band["live"][:], live, exact=True)
    scale = np.nanmax(np.abs(values)) if np.any(live) else 0.0
    if label.endswith("_deg"):
        scale = max(scale, 180.0)
    with np.errstate(all="ignore"):
        mean = np.array([np.mean(v[~np.isnan(v)]) if n > 0 else np.nan for v, n in zip(values, live)])
        std = np.array([np.std(v[~np.isnan(v)], ddof=1) if n > 1 else np.nan for v, n in zip(values, live)])
        lo = np.array([np.min(v[~np.isnan(v)]) if n > 0 else np.nan for v, n in zip(values, live)])
        hi = np.array([np.max(v[~np.isnan(v)]) if n > 0 else np.nan for v, n in zip(values, live)])
        pct = np.array([np.percentile(v[~np.isnan(v)], PROBABILITIES * 100) if n > 0 else np.full(7, np.nan)
                        for v, n in zip(values, live)])
    compare(label + "/mean", band["mean"][:], mean, scale=scale)
    compare(label + "/std", band["std"][:], std, scale=scale)
    compare(label + "/min", band["min"][:], lo, scale=scale)
    compare(label + "/max", band["max"][:], hi, scale=scale)
    compare(label + "/percentiles", band["percentiles"][:], pct, scale=scale)


def run_tracks(f, name, runs):
    """Per run the columns of a track: /bodies/<name>, or for component:X (docs/statistics.md) the tracks of
    the bodies whose '+'-joined name holds X, in time order, each ending before the next one's first time."""
    if name.startswith("component:"):
        names = [b for b in f["bodies"] if name[len("component:"):] in b.split("+")]
    else:
        names = [name]
    parts = []
    for body in names:
        group = f["bodies"][body]
        offsets = group["run_offset"][:]
        columns = {k: group[k][:] for k in group if k != "run_offset" and isinstance(group[k], h5py.Dataset)}
        parts.append([{c: v[int(offsets[k]):int(offsets[k + 1])] for c, v in columns.items()} for k in range(runs)])
    tracks = []
    for k in range(runs):
        pieces = sorted((p[k] for p in parts if len(p[k]["t_s"])), key=lambda t: t["t_s"][0])
        if not pieces:
            tracks.append(parts[0][k])
            continue
        cut = [piece["t_s"] < (pieces[i + 1]["t_s"][0] if i + 1 < len(pieces) else np.inf)
               for i, piece in enumerate(pieces)]
        tracks.append({c: np.concatenate([piece[c][keep] for piece, keep in zip(pieces, cut)]) for c in pieces[0]})
    return tracks


def main(directory):
    with h5py.File(f"{directory}/campaign.h5", "r") as f:
        stats = f["stats"]
        runs = int(f.attrs["run_count"])
        t_grid = stats["time_grid_s"][:]
        h_grid = stats["altitude_grid_m"][:]
        bin_edges = stats["time_bin_edges_s"][:]
        checked = 0
        for body in stats["bands"]:
            per_run = run_tracks(f, body, runs)
            per_time, per_altitude = {}, {}
            for k in range(runs):
                track = per_run[k]
                for grid, locate, store, key in ((t_grid, time_locations, per_time, "t_s"),
                                                 (h_grid, altitude_locations, per_altitude, "altitude_m")):
                    if len(track["t_s"]) == 0:  # failed run or body absent: never live
                        for name in store if store else sample_names():
                            store.setdefault(name, []).append(np.full(grid.shape, np.nan))
                        continue
                    index, weight = locate(track[key], grid)
                    for name, v in sample_track(track, index, weight).items():
                        store.setdefault(name, []).append(v)
            for axis, store in (("time", per_time), ("altitude", per_altitude)):
                for name, runs_values in store.items():
                    check_band(f"{body}/{axis}/{name}", stats[f"bands/{body}/{axis}/{name}"],
                               np.stack(runs_values, axis=1))
                    checked += 1
            for name in ("omega_x_deg_s", "roll_deg"):
                values = np.stack(per_time[name], axis=1)  # [G, runs]
                h = stats[f"hist/{body}/{name}"]
                edges = h["edges"][:]
                for b in range(len(bin_edges) - 1):
                    last = b == len(bin_edges) - 2
                    rows = (t_grid >= bin_edges[b]) & ((t_grid < bin_edges[b + 1]) | (last & (t_grid == bin_edges[b + 1])))
                    v = values[rows].ravel()
                    v = v[~np.isnan(v)]
                    inside = v[(v >= edges[0]) & (v <= edges[-1])]
                    compare(f"{body}/hist/{name}/{b}/counts", h["counts"][b, :], np.histogram(inside, edges)[0], True)
                    compare(f"{body}/hist/{name}/{b}/underflow", h["underflow"][b], np.sum(v < edges[0]), True)
                    compare(f"{body}/hist/{name}/{b}/overflow", h["overflow"][b], np.sum(v > edges[-1]), True)
        if "pairs" in stats:
            for pair_name, pair in stats["pairs"].items():
                tracks_a = run_tracks(f, pair.attrs["body_a"].decode(), runs)
                tracks_b = run_tracks(f, pair.attrs["body_b"].decode(), runs)
                per_axis = {"time": {"relative_speed_m_s": [], "distance_m": []},
                            "altitude": {"relative_speed_m_s": [], "distance_m": []}}
                for k in range(runs):
                    columns_a, columns_b = tracks_a[k], tracks_b[k]
                    ra = rb = slice(None)
                    ta, tb = columns_a["t_s"][ra], columns_b["t_s"][rb]
                    # the altitude axis samples both bodies at a's first descending crossing time
                    t_cross = np.full(h_grid.shape, np.nan)
                    if len(ta):
                        index, weight = altitude_locations(columns_a["altitude_m"][ra], h_grid)
                        i = np.maximum(index, 0)
                        j = np.minimum(i + 1, len(ta) - 1)
                        t_cross = np.where(index < 0, np.nan,
                                           np.where(weight == 0.0, ta[i], (1 - weight) * ta[i] + weight * ta[j]))
                    for axis, times in (("time", t_grid), ("altitude", t_cross)):
                        for name, column in (("relative_speed_m_s", "v_BF_F_m_s"), ("distance_m", "r_BF_F_m")):
                            v = np.full(times.shape, np.nan)
                            if len(ta) and len(tb):
                                with np.errstate(invalid="ignore"):
                                    difference = (lerp_at(ta, columns_a[column][ra], times) -
                                                  lerp_at(tb, columns_b[column][rb], times))
                                v = np.linalg.norm(difference, axis=1)
                            per_axis[axis][name].append(v)
                for axis, quantities in per_axis.items():
                    for name, runs_values in quantities.items():
                        check_band(f"{pair_name}/{axis}/{name}", pair[f"{axis}/{name}"], np.stack(runs_values, axis=1))
                        checked += 1
        scalars = check_scalars(f, stats)
    if failures:
        print("\n".join(failures))
        return 1
    print(f"check_stats: {checked} band series, the histograms and {scalars} scalars agree with numpy")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
