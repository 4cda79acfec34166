#!/usr/bin/python3
"""Figures and an offline HTML page for a campaign (DIR/campaign.h5 with /stats, written by `breakup report`)
or for one run (DIR/run.h5). Writes DIR/report/*.png and DIR/report/index.html. Headless (Agg); the same input
gives byte-identical files (no dates, no software tag in the PNGs). Layout of /stats: docs/statistics.md; the
C++ side spells every campaign.h5 name once, in io/campaign_layout.hpp."""
import argparse
import errno
import html
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

FIGURE_SIZE_IN = (10.0, 6.0)
TALL_FIGURE_SIZE_IN = (10.0, 12.0)
DPI = 100  # figures are 1000 x 600 px, tall ones 1000 x 1200 px
SIGMA_LABELS = ("1 sigma", "2 sigma", "3 sigma")
BAND_COLOURS = ("#2b6cb0", "#63b3ed", "#bee3f8")
plt.rcParams.update({"font.size": 9, "svg.hashsalt": "breakup", "path.simplify": False})


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def stem(track):
    """A track's name (a body or component:X, docs/statistics.md) in a file name: ':' -> '-'."""
    return track.replace(":", "-")


def campaign_track(f, name, keys):
    """(run_offset, {key: rows}) of a /bodies track, or for component:X the tracks of the bodies holding X
    stitched per run in time order, each cut before the next one's first time (as the C++ statistics)."""
    bodies = f["bodies"]
    if not name.startswith("component:"):
        g = bodies[name]
        return g["run_offset"][:], {k: g[k][:] for k in keys}
    component = name[len("component:"):]
    parts = [(g["run_offset"][:], {k: g[k][:] for k in keys + ("t_s",)})
             for body, g in bodies.items() if component in body.split("+")]
    runs = len(parts[0][0]) - 1
    offsets, pieces = [0], {k: [] for k in keys}
    for r in range(runs):
        tracks = sorted(((o, c, slice(int(o[r]), int(o[r + 1]))) for o, c in parts if o[r + 1] > o[r]),
                        key=lambda p: p[1]["t_s"][p[2].start])
        rows = 0
        for i, (o, c, s) in enumerate(tracks):
            stop = s.stop
            if i + 1 < len(tracks):
                nxt = tracks[i + 1]
                stop = s.start + int(np.searchsorted(c["t_s"][s], nxt[1]["t_s"][nxt[2].start], side="left"))
            for k in keys:
                pieces[k].append(c[k][s.start:stop])
            rows += stop - s.start
        offsets.append(offsets[-1] + rows)
    return np.array(offsets), {k: np.concatenate(v) if v else np.zeros(0) for k, v in pieces.items()}


SATURATION_LIMIT = None  # --saturation-limit: the gyro limit line of the study's figure
CAPTIONS = {}  # figure file name -> what it shows (the page's figcaption)


def save(fig, directory, name, figures, caption=None):
    path = os.path.join(directory, name)
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    figures.append(name)
    if caption:
        CAPTIONS[name] = caption
    return name


def figure_html(name):
    caption = CAPTIONS.get(name, name)
    return (f'<figure><img src="{html.escape(name)}" alt="{html.escape(caption)}"><figcaption>'
            f'{html.escape(caption)} <span class="file">({html.escape(name)})</span></figcaption></figure>')


# The study's figure: two tracks' |omega| bands on one logarithmic axis against altitude, the record over them.
HYPOTHESIS_COLOURS = (("#9c4221", "#dd6b20", "#fbd38d"), ("#2a4365", "#3182ce", "#90cdf4", "#bee3f8"))
ZOOM_ABOVE_RECORD_KM = 15.0  # the figure starts this far above the record's highest row
OMEGA_FLOOR_DEG_S = 0.1  # the log axis' lower end: |omega| below it is drawn at it
RELATIVE_SPEED_FLOOR_M_S = 1e-3  # likewise for relative speeds


def study_figure(stats, out, figures, saturation_limit, inputs=None):
    """Per series of /stats/hypotheses: the figure and the rows of its two-hypothesis table."""
    sections = []
    if "hypotheses" not in stats:
        return sections
    h_km = stats["altitude_grid_m"][:] / 1000.0
    for column, hyp in stats["hypotheses"].items():
        a, b = text(hyp.attrs["body_a"]), text(hyp.attrs["body_b"])
        measured = stats["measured"][column]
        fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
        notes = []
        # B's bands filled, A's as band edges (solid, dashed, dotted for k = 1, 2, 3): where the two tracks are
        # one body (before a split) the edges lie on the fills' borders instead of blending into a third colour
        for index, (colours, track) in enumerate(zip(HYPOTHESIS_COLOURS, (a, b))):
            g = stats["bands"][track]["altitude/omega_norm_deg_s"]
            live = g["live"][:]
            mask = live > 0
            p = np.maximum(g["percentiles"][:], OMEGA_FLOOR_DEG_S)
            for k, style in ((1, "-"), (2, "--"), (3, ":")):
                if index == 1:
                    ax.fill_between(h_km[mask], p[mask, 3 - k], p[mask, 3 + k], color=colours[k - 1],
                                    alpha=(0.55, 0.45, 0.35)[k - 1], lw=0,
                                    label=f"{track}: {k}-sigma percentile band")
                else:
                    ax.plot(h_km[mask], p[mask, 3 - k], color=colours[1], lw=0.9, ls=style,
                            label=f"{track}: {k}-sigma percentile band edges")
                    ax.plot(h_km[mask], p[mask, 3 + k], color=colours[1], lw=0.9, ls=style)
            ax.plot(h_km[mask], p[mask, 3], color=colours[0], lw=1.6, label=f"{track}: median")
            short = mask & (g["support"][:] < 3)
            if short.any():
                notes.append(f"{track}: {int(live[mask].max())} runs at most; the 3-sigma band needs 2218 "
                             f"(under-supported at {int(short.sum())} of {int(mask.sum())} altitudes)")
        if saturation_limit is not None:
            ax.axhline(saturation_limit, color="#9b2c2c", ls="--", lw=1.0,
                       label=f"REBR gyro limit {saturation_limit:g} deg/s")
        x0 = measured["abscissa"][:] / 1000.0
        x1 = measured["abscissa_end"][:] / 1000.0 if "abscissa_end" in measured else x0
        value = measured["value"][:]
        bound = measured["saturated"][:] == 1
        ymin, ymax = ax.get_ylim()
        labelled = set()

        def once(label):
            if label in labelled:
                return None
            labelled.add(label)
            return label

        for lo, hi, v, is_bound in zip(x0, x1, value, bound):
            if lo != hi:
                ax.plot([lo, hi], [v, v], color="k", lw=2.5, solid_capstyle="butt",
                        label=once("record: lower bound over a span (the truth is above)"))
                for x in np.linspace(lo, hi, 7)[1:-1]:
                    ax.annotate("", xy=(x, v * 2.2), xytext=(x, v),
                                arrowprops=dict(arrowstyle="-|>", color="k", lw=1.2))
            elif is_bound:
                ax.plot([lo], [v], "k^", ms=6, label=once("record: lower bound (saturated)"))
                ax.annotate("", xy=(lo, v * 2.2), xytext=(lo, v), arrowprops=dict(arrowstyle="-|>", color="k"))
            else:
                ax.plot([lo], [v], "ko", ms=3, label=once("record: measured"))
        ax.set_yscale("log")
        top = min(float(np.nanmax(h_km)), float(np.nanmax(x0)) + ZOOM_ABOVE_RECORD_KM)
        shown = [np.maximum(stats["bands"][t]["altitude/omega_norm_deg_s/percentiles"][:, 0], OMEGA_FLOOR_DEG_S)
                 for t in (a, b)]
        lowest = min(float(np.nanmin(np.where(h_km <= top, v, np.nan))) for v in shown)
        ax.set_ylim(max(OMEGA_FLOOR_DEG_S, 10.0 ** np.floor(np.log10(lowest))),
                    max(ymax, 3.0 * float(np.nanmax(value))) * 1.5)
        ax.set_xlim(top, float(np.nanmin(h_km)))
        ax.set_xlabel("altitude [km] (descending: time runs left to right)")
        ax.set_ylabel("|omega| [deg/s] (log)")
        ax.grid(True, which="major", color="#e2e8f0", lw=0.6)
        ax.set_title(f"{column}: the record against {a} and {b}")
        ax.legend(loc="upper left", fontsize=7, ncol=2)
        if notes:
            ax.text(0.99, 0.01, "\n".join(notes), transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                    color="#9b2c2c")
        runs = int(hyp.attrs["runs"])
        name = save(fig, out, f"study_omega_{stem(column)}.png", figures, caption=(
            f"The study's figure on {runs} runs: |omega| percentile bands (type-7 percentiles at Phi(+-k), k = 1, "
            f"2, 3; medians as lines) of {a} and {b} against altitude on one logarithmic axis, with the record "
            f"{column} in black (a lower bound drawn with up-arrows: the truth lies above it)"
            + (f" and the {saturation_limit:g} deg/s gyro limit dashed" if saturation_limit is not None else "")
            + f". From {ZOOM_ABOVE_RECORD_KM:g} km above the record's first row down; values below "
            f"{OMEGA_FLOOR_DEG_S} deg/s are drawn at it."))
        rows = []
        for track in (a, b):
            t = hyp[track].attrs
            cells = [html.escape(track)]
            for k in (1, 2, 3):
                key = f"inside_percentile_{k}"
                cells.append(f"{fmt(t[key], 3)} [{fmt(t[key + '_low'], 3)}, {fmt(t[key + '_high'], 3)}]")
            cells.append(f"{fmt_inf(t['log_likelihood'])} [{fmt_inf(t['log_likelihood_low'])}, "
                         f"{fmt_inf(t['log_likelihood_high'])}]")
            live, reach = hyp[track]["live"][:], hyp[track]["reach"][:]
            cells.append(", ".join(f"{int(r)} of {int(n)}" for r, n, is_bound in zip(reach, live, bound) if is_bound)
                         or "-")
            rows.append(cells)
        ha = hyp.attrs
        ratio = (f"ln L_A - ln L_B = {fmt_inf(ha['log_ratio'])} [{fmt_inf(ha['log_ratio_low'])}, "
                 f"{fmt_inf(ha['log_ratio_high'])}] (A = {a}, B = {b}; likelihood ratio "
                 f"{fmt_inf(np.exp(ha['log_ratio']))} [{fmt_inf(np.exp(ha['log_ratio_low']))}, "
                 f"{fmt_inf(np.exp(ha['log_ratio_high']))}]); conservative (Clopper-Pearson ends): "
                 f"{fmt_inf(ha['log_ratio_conservative'])}; {int(ha['rows_compared'])} record rows scored, "
                 f"{runs} runs, {int(ha['bootstrap_resamples'])} bootstrap resamples, intervals 95 %")
        by_input = result_by_input(column, hyp, (a, b), measured["value"][:], bound, inputs, out)
        sections.append((name, table(("hypothesis (track)", "inside P band 1", "inside P band 2", "inside P band 3",
                                      "ln L", "runs reaching each lower bound"), rows), ratio, by_input))
    return sections


INPUT_BINS = 3  # equal-count bins of each sampled input for the result per input


def spearman_rho(x, y):
    """Spearman's rank correlation (ties by their order: the inputs are continuous draws); NaN below 3 pairs."""
    if len(x) < 3:
        return float("nan")
    rank_x = np.argsort(np.argsort(x, kind="stable"), kind="stable")
    rank_y = np.argsort(np.argsort(y, kind="stable"), kind="stable")
    return float(np.corrcoef(rank_x, rank_y)[0, 1])


def result_by_input(column, hyp, tracks, value, bound, inputs, out):
    """How the two-hypothesis result moves with each scalar sampled input: per lower-bound row of the record and
    per input, the runs in each of INPUT_BINS equal-count bins of the input (edges: type-7 quantiles over the runs),
    each track's live runs there and how many reach the bound, the ratio of the two fractions (the row's likelihood
    ratio within the bin), and each track's Spearman rho of its per-run value with the input. Rows also go to
    csv/hypotheses_by_input.csv. Returns the HTML table, or "" when the store has no per-run values."""
    if inputs is None or any("run_values" not in hyp[t] for t in tracks):
        return ""
    per_run = [hyp[t]["run_values"][:] for t in tracks]  # [row, run]
    scalars = [(name, d[:].reshape(-1)) for name, d in inputs.items()
               if d.ndim == 1 or (d.ndim == 2 and d.shape[1] == 1)]
    rows, csv_rows = [], []
    for r in np.flatnonzero(bound):
        for name, x in scalars:
            if len(x) != per_run[0].shape[1]:
                continue
            finite = np.isfinite(x)
            if finite.sum() < INPUT_BINS:
                continue
            edges = np.quantile(x[finite], np.linspace(0.0, 1.0, INPUT_BINS + 1))
            which = np.clip(np.searchsorted(edges[1:-1], x, side="left"), 0, INPUT_BINS - 1)
            rho = []
            for values in per_run:
                live = finite & np.isfinite(values[r])
                rho.append(spearman_rho(x[live], values[r][live]))
            for j in range(INPUT_BINS):
                cells = [html.escape(f"{name} bin {j + 1}: {edges[j]:.4g} .. {edges[j + 1]:.4g}")]
                fractions = []
                for t, values in zip(tracks, per_run):
                    live = finite & (which == j) & np.isfinite(values[r])
                    reach = int((values[r][live] >= value[r]).sum())
                    cells.append(f"{reach} of {int(live.sum())}")
                    fractions.append(reach / live.sum() if live.sum() > 0 else float("nan"))
                    csv_rows.append(f"{column},{r},{name},{j + 1},{edges[j]!r},{edges[j + 1]!r},{t},"
                                    f"{int(live.sum())},{reach}")
                ratio = fractions[0] / fractions[1] if fractions[1] > 0 else (
                    float("inf") if fractions[0] > 0 else float("nan"))
                cells.append(fmt_inf(ratio))
                cells.append(", ".join(fmt(v, 2) for v in rho) if j == 0 else "")
                rows.append(cells)
    if not rows:
        return ""
    with open(os.path.join(out, "csv", "hypotheses_by_input.csv"), "w", encoding="utf-8") as handle:
        handle.write("series,row,input,bin,input_low,input_high,track,live_runs,reaching\n")
        handle.write("".join(line + "\n" for line in csv_rows))
    a, b = tracks
    return table((f"record row {column}: sampled input, bin (equal counts)", f"{a}: runs reaching",
                  f"{b}: runs reaching", "ratio of the fractions (A / B)",
                  f"Spearman rho of the run's value with the input ({a}, {b})"), rows)


MIN_RUNS_FOR_S1 = 64  # below this the report shows no first-order Sobol index (spread ~ 1/sqrt(n) >= 0.125)


def scalar_is_reported(name, bodies):
    """A scalar `<kind>__[<event>__]<body>` of a reported body (component:X: the body named X), or an event of a
    body holding one (its name has the body as a '+'-joined part)."""
    wanted = {b[len("component:"):] if b.startswith("component:") else b for b in bodies}
    parts = name.split("__")
    body = parts[-1]
    if body in wanted:
        return True
    return parts[0].startswith("event_") and bool(wanted & set(body.split("+")))


def small_sample_warning(completed):
    """The page's warning when the runs cannot support the bands it draws (Wilks: 18, 131, 2218 runs)."""
    needs = [(k, n) for k, n in ((1, 18), (2, 131), (3, 2218)) if completed < n]
    if not needs:
        return ""
    bands = ", ".join(f"the {k}-sigma band {n}" for k, n in needs)
    return (f"Small sample: {completed} completed runs. For a percentile band's sample extreme to pass its quantile "
            f"with 95 % confidence {bands} runs are needed (docs/statistics.md, Support); the bands drawn from fewer "
            "runs are the runs' own spread, not the distribution's. "
            + (f"No first-order Sobol index is shown below {MIN_RUNS_FOR_S1} runs." if completed < MIN_RUNS_FOR_S1
               else ""))


def fmt_inf(value):
    v = float(value)
    if np.isinf(v):
        return "+inf" if v > 0 else "-inf"
    return fmt(v, 4)


def draw_band(ax, x, group, label_prefix="", vertical=False, nonnegative=False, scale=1.0, floor=None):
    """Percentile bands (shaded, P(Phi(-k))..P(Phi(k))), the median and, for a quantity that can be negative,
    mean +-k std (dashed). A non-negative quantity (|omega|, temperature, heat flux, drag) gets no mean +-k std:
    its runs are skewed and mean - k std would fall below zero; its percentile bands cannot. `scale` divides the
    values (units), `floor` clips them from below for a log axis. Returns the note drawn on the panel, if any."""
    live = group["live"][:]
    mean, std, p = group["mean"][:] / scale, group["std"][:] / scale, group["percentiles"][:] / scale
    if floor is not None:
        p = np.maximum(p, floor)
    mask = live > 0
    if not mask.any():
        ax.text(0.5, 0.5, "no live runs", transform=ax.transAxes, ha="center")
        return None
    xs = x[mask]
    for k in (3, 2, 1):
        low, high = p[mask, 3 - k], p[mask, 3 + k]
        if vertical:
            ax.fill_betweenx(xs, low, high, color=BAND_COLOURS[k - 1], lw=0, label=f"{label_prefix}P band {k} sigma")
        else:
            ax.fill_between(xs, low, high, color=BAND_COLOURS[k - 1], lw=0, label=f"{label_prefix}P band {k} sigma")
    if not nonnegative:
        for k in (1, 2, 3):
            style = dict(color="#1a202c", lw=0.6, ls=(0, (4, 2 * k)))
            lo, hi = mean[mask] - k * std[mask], mean[mask] + k * std[mask]
            if vertical:
                ax.plot(lo, xs, **style, label=f"{label_prefix}mean +-{k} std")
                ax.plot(hi, xs, **style)
            else:
                ax.plot(xs, lo, **style, label=f"{label_prefix}mean +-{k} std")
                ax.plot(xs, hi, **style)
    if vertical:
        ax.plot(p[mask, 3], xs, color="#c53030", lw=1.0, label=f"{label_prefix}median")
    else:
        ax.plot(xs, p[mask, 3], color="#c53030", lw=1.0, label=f"{label_prefix}median")
    unsupported = mask & (group["support"][:] < 3)
    note = None
    if unsupported.any():
        note = (f"{int(live[mask].max())} runs: 3-sigma band under-supported at {unsupported.sum()}/{mask.sum()} "
                "points")
        ax.text(0.01, 0.99, note, transform=ax.transAxes, va="top", fontsize=7, color="#9b2c2c")
    return note


BAND_TEXT = ("Shaded: percentile bands P(Phi(-k))..P(Phi(k)), k = 1, 2, 3 (type-7; the 68.3 / 95.4 / 99.7 % "
             "central ranges of the live runs), red line: median")
NONNEGATIVE_TEXT = ("No mean +- k std curves: the quantity cannot be negative and its runs are skewed, so mean - k std "
                    "would fall below zero; percentile bands cannot")


def measured_series(stats, body, quantity, axis):
    if "measured" not in stats:
        return None
    for name, group in stats["measured"].items():
        if text(group.attrs["body"]) == body and text(group.attrs["quantity"]) == quantity and text(
                group.attrs["axis"]) == axis:
            return group
    return None


def overlay_measured(ax, group, vertical=False, scale=1.0):
    if group is None:
        return
    x = group["abscissa"][:] * scale
    y = group["value"][:]
    saturated = group["saturated"][:] == 1
    if "abscissa_end" in group:  # a span row: a segment at its bound
        x_end = group["abscissa_end"][:] * scale
        span = x_end != x
        for lo, hi, v in zip(x[span], x_end[span], y[span]):
            # the bound as a segment, arrows towards larger values (the truth lies beyond it)
            if vertical:
                ax.plot([v, v], [lo, hi], color="k", lw=2.0)
                for at in np.linspace(lo, hi, 5)[1:-1]:
                    ax.annotate("", xy=(v * 2.0, at), xytext=(v, at), arrowprops=dict(arrowstyle="-|>", color="k"))
            else:
                ax.plot([lo, hi], [v, v], color="k", lw=2.0)
                for at in np.linspace(lo, hi, 5)[1:-1]:
                    ax.annotate("", xy=(at, v * 2.0), xytext=(at, v), arrowprops=dict(arrowstyle="-|>", color="k"))
        if span.any():
            ax.plot([], [], color="k", lw=2.0, label="measured: lower bound over a span")
        x, y, saturated = x[~span], y[~span], saturated[~span]
    if vertical:
        if (~saturated).any():
            ax.plot(y[~saturated], x[~saturated], "k.", ms=3, label="measured")
        if saturated.any():
            ax.plot(y[saturated], x[saturated], "k^", ms=3, label="measured (saturated: lower bound)")
    else:
        if (~saturated).any():
            ax.plot(x[~saturated], y[~saturated], "k.", ms=3, label="measured")
        if saturated.any():
            ax.plot(x[saturated], y[saturated], "k^", ms=3, label="measured (saturated: lower bound)")


# ------------------------------------------------------------------------------------------------------------
# Campaign report
# ------------------------------------------------------------------------------------------------------------


def campaign_figures(f, out, bodies, figures, notes):
    stats = f["stats"]
    t = stats["time_grid_s"][:]
    h_km = stats["altitude_grid_m"][:] / 1000.0
    bands = stats["bands"]
    for body in bodies:
        if body not in bands:
            notes.append(f"body '{html.escape(body)}' has no bands (not in /bodies)")
            continue
        b = bands[body]
        fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
        draw_band(ax, h_km, b["altitude/omega_norm_deg_s"], vertical=True, nonnegative=True,
                  floor=OMEGA_FLOOR_DEG_S)
        overlay_measured(ax, measured_series(stats, body, "omega_norm_deg_s", "altitude_m"), vertical=True,
                         scale=1e-3)
        ax.set_xscale("log")
        ax.set_xlabel("|omega| [deg/s] (log)")
        ax.set_ylabel("altitude [km]")
        ax.set_title(f"{body}: rotation-rate magnitude against altitude")
        ax.legend(loc="center left", fontsize=7)
        save(fig, out, f"omega_altitude_{stem(body)}.png", figures, caption=(
            f"{body}: |omega| against altitude (first descending crossing of each grid altitude), log axis, values "
            f"below {OMEGA_FLOOR_DEG_S} deg/s drawn at it. {BAND_TEXT}. {NONNEGATIVE_TEXT}."))

        for name, quantities, unit, title in (
                ("attitude_time", ("roll_deg", "pitch_deg", "yaw_deg"), "deg", "roll / pitch / yaw (3-2-1, body to NED)"),
                ("rates_time", ("omega_x_deg_s", "omega_y_deg_s", "omega_z_deg_s"), "deg/s", "body-axis rates")):
            fig, axes = plt.subplots(3, 1, figsize=TALL_FIGURE_SIZE_IN, sharex=True)
            for ax, quantity in zip(axes, quantities):
                draw_band(ax, t, b["time/" + quantity])
                overlay_measured(ax, measured_series(stats, body, quantity, "time_s"))
                ax.set_ylabel(f"{quantity.rsplit('_', 1)[0] if unit == 'deg' else quantity[:-6]} [{unit}]")
                ax.legend(loc="upper right", fontsize=6, ncol=3)
            axes[0].set_title(f"{body}: {title} against time")
            axes[-1].set_xlabel("time [s]")
            save(fig, out, f"{name}_{stem(body)}.png", figures, caption=(
                f"{body}: {title} against time from the entry interface. {BAND_TEXT}; dashed: mean +- k std "
                f"(signed quantities: both kinds of band are meaningful)."))

        fig, axes = plt.subplots(3, 1, figsize=TALL_FIGURE_SIZE_IN, sharey=True)
        drag_max = np.nanmax(b["altitude/drag_N/percentiles"][:]) if (b["altitude/drag_N/live"][:] > 0).any() else 0
        drag_unit, drag_scale = ("kN", 1e3) if drag_max >= 1e3 else ("N", 1.0)
        for ax, quantity, label, scale in zip(axes, ("temperature_K", "heat_flux_max_W_m2", "drag_N"),
                                              ("temperature [K]", "peak panel heat flux [MW/m^2]",
                                               f"drag [{drag_unit}]"), (1.0, 1e6, drag_scale)):
            draw_band(ax, h_km, b["altitude/" + quantity], vertical=True, nonnegative=True, scale=scale)
            ax.set_xlabel(label)
            ax.set_ylabel("altitude [km]")
            ax.set_xlim(left=0.0)
            ax.legend(loc="upper right", fontsize=7)
        axes[0].set_title(f"{body}: temperature, heat flux and drag against altitude")
        save(fig, out, f"thermal_altitude_{stem(body)}.png", figures, caption=(
            f"{body}: surface temperature [K], peak panel heat flux [MW/m^2] and drag [{drag_unit}] against altitude (first "
            f"descending crossing). {BAND_TEXT}. {NONNEGATIVE_TEXT}."))
        budget_figure(f, out, body, t, figures, notes)

    hist = stats["hist"]
    edges_t = stats["time_bin_edges_s"][:]
    for name, quantities in (("marginals_attitude", ("roll_deg", "pitch_deg", "yaw_deg")),
                             ("marginals_rates", ("omega_x_deg_s", "omega_y_deg_s", "omega_z_deg_s"))):
        present = [b for b in bodies if b in hist]
        if not present:
            continue
        bins = len(edges_t) - 1
        fig, axes = plt.subplots(bins, 3, figsize=TALL_FIGURE_SIZE_IN, squeeze=False)
        for row in range(bins):
            for col, quantity in enumerate(quantities):
                ax = axes[row][col]
                for body_index, body in enumerate(present):
                    g = hist[body][quantity]
                    counts = g["counts"][row, :].astype(float)
                    edges = g["edges"][:]
                    under, over = float(g["underflow"][row]), float(g["overflow"][row])
                    total = counts.sum() + under + over
                    width = float(edges[1] - edges[0])
                    density = counts / (total * np.diff(edges)) if total > 0 else counts
                    line = ax.stairs(density, edges, label=f"{body} ({int(g['live_runs'][row])} runs, "
                                     f"{int(g['ended_before'][row])} ended)")
                    # the samples beyond the edges: one hatched bin of the same width on each side, its height
                    # the density those samples would have in it (their fraction of all samples over the width)
                    for count, lo, side in ((under, edges[0] - width, f"< {edges[0]:g}"),
                                            (over, edges[-1], f"> {edges[-1]:g}")):
                        if count > 0 and total > 0:
                            ax.bar(lo, count / (total * width), width=width, align="edge", fill=False, lw=0.8,
                                   hatch="////", edgecolor=line.get_edgecolor(),
                                   label=f"{body} {side}: {int(count)} samples")
                ax.axvline(edges[0], color="#a0aec0", lw=0.5)
                ax.axvline(edges[-1], color="#a0aec0", lw=0.5)
                if row == 0:
                    ax.set_title(quantity, fontsize=8)
                if col == 0:
                    ax.set_ylabel(f"{edges_t[row]:.2f}-{edges_t[row + 1]:.2f} s", fontsize=7)
                ax.tick_params(labelsize=6)
                ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
                ax.legend(fontsize=5, loc="upper right")
        fig.suptitle("time-binned marginals (density per bin)")
        kind = "attitude angles" if name == "marginals_attitude" else "body-axis rates"
        save(fig, out, f"{name}.png", figures, caption=(
            f"Time-binned marginals of the {kind} of {', '.join(present)}: per time bin (rows, the study's five bins) "
            "the density of the live (run, time-grid point) samples in fixed value bins; samples beyond the value "
            "range are the hatched bins just outside the grey edge lines (overflow and underflow, counted in the "
            "density's total), so the areas sum to 1."))

    if "pairs" in stats:
        for pair_name, pair in stats["pairs"].items():
            a, b_name = text(pair.attrs["body_a"]), text(pair.attrs["body_b"])
            fig, axes = plt.subplots(1, 2, figsize=FIGURE_SIZE_IN)
            draw_band(axes[0], h_km, pair["altitude/relative_speed_m_s"], vertical=True, nonnegative=True,
                      floor=RELATIVE_SPEED_FLOOR_M_S)
            axes[0].set_xscale("log")
            axes[0].set_xlabel(f"|v_{a} - v_{b_name}| [m/s] (log)")
            axes[0].set_ylabel(f"altitude of {a} [km]")
            axes[0].set_title("relative speed bands")
            axes[0].legend(loc="lower right", fontsize=6)
            scatter_relative_speed(f, a, b_name, axes[1])
            save(fig, out, f"relative_speed_{stem(pair_name)}.png", figures, caption=(
                f"Speed of {a} relative to {b_name} against {a}'s altitude, log axes, values below "
                f"{RELATIVE_SPEED_FLOOR_M_S} m/s drawn at it. Left: {BAND_TEXT}; {NONNEGATIVE_TEXT}. Right: every "
                "run's relative speed at its recorded samples, coloured by time."))

    if "measured" in stats:
        for name, g in stats["measured"].items():
            if g["abscissa"].shape[0] < 2:  # one row: no band to draw along; the table (and study figure) show it
                notes.append(f"measured {name}: one row, no band figure of its own")
                continue
            fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
            axis = text(g.attrs["axis"])
            x = g["abscissa"][:] * (1e-3 if axis == "altitude_m" else 1.0)
            order = np.argsort(x)
            p = g["percentiles"][:][order]
            for k in (3, 2, 1):
                ax.fill_between(x[order], p[:, 3 - k], p[:, 3 + k], color=BAND_COLOURS[k - 1], lw=0,
                                label=f"P band {k} sigma")
            ax.plot(x[order], g["mean"][:][order], color="#1a202c", lw=0.8, label="mean")
            overlay_measured(ax, g, scale=1e-3 if axis == "altitude_m" else 1.0)
            ax.set_xlabel("altitude [km]" if axis == "altitude_m" else "time [s]")
            ax.set_ylabel(text(g.attrs["quantity"]))
            ax.set_title(f"measured {name} against the campaign")
            ax.legend(fontsize=7)
            save(fig, out, f"measured_{stem(name)}.png", figures, caption=(
                f"The measured series {name} (black; triangles and segments: lower bounds) against the percentile "
                f"bands and mean of the runs of {text(g.attrs['body'])} sampled at the record's own abscissae "
                "(a span: the runs' maxima over it, drawn at its start)."))


# Each energy part's run.h5 columns (docs/output.md, the energy budget): the energy and its sources.
ENERGY_BUDGET = (
    ("rotational", "energy_rotation_J",
     (("energy_rotation_created_J", "at creation"), ("work_aero_moment_J", "aerodynamic moment"),
      ("work_held_moment_J", "held resting contacts"), ("energy_contacts_rotation_J", "contact resolves"),
      ("energy_mass_loss_rotation_J", "melted mass"), ("energy_rotation_residual_J", "residual"))),
    ("translational", "energy_translation_J",
     (("energy_translation_created_J", "at creation"), ("work_aero_force_J", "aerodynamic force"),
      ("work_gravity_J", "gravity"), ("work_frame_J", "Earth-fixed frame"),
      ("work_held_force_J", "held resting contacts"), ("energy_contacts_translation_J", "contact resolves"),
      ("energy_mass_loss_translation_J", "melted mass"), ("energy_translation_residual_J", "residual"))),
)


def energy_unit(largest_J):
    for scale, unit in ((1e9, "GJ"), (1e6, "MJ"), (1e3, "kJ")):
        if largest_J >= scale:
            return scale, unit
    return 1.0, "J"


def budget_figure(f, out, body, t_grid, figures, notes):
    """Energy by source against time for one body: the median over runs of each source's cumulative work, and
    the kinetic energy's median and 1-sigma percentile band (15.9 / 84.1 %), per part."""
    if body.startswith("component:"):
        notes.append(f"'{html.escape(body)}': energy budgets are per body, each since the body came into being "
                     "(docs/output.md); report a body by its name to see its budget")
        return
    g = f["bodies"][body] if "bodies" in f and body in f["bodies"] else None
    if g is None or "energy_rotation_J" not in g:
        notes.append(f"body '{html.escape(body)}' has no energy budget in campaign.h5")
        return
    offsets = g["run_offset"][:]
    t = g["t_s"][:]

    def on_grid(column):  # [runs, grid]: each run's values interpolated on the grid, NaN where it has none
        values = g[column][:]
        rows = np.full((len(offsets) - 1, len(t_grid)), np.nan)
        for run in range(len(offsets) - 1):
            a, b = offsets[run], offsets[run + 1]
            if b - a < 2:
                continue
            inside = (t_grid >= t[a]) & (t_grid <= t[b - 1])
            rows[run, inside] = np.interp(t_grid[inside], t[a:b], values[a:b])
        return rows

    fig, axes = plt.subplots(2, 1, figsize=TALL_FIGURE_SIZE_IN, sharex=True)
    for ax, (part, total, sources) in zip(axes, ENERGY_BUDGET):
        energy = on_grid(total)
        mask = np.isfinite(energy).any(axis=0)
        if not mask.any():
            ax.text(0.5, 0.5, "no live runs", transform=ax.transAxes, ha="center")
            continue
        band = np.nanpercentile(energy[:, mask], [15.87, 50.0, 84.13], axis=0)
        medians = [(label, np.nanmedian(on_grid(column)[:, mask], axis=0)) for column, label in sources]
        scale, unit = energy_unit(max([np.nanmax(np.abs(band))] + [np.nanmax(np.abs(m)) for _, m in medians]))
        x = t_grid[mask]
        ax.fill_between(x, band[0] / scale, band[2] / scale, color=BAND_COLOURS[2], lw=0,
                        label="kinetic energy, P band 1 sigma")
        ax.plot(x, band[1] / scale, color="#1a202c", lw=1.4, label="kinetic energy, median")
        for label, median in medians:
            ax.plot(x, median / scale, lw=0.9, label=f"{label} (median)")
        ax.set_ylabel(f"{part} energy [{unit}]")
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_title(f"{body}: kinetic energy by source since the body came into being (median over runs)")
    axes[-1].set_xlabel("time [s]")
    save(fig, out, f"budget_{body}.png", figures, caption=(
        f"{body}: rotational (top) and translational (bottom) kinetic energy, median over runs, and the median of "
        "each source's cumulative work since the body came into being (docs/output.md, the energy budget)."))


def scatter_relative_speed(f, a, b, ax, max_points=200000):
    """Per-run relative speed at the recorded samples of body a (matched by time), coloured by time."""
    off_a, ga = campaign_track(f, a, ("t_s", "altitude_m", "v_BF_F_m_s"))
    off_b, gb = campaign_track(f, b, ("t_s", "v_BF_F_m_s"))
    total = int(off_a[-1])
    stride = max(1, total // max_points)
    xs, ys, cs = [], [], []
    ta_all, tb_all = ga["t_s"], gb["t_s"]
    ha_all = ga["altitude_m"]
    va_all, vb_all = ga["v_BF_F_m_s"], gb["v_BF_F_m_s"]
    for k in range(len(off_a) - 1):
        sa = slice(int(off_a[k]), int(off_a[k + 1]))
        sb = slice(int(off_b[k]), int(off_b[k + 1]))
        if sa.stop - sa.start < 1 or sb.stop - sb.start < 2:
            continue
        ta, tb = ta_all[sa], tb_all[sb]
        keep = (ta >= tb[0]) & (ta <= tb[-1])
        vb = np.stack([np.interp(ta[keep], tb, vb_all[sb][:, c]) for c in range(3)], axis=1)
        rel = np.linalg.norm(va_all[sa][keep] - vb, axis=1)
        xs.append(rel[::stride])
        ys.append(ha_all[sa][keep][::stride] / 1000.0)
        cs.append(ta[keep][::stride])
    if xs:
        x, y, c = np.concatenate(xs), np.concatenate(ys), np.concatenate(cs)
        sc = ax.scatter(np.maximum(x, RELATIVE_SPEED_FLOOR_M_S), y, c=c, s=1, cmap="viridis", rasterized=True)
        plt.colorbar(sc, ax=ax, label="time [s]")
    ax.set_xscale("log")
    ax.set_xlabel(f"|v_{a} - v_{b}| [m/s]")
    ax.set_ylabel(f"altitude of {a} [km]")
    ax.set_title("relative speed per run (colour: time)")


def input_figures(f, out, figures):
    if "inputs" not in f:
        return
    inputs = f["inputs"]
    columns = []
    for name, d in inputs.items():
        values = d[:]
        unit = text(d.attrs["unit"]) if "unit" in d.attrs else ""
        if values.ndim == 1:
            columns.append((name, unit, values))
        else:
            for c in range(values.shape[1]):
                columns.append((f"{name}[{c}]", unit, values[:, c]))
    if columns:
        n = len(columns)
        cols = min(4, n)
        rows = (n + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=TALL_FIGURE_SIZE_IN, squeeze=False)
        for i, (name, unit, values) in enumerate(columns):
            ax = axes[i // cols][i % cols]
            finite = values[np.isfinite(values)]
            ax.hist(finite, bins=30, color="#4a5568")
            ax.set_title(f"{name} [{unit}]", fontsize=7)
            ax.tick_params(labelsize=6)
        for i in range(n, rows * cols):
            axes[i // cols][i % cols].axis("off")
        fig.suptitle("sampled inputs")
        save(fig, out, "inputs.png", figures, caption=(
            f"Histograms (30 bins over each sampled range) of every sampled input column over the {len(columns[0][2])} "
            "runs."))
    for name, d in inputs.items():
        values = d[:]
        if values.ndim != 2 or values.shape[1] != 4:
            continue
        q = values / np.linalg.norm(values, axis=1, keepdims=True)
        theta = 2.0 * np.arccos(np.clip(np.abs(q[:, 0]), 0.0, 1.0))
        fig, axes = plt.subplots(1, 2, figsize=FIGURE_SIZE_IN)
        axes[0].hist(theta, bins=30, range=(0, np.pi), density=True, color="#4a5568", label="sampled")
        grid = np.linspace(0, np.pi, 200)
        axes[0].plot(grid, (1 - np.cos(grid)) / np.pi, "r", label="Haar: (1 - cos theta) / pi")
        axes[0].set_xlabel("rotation angle theta [rad]")
        axes[0].legend(fontsize=7)
        w, x, y, z = q.T
        ex = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1)
        axes[1].scatter(np.degrees(np.arctan2(ex[:, 1], ex[:, 0])), np.degrees(np.arcsin(np.clip(ex[:, 2], -1, 1))),
                        s=2, color="#2b6cb0")
        axes[1].set_xlabel("azimuth of rotated x axis [deg]")
        axes[1].set_ylabel("elevation [deg]")
        axes[1].set_title("coverage (uniform on the sphere for Haar)")
        fig.suptitle(f"quaternion coverage: {name}")
        save(fig, out, f"quaternion_{name}.png", figures, caption=(
            f"Coverage of the sampled attitude {name}: left, the rotation angle's histogram against the Haar density "
            "(1 - cos theta) / pi; right, where the rotated x axis points (uniform on the sphere for Haar)."))


def fmt(value, digits=5):
    try:
        v = float(value)
    except (TypeError, ValueError):
        return html.escape(text(value))
    if not np.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def table(headers, rows):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def support_notes(stats):
    notes = []
    minimum = stats["support_minimum_runs"][:]
    for body, b in stats["bands"].items():
        for axis in ("time", "altitude"):
            g = b[axis]["omega_norm_deg_s"]
            live, support = g["live"][:], g["support"][:]
            used = live > 0
            if not used.any():
                notes.append(f"{body} / {axis}: no live runs on the grid")
                continue
            for k in (3, 2, 1):
                short = used & (support < k)
                if short.any():
                    notes.append(f"{body} / {axis}: the {k}-sigma percentile band is under-supported at {short.sum()}"
                                 f" of {used.sum()} grid points (live runs {live[used].min()}..{live[used].max()};"
                                 f" needs {int(minimum[k - 1])})")
                    break
    return notes


STATUS_NAMES = {0: "completed", 1: "failed_nonfinite", 2: "failed_step_size", 3: "failed_capacity",
                4: "failed_interpenetration", 5: "failed_embree", 10: "crashed", 11: "timeout", 12: "out_of_memory", 13: "invalid_file",
                14: "missing"}


def interpenetration_rows(runs, summary_rows, fail):
    """The interpenetration monitor in campaign.h5 /runs (docs/campaign.md): two summary rows, and one table row
    per run whose bodies were ever inside each other, deepest first (at most 100). `fail`: /stats/failures
    attributes."""
    status = runs["status"][:]
    failed = int(fail["runs_failed_interpenetration"]) if "runs_failed_interpenetration" in fail \
        else int((status == 4).sum())
    summary_rows.append(("failed_interpenetration", str(failed)))
    if "max_interpenetration_m" not in runs:
        summary_rows.append(("deepest interpenetration", "not recorded (a store merged before the monitor)"))
        return []
    depth = runs["max_interpenetration_m"][:]
    when = runs["deepest_interpenetration_t_s"][:]
    inside = [text(b) for b in runs["deepest_interpenetration_body_inside"][:]]
    solid = [text(b) for b in runs["deepest_interpenetration_body_solid"][:]]
    order = [int(k) for k in np.argsort(-np.nan_to_num(depth, nan=0.0), kind="stable") if depth[k] > 0.0]
    if not order:
        summary_rows.append(("deepest interpenetration", "none: no run has two bodies inside each other"))
        return []
    k = order[0]
    summary_rows.append(("deepest interpenetration", html.escape(
        f"{depth[k]:.4g} m in run {k}: {inside[k]} inside {solid[k]} at t = {when[k]:.6g} s; "
        f"{len(order)} of {len(status)} runs have bodies inside each other")))
    return [(str(k), html.escape(STATUS_NAMES.get(int(status[k]), str(status[k]))), fmt(depth[k], 4),
             fmt(when[k], 7), html.escape(inside[k]), html.escape(solid[k])) for k in order[:100]]


BUDGET_TARGET = 1e-6  # [-] relative residual the budgets of a run should close to (issue 26's target)


def budget_rows(runs, summary_rows):
    """The budget check in campaign.h5 /runs (docs/campaign.md): a summary row, and one table row per run whose
    largest relative budget residual exceeds BUDGET_TARGET, naming its body and where (worst first, at most
    100)."""
    if "budget_residual" not in runs:
        summary_rows.append(("budget residual", "not recorded (a store merged before the budgets)"))
        return []
    residual = runs["budget_residual"][:]
    body = [text(b) for b in runs["budget_residual_body"][:]]
    where = [text(w) for w in runs["budget_residual_where"][:]]
    known = np.isfinite(residual)
    if not known.any():
        summary_rows.append(("budget residual", "no run file with budgets"))
        return []
    order = [int(k) for k in np.argsort(-np.where(known, residual, -1.0), kind="stable") if known[k]]
    above = [k for k in order if residual[k] > BUDGET_TARGET]
    k = order[0]
    summary_rows.append(("budget residual (largest relative, per run)", html.escape(
        f"median {np.median(residual[known]):.2g}, largest {residual[k]:.2g} in run {k} ({body[k]}, {where[k]}); "
        f"{len(above)} of {int(known.sum())} runs above {BUDGET_TARGET:g}")))
    return [(str(k), f"{residual[k]:.2g}", html.escape(body[k]), html.escape(where[k])) for k in above[:100]]


def campaign_report(directory, bodies_option):
    out = os.path.join(directory, "report")
    os.makedirs(out, exist_ok=True)
    figures, notes = [], []
    with h5py.File(os.path.join(directory, "campaign.h5"), "r") as f:
        if "stats" not in f or int(f["stats"].attrs.get("complete", 0)) != 1:
            sys.exit(f"{directory}/campaign.h5: no complete /stats; run `breakup report {directory}`")
        stats = f["stats"]
        all_bodies = list(stats["bands"].keys())
        bodies = bodies_option or all_bodies[:2]
        campaign_figures(f, out, bodies, figures, notes)
        input_figures(f, out, figures)
        a = f.attrs
        status = f["runs/status"][:]
        wall = f["runs/wall_s"][:] if "runs/wall_s" in f else np.zeros(0)
        fail = stats["failures"].attrs
        summary_rows = [
            ("campaign", html.escape(text(a.get("campaign_name", "")))),
            ("code version", html.escape(text(a.get("code_version", "")))),
            ("design / rng / seed", html.escape(f"{text(a.get('design', ''))} / {text(a.get('rng', ''))} / "
                                                f"{int(a.get('seed', 0))}")),
            ("campaign sha256", html.escape(text(a.get("campaign_sha256", "")))),
            ("runs", str(len(status))),
            ("completed", str(int((status == 0).sum()))),
            ("failed (of runs that ran)", f"{int(fail['runs_failed'])} of {int(fail['runs_ran'])}: fraction "
                                          f"{fmt(fail['fraction'])}, 95 % Clopper-Pearson [{fmt(fail['fraction_low'])},"
                                          f" {fmt(fail['fraction_high'])}]"),
            ("wall time, sum / max per run [s]", f"{fmt(wall.sum()) if wall.size else '-'} / "
                                                  f"{fmt(wall.max()) if wall.size else '-'}"),
        ]
        inside_rows = interpenetration_rows(f["runs"], summary_rows, fail)
        budget_table = budget_rows(f["runs"], summary_rows)
        inputs_rows = []
        if "inputs" in f:
            for name, d in f["inputs"].items():
                unit = text(d.attrs["unit"]) if "unit" in d.attrs else ""
                inputs_rows.append((html.escape(name), html.escape(unit), html.escape(str(d.shape))))
        s = stats["scalars"]
        names = [text(n) for n in s["names"][:]] if "names" in s else []
        shown = [i for i, name in enumerate(names) if scalar_is_reported(name, bodies)]
        scalar_rows = []
        for i in shown:
            name = names[i]
            p, lo, hi = s["percentiles"][i], s["percentiles_low"][i], s["percentiles_high"][i]
            scalar_rows.append((html.escape(name), str(int(s["count"][i])),
                                f"{fmt(s['mean'][i])} [{fmt(s['mean_low'][i])}, {fmt(s['mean_high'][i])}]",
                                f"{fmt(s['std'][i])} [{fmt(s['std_low'][i])}, {fmt(s['std_high'][i])}]",
                                f"{fmt(p[2])} [{fmt(lo[2])}, {fmt(hi[2])}]",
                                f"{fmt(p[3])} [{fmt(lo[3])}, {fmt(hi[3])}]",
                                f"{fmt(p[4])} [{fmt(lo[4])}, {fmt(hi[4])}]",
                                f"{fmt(s['min'][i])} .. {fmt(s['max'][i])}"))
        scalar_note = (f"{len(shown)} of {len(names)} scalars: those of the reported bodies "
                       f"({', '.join(bodies)}) and the events of the bodies holding them; all of them are in "
                       "csv/scalars.csv.")
        sens = stats["sensitivity"]
        sens_rows, sens_note, with_s1 = [], "", False
        if "spearman" in sens:
            columns = [text(c) for c in sens["input_columns"][:]]
            groups = [text(g) for g in sens["groups"][:]]
            sp, sb, sr, sg = sens["spearman"][:], sens["sobol_binned"][:], sens["sobol_rank"][:], sens["sobol_group"][:]
            counts = sens["count"][:]
            sens_names = [text(n) for n in sens["scalars"][:]]
            n_max = int(counts.max()) if counts.size else 0
            with_s1 = n_max >= MIN_RUNS_FOR_S1
            considered = omitted = 0
            for i, name in enumerate(sens_names):
                if not scalar_is_reported(name, bodies) or counts[i] < 3:
                    continue
                threshold = 1.96 / np.sqrt(counts[i] - 1.0)  # |rho| a 5 % two-sided test of rho = 0 rejects
                for c, column in enumerate(columns):
                    considered += 1
                    if not abs(sp[i, c]) > threshold:
                        omitted += 1
                        continue
                    group = next(g for g in groups if column == g or column.startswith(g + "["))
                    row = [html.escape(name), html.escape(column), str(int(counts[i])), fmt(sp[i, c], 3)]
                    if with_s1:
                        row += [fmt(sb[i, c], 3), fmt(sr[i, c], 3), fmt(sg[i, groups.index(group)], 3)]
                    sens_rows.append(row)
            sens_note = (f"Rows: the reported bodies' scalars against each input where the Spearman rank correlation "
                         f"is significant at 5 % (|rho| > 1.96 / sqrt(n - 1)); {omitted} of {considered} pairs are not "
                         "and are left out (all of them: csv/sensitivity.csv). ")
            if not with_s1:
                sens_note += (f"No first-order Sobol index: n = {n_max} runs is below {MIN_RUNS_FOR_S1}; the given-data "
                              "estimators' spread at S = 0 is about 1 / sqrt(n), so an index under about "
                              f"{2.0 / np.sqrt(max(n_max, 1)):.2g} cannot be told from 0 (and can come out negative).")
        measured_rows = []
        if "measured" in stats:
            for name, g in stats["measured"].items():
                ga = g.attrs
                measured_rows.append((html.escape(name), str(int(ga["points_compared"])),
                                      *(fmt(ga[f"inside_sigma_{k}"], 3) for k in (1, 2, 3)),
                                      *(fmt(ga[f"inside_percentile_{k}"], 3) for k in (1, 2, 3)),
                                      fmt(ga["log_likelihood"], 6)))
        study = study_figure(stats, out, figures, SATURATION_LIMIT, f["inputs"] if "inputs" in f else None)
        notes.extend(support_notes(stats))
    parts = []
    completed = int((status == 0).sum())
    warning = small_sample_warning(completed)
    if warning:
        parts.append(f'<p class="warning">{html.escape(warning)}</p>')
    parts += ["<h2>Campaign</h2>", table(("item", "value"), summary_rows)]
    # the answer to the analyst's question first: the record against the two hypotheses
    if study:
        parts.append("<h2>The record against two hypotheses (the study's figure)</h2>")
        parts.append("<p>Per hypothesis (the runs of one track): the fraction of record rows inside each percentile "
                     "band (a lower bound is inside when the band's upper edge reaches it), ln L (a lower bound: ln of "
                     "the fraction of runs reaching it; a value: ln of the kernel density), with 95 % bootstrap "
                     "intervals over the runs (docs/statistics.md, &quot;Two hypotheses of one campaign&quot;).</p>")
        for name, rows_html, ratio, by_input in study:
            parts += [figure_html(name), rows_html, f"<p>{html.escape(ratio)}</p>"]
            if by_input:
                parts += ["<h3>The result per sampled input</h3>",
                          f"<p>Each lower bound of the record against the runs in {INPUT_BINS} equal-count bins of each "
                          "scalar sampled input (e.g. the contact model's restitution and friction where the campaign "
                          "samples them): how many of each track's runs reach the bound there, and the ratio of the "
                          "two fractions; with few runs per bin these counts are noisy (csv/hypotheses_by_input.csv)."
                          "</p>", by_input]
    if inside_rows:
        parts += ["<h2>Interpenetration (deepest per run, runs with any)</h2>",
                  table(("run", "status", "depth [m]", "t [s]", "body inside", "body solid"), inside_rows)]
    if budget_table:
        parts += [f"<h2>Budgets that do not close to {BUDGET_TARGET:g} (worst first)</h2>",
                  "<p>Each run's largest residual relative to its budget's terms, the body, the sample and the source "
                  "that changed most since the sample before (docs/output.md, docs/config.md on the tolerances)."
                  "</p>", table(("run", "relative residual", "body", "where"), budget_table)]
    if inputs_rows:
        parts += ["<h2>Inputs</h2>", table(("parameter", "unit", "shape"), inputs_rows)]
    parts.append("<h2>Figures</h2>")
    parts += [figure_html(n) for n in figures if not n.startswith("study_omega_")]
    parts += ["<h2>Scalar results (95 % intervals; percentiles: seeded bootstrap)</h2>",
              f"<p>{html.escape(scalar_note)}</p>",
              table(("scalar", "n", "mean [CI]", "std [CI]", "P15.87 [CI]", "P50 [CI]", "P84.13 [CI]", "range"),
                    scalar_rows)]
    parts += ["<h2>Sensitivity (standard-space inputs)</h2>", f"<p>{html.escape(sens_note)}</p>",
              table(("scalar", "input", "n", "Spearman") + (("S1 binned", "S1 rank", "S1 group (neighbour)")
                                                            if with_s1 else ()), sens_rows)]
    if measured_rows:
        parts += ["<h2>Measured data</h2>",
                  table(("series", "points", "in 1 sd", "in 2 sd", "in 3 sd", "in P 1", "in P 2", "in P 3", "ln L"),
                        measured_rows)]
    parts += ["<h2>Notes</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>"]
    write_page(out, "Campaign report", parts)
    return figures


# ------------------------------------------------------------------------------------------------------------
# Single-run report
# ------------------------------------------------------------------------------------------------------------


def quaternion_matrix(q):
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def followed_body(bodies, token):
    """The time series of the body holding the named body `token`, stitched over its tracks: a body holding
    several named components is named by all of them joined by '+', so the bay is one track per stage. At
    each split the parent's last and the child's first row share a time; the child's is kept. Adds
    'com_shift_B_m': where the current body's centre of mass is relative to that of the first track's, in
    body axes (a split keeps the pose, so the shift is R^T (r_child - r_parent) at the split)."""
    tracks = sorted((b for name, b in bodies.items() if token in name.split("+")), key=lambda b: b["t_s"][0])
    if not tracks:
        return None
    pieces, shifts, shift = [], [], np.zeros(3)
    for k, b in enumerate(tracks):
        rows = len(b["t_s"])
        if k + 1 < len(tracks) and tracks[k + 1]["t_s"][0] == b["t_s"][-1]:
            rows -= 1  # the parent's last row, where the child's first row is
        pieces.append({key: v[:rows] for key, v in b.items()})
        shifts.append(np.repeat(shift[None, :], rows, axis=0))
        if k + 1 < len(tracks):
            following = tracks[k + 1]
            shift = shift + quaternion_matrix(b["q_FB_wxyz"][-1:])[0].T @ (following["r_BF_F_m"][0] - b["r_BF_F_m"][-1])
    series = {key: np.concatenate([p[key] for p in pieces]) for key in pieces[0]}
    series["com_shift_B_m"] = np.concatenate(shifts)
    return series


def interpenetration_text(attrs):
    """The run file's deepest interpenetration (docs/output.md): depth, pair and time, or "none"."""
    depth = float(attrs.get("max_interpenetration_m", 0.0))
    inside = text(attrs.get("deepest_interpenetration_body_inside", ""))
    if depth <= 0.0 or not inside:
        return "none"
    return (f"{depth:.4g} m: {inside} in {text(attrs.get('deepest_interpenetration_body_solid', ''))} "
            f"({text(attrs.get('deepest_interpenetration_component_solid', ''))}) at t = "
            f"{float(attrs.get('deepest_interpenetration_t_s', 0.0)):.6g} s")


def event_label(kind, detail):
    return (detail.split(": ")[0] if kind == "fragmentation" else kind)[:40]


def run_report(directory, bodies_option):
    """Single-run figures: altitude against time, |omega| against altitude per body, the path of one body in
    the frame of another (default the REBR in the equipped bay: --bodies FRAME,MOVING), the moving body's heat
    flux, temperature and drag against altitude; the events marked on each."""
    out = os.path.join(directory, "report")
    os.makedirs(out, exist_ok=True)
    figures = []
    with h5py.File(os.path.join(directory, "run.h5"), "r") as f:
        bodies = {name: {k: g[k][:] for k in g if isinstance(g[k], h5py.Dataset)}  # not the segments group
                  for name, g in f["bodies"].items()}
        events = {k: f["events"][k][:] for k in f["events"]}
        status = text(f.attrs.get("status", ""))
        case_name = text(f.attrs.get("case_name", ""))
        deepest = interpenetration_text(f.attrs)
    kinds = [text(k) for k in events.get("kind", [])]
    details = [text(d) for d in events.get("detail", [])]
    event_t = events.get("t_s", np.zeros(0))
    event_h = events.get("altitude_m", np.zeros(0)) / 1000.0
    marked = [(t, h, event_label(k, d)) for t, h, k, d in zip(event_t, event_h, kinds, details)
              if k not in ("collision_counters",)]

    def mark_altitudes(ax, label=True):
        for _, h, name in marked:
            ax.axhline(h, color="0.6", lw=0.5, ls="--")
            if label:
                ax.text(ax.get_xlim()[1], h, name, fontsize=6, ha="right", va="bottom")

    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
    for name, b in bodies.items():
        ax.plot(b["t_s"], b["altitude_m"] / 1000.0, label=name, lw=0.8)
    for t, _, name in marked:
        ax.axvline(t, color="0.6", lw=0.5, ls="--")
        ax.text(t, ax.get_ylim()[1], name, rotation=90, fontsize=6, va="top")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("altitude [km]")
    ax.legend(fontsize=5, ncol=2)
    save(fig, out, "altitude_time.png", figures)

    fig, ax = plt.subplots(figsize=FIGURE_SIZE_IN)
    for name, b in bodies.items():
        ax.plot(np.degrees(np.linalg.norm(b["omega_B_rad_s"], axis=1)), b["altitude_m"] / 1000.0, label=name,
                lw=0.8)
    ax.set_xscale("symlog", linthresh=1.0)
    mark_altitudes(ax)
    ax.set_xlabel("|omega| [deg/s]")
    ax.set_ylabel("altitude [km]")
    ax.legend(fontsize=5, ncol=2)
    save(fig, out, "omega_altitude.png", figures)

    names = bodies_option
    if not names:  # the REBR in the equipped bay when the run has them, else the first two bodies
        has_bay = any("equipped_bay" in name.split("+") for name in bodies)
        names = ["equipped_bay", "rebr"] if has_bay and "rebr" in bodies else list(bodies)[:2]
    host = followed_body(bodies, names[0]) if len(names) >= 2 else None
    moving = bodies[names[1]] if len(names) >= 2 and names[1] in bodies else None
    if host is not None and moving is not None:
        t = moving["t_s"]
        keep = (t >= host["t_s"][0]) & (t <= host["t_s"][-1])
        index = np.searchsorted(host["t_s"], t[keep])  # both record at the output times
        index = np.clip(index, 0, len(host["t_s"]) - 1)
        same = host["t_s"][index] == t[keep]
        index, t_kept = index[same], t[keep][same]
        d_F = moving["r_BF_F_m"][keep][same] - host["r_BF_F_m"][index]
        d_A = np.einsum("nji,nj->ni", quaternion_matrix(host["q_FB_wxyz"][index]), d_F)  # R_FA^T d: A's axes
        d_A += host["com_shift_B_m"][index]
        altitude_km = moving["altitude_m"][keep][same] / 1000.0
        fig, axes = plt.subplots(1, 3, figsize=FIGURE_SIZE_IN)
        for ax, (i, j, label) in zip(axes, ((0, 1, "x-y (top)"), (0, 2, "x-z (side)"), (1, 2, "y-z (front)"))):
            ax.plot(d_A[:, i], d_A[:, j], color="0.8", lw=0.5)
            sc = ax.scatter(d_A[:, i], d_A[:, j], c=altitude_km, s=3, cmap="viridis")
            for t_event, _, name in marked:
                at = np.searchsorted(t_kept, t_event)
                if 0 < at < len(t_kept):
                    ax.plot(d_A[at, i], d_A[at, j], "rx", ms=5)
                    ax.annotate(name, (d_A[at, i], d_A[at, j]), fontsize=5)
            ax.set_xlabel(f"{'xyz'[i]} [m]")
            ax.set_ylabel(f"{'xyz'[j]} [m]")
            ax.set_title(label)
            ax.set_aspect("equal", adjustable="datalim")
        fig.colorbar(sc, ax=axes, label="altitude [km]", shrink=0.6)
        fig.suptitle(f"{names[1]} in the frame of {names[0]}: vehicle axes, origin at the centre of mass of "
                     f"the first body holding {names[0]}")
        save(fig, out, "relative_path.png", figures)

    focus = moving if moving is not None else next(iter(bodies.values()))
    focus_name = names[1] if moving is not None else next(iter(bodies))
    fig, axes = plt.subplots(1, 3, figsize=FIGURE_SIZE_IN, sharey=True)
    h_km = focus["altitude_m"] / 1000.0
    axes[0].plot(focus["heat_flux_stag_W_m2"], h_km, label="stagnation")
    axes[0].plot(focus["heat_flux_max_W_m2"], h_km, label="largest panel")
    axes[0].legend(fontsize=7)
    axes[1].plot(focus["temperature_K"], h_km)
    axes[2].plot(focus["drag_N"], h_km)
    for ax, label in zip(axes, ("heat flux [W/m^2]", "temperature [K]", "drag [N]")):
        mark_altitudes(ax, label=ax is axes[2])
        ax.set_xlabel(label)
    axes[0].set_ylabel("altitude [km]")
    fig.suptitle(f"{focus_name}: heat flux, temperature and drag")
    save(fig, out, "thermal_altitude.png", figures)

    rows = [(fmt(t, 7), fmt(h, 6), html.escape(k), html.escape(text(bd)), html.escape(d))
            for t, h, k, bd, d in zip(event_t, event_h, kinds, events.get("body", []), details)]
    parts = [f"<h2>Run</h2><p>case {html.escape(case_name)}, status {html.escape(status)}; deepest "
             f"interpenetration {html.escape(deepest)}</p>",
             "<h2>Events</h2>", table(("t [s]", "altitude [km]", "kind", "body", "detail"), rows), "<h2>Figures</h2>"]
    parts += [figure_html(n) for n in figures]
    write_page(out, "Run report", parts)
    return figures


def write_page(out, title, parts):
    style = ("body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse;font-size:12px}"
             "td,th{border:1px solid #ccc;padding:2px 6px}img{max-width:100%}figcaption{font-size:13px}"
             ".warning{border:2px solid #c53030;background:#fff5f5;padding:6px 10px}"
             ".file{color:#718096;font-size:11px}")
    page = (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>\n" + "\n".join(parts) +
            "\n</body></html>\n")
    with open(os.path.join(out, "index.html"), "w", encoding="utf-8") as handle:
        handle.write(page)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("directory")
    parser.add_argument("--bodies", default="", help="comma-separated bodies of the figure set")
    parser.add_argument("--saturation-limit", type=float, default=None, help="(shown with the measured data)")
    args = parser.parse_args()
    global SATURATION_LIMIT
    SATURATION_LIMIT = args.saturation_limit
    bodies = [b for b in args.bodies.split(",") if b]
    if os.path.exists(os.path.join(args.directory, "campaign.h5")):
        figures = campaign_report(args.directory, bodies)
    elif os.path.exists(os.path.join(args.directory, "run.h5")):
        figures = run_report(args.directory, bodies)
    else:
        sys.exit(f"{args.directory}: holds neither campaign.h5 nor run.h5")
    with open(os.path.join(args.directory, "report", "figures.txt"), "w", encoding="utf-8") as handle:
        handle.write("".join(f"{name}\n" for name in figures))


# errno values that mean the storage refused a write (a full disk, a quota, an I/O error, a file-size limit,
# a read-only file system): exit 4, as breakup does (docs/campaign.md "Exit codes").
STORAGE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS}

if __name__ == "__main__":
    try:
        main()
    except OSError as error:
        if error.errno not in STORAGE_ERRNOS:
            raise
        where = error.filename or "report.py"
        print(f"error: {where}: the storage refused a write: {os.strerror(error.errno)}", file=sys.stderr)
        sys.exit(4)
