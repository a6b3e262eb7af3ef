"""Figures of a parameter study (the paper's Figs. 10-14), drawn from the case folders.

``study_figures(out, table)`` writes into the study folder ``out``:

* ``sweep_morphology.png``  final surface of every case, nodes coloured by plastic strain (Figs. 10-11)
* ``sweep_profiles.png``    crater profiles y_s(x) overlaid, a panel per particle (group)
* ``sweep_energy_rake.png`` energy loss and rake angle against the swept value
* ``sweep_mechanisms.png``  mechanism map, marker shape = sense of the rebound rotation
* ``sweep_trajectories.png`` particle outlines over the final surface, coloured by time (Fig. 13)
* ``sweep_omega.png``       angular velocity against time (Fig. 14)

The x axis / legend key is the first of orientation_deg, angle_deg, speed (then
spacing_mm and any other swept column) that takes more than one value, else
case_id; the cases are grouped (rows, panels, series) by the other columns that
vary (normally the particle). Failed rows are shown as "failed" where a case
has a place of its own (morphology, trajectories, mechanism map) and left out
elsewhere.

The parts: erosion.plots.studylayout (the keys, labels and Layout of the table), .studydata
(CaseData: what a case's results.h5 gives the figures) and .studypanels (the panel grid,
titles, blanks); this module draws the figures. Every name of the parts is importable from
here too.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .common import _save  # noqa: E402
from .studydata import MM, US, CaseData, _load  # noqa: E402
from .studylayout import (GROUP_KEYS, KEY_TEXT, X_KEYS, Layout, _distinct, _extra_keys,  # noqa: E402, F401
                          _fmt_value, _group_label, _is_num_col, _num, _same, _tied, _x_label, _x_text,
                          choose_keys)
from .studypanels import (_blank, _marker_size, _panel_grid, _panel_title, _panels, _short_error,  # noqa: E402, F401
                          _sup)

MECHANISMS = ("cutting-I", "cutting-II", "ploughing", "prying-off")
MECH_COLOURS = {"cutting-I": "tab:red", "cutting-II": "tab:orange", "ploughing": "tab:blue",
                "prying-off": "tab:green", "unclassified": "0.55"}
STRAIN_CMAP = "inferno"


# ---------------------------------------------------------------- 1 morphology
def morphology(out: Path, lay: Layout, data: dict):
    """Every case's final surface, zoomed to its crater, all panels at one scale and one
    vertical exaggeration (stated in the title)."""
    from .impact import crater_window, nice_exaggeration

    grid, ncols = lay.grid()
    good = {k: v for k, v in data.items() if isinstance(v, CaseData)}
    zones = {}
    for k, cd in good.items():
        if cd.crater_y.size:
            a, b = crater_window(cd.crater_x, cd.crater_y - cd.y_surface, cd.d, margin=0.0)
            zones[k] = (a, b) if b - a < 0.8 * cd.length else cd.zone()
        else:
            zones[k] = cd.zone()
    dmax = max([v.d for v in good.values()] or [1e-5])
    lmin = min([v.length for v in good.values()] or [1e-3])
    widths = np.array([b - a for a, b in zones.values()] or [1e-4])
    marg = max(0.25 * float(np.median(widths)), 4 * dmax)
    # one window width for all panels (same scale): the widest crater, but no more than 0.6 target
    # lengths; a zone wider than that is shown from its start (where the particle strikes first)
    width = min(float(widths.max()) + 2 * marg, 0.6 * lmin)
    wins = {}
    for k, (a, b) in zones.items():
        cd = good[k]
        lo_x = 0.5 * (a + b) - width / 2
        if b - a + 2 * marg > width:
            lo_x = a - marg if cd.direction_x >= 0 else b + marg - width
        lo_x = float(np.clip(lo_x, -cd.length / 2, cd.length / 2 - width))
        wins[k] = (lo_x, lo_x + width)
    lo, hi = 0.0, 0.0
    for k, cd in good.items():
        a, b = wins[k]
        w = (cd.crater_x >= a) & (cd.crater_x <= b) & np.isfinite(cd.crater_y) if cd.crater_y.size else None
        if w is not None and w.any():
            lo = min(lo, float(cd.crater_y[w].min()) - cd.y_surface)
            hi = max(hi, float(cd.crater_y[w].max()) - cd.y_surface)
    lo, hi = lo - max(0.6 * (hi - lo), 3 * dmax), hi + 2 * dmax
    ve = nice_exaggeration(width, hi - lo, ratio=0.45)
    ys0 = float(np.median([cd.y_surface for cd in good.values()])) if good else 0.0
    lo, hi = lo + ys0, hi + ys0
    vmax = 0.0
    for k, cd in good.items():
        a, b = wins[k]
        m = (cd.x[:, 0] >= a) & (cd.x[:, 0] <= b) & (cd.x[:, 1] >= lo)
        if m.any():
            vmax = max(vmax, float(np.percentile(cd.eps_p[m], 99.5)))
    vmax = vmax if vmax > 0 else 1.0
    nrows = len(grid)
    sc, unit = (1e6, "um") if width < 2e-3 else (MM, "mm")
    fig, axs, cax, pw = _panel_grid(nrows, ncols, (hi - lo) * ve / width,
                                    _sup(lay, f"Final surface morphology, zoomed to the craters, vertical exaggeration "
                                         f"{ve}x: nodes coloured by plastic strain; cyan: crater below the initial "
                                         "surface (dashed)"))
    pending = []
    usable = {k for k, cd in data.items() if isinstance(cd, CaseData)}
    for ax, r, cd in _panels(axs, grid, lay, data, usable, nrows):
        a, b = wins[r["case_id"]]
        m = (cd.x[:, 0] >= a - cd.d) & (cd.x[:, 0] <= b + cd.d) & (cd.x[:, 1] >= lo - cd.d) & \
            (cd.x[:, 1] <= hi + cd.d)
        pending.append((ax, cd, m))
        ax.set_aspect(ve)
        ax.set_xlim(a * sc, b * sc)
        ax.set_ylim(lo * sc, hi * sc)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.axhline(cd.y_surface * sc, color="0.5", ls="--", lw=0.6, zorder=3)
        if ax.get_ylabel():
            ax.set_ylabel(ax.get_ylabel().replace("(mm)", f"({unit})"), fontsize=7)
        if ax.get_xlabel():
            ax.set_xlabel(f"x ({unit})", fontsize=7)
        if cd.crater_y.size:
            cx, cy = cd.crater_x * sc, cd.crater_y * sc
            ys = cd.y_surface * sc
            ax.fill_between(cx, cy, ys, where=cy < ys - cd.d / 4 * sc, color="tab:cyan", alpha=0.45, lw=0,
                            interpolate=True, step="mid", zorder=2)
            ax.step(cx, cy, where="mid", color="tab:cyan", lw=0.9, zorder=3)
    norm = matplotlib.colors.Normalize(0.0, vmax)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=STRAIN_CMAP), cax=cax, label="equivalent plastic strain")
    for ax, cd, m in pending:
        ax.scatter(cd.x[m, 0] * sc, cd.x[m, 1] * sc, c=cd.eps_p[m], s=_marker_size(pw, cd.d, width), marker="s",
                   cmap=STRAIN_CMAP, norm=norm, linewidths=0, zorder=1)
    _save(fig, out / "sweep_morphology.png")


# ---------------------------------------------------------------- 2 profiles
def profiles(out: Path, lay: Layout, data: dict):
    groups = [(lab, [r for r in rs if r.get("status") == "done" and isinstance(data.get(r["case_id"]), CaseData)])
              for lab, rs in lay.groups]
    groups = [g for g in groups if g[1]]
    good = [data[r["case_id"]] for _, rs in groups for r in rs]
    a = min(cd.zone()[0] for cd in good)
    b = max(cd.zone()[1] for cd in good)
    dmax = max(cd.d for cd in good)
    marg = max(0.3 * (b - a), 6 * dmax, 1e-4)
    half = max(cd.length for cd in good) / 2
    a, b = max(a - marg, -half), min(b + marg, half)
    n = len(groups)
    fig, axs = plt.subplots(n, 1, figsize=(9.5, 1.1 + 2.3 * n), sharex=True, sharey=True, squeeze=False,
                            layout="constrained")
    handles = {}
    for ax, (lab, rs) in zip(axs[:, 0], groups):
        for r in rs:
            cd = data[r["case_id"]]
            w = (cd.crater_x >= a - cd.d) & (cd.crater_x <= b + cd.d)
            (ln,) = ax.step(cd.crater_x[w] * MM, cd.crater_y[w] * 1e6, where="mid", color=lay.colour(r), lw=1.1)
            key = _fmt_value(lay.xkey, r.get(lay.xkey)) if lay.xkey != "case_id" else f"#{int(_num(r['case_id']))}"
            handles.setdefault(key, ln)
        ys = np.median([data[r["case_id"]].y_surface for r in rs])
        ax.axhline(ys * 1e6, color="0.4", ls="--", lw=0.8)
        ax.set_ylabel("y$_s$ (\u00b5m)")
        ax.set_title(lab if lay.gkeys else lay.fixed, fontsize=9)
        ax.grid(alpha=0.3)
    axs[-1, 0].set_xlim(a * MM, b * MM)
    axs[-1, 0].set_xlabel("x (mm)")
    handles["initial surface"] = Line2D([], [], color="0.4", ls="--", lw=0.8)
    title = KEY_TEXT.get(lay.xkey, (lay.xkey, lay.xkey))[1]
    fig.legend(list(handles.values()), list(handles), loc="outside right upper", fontsize=7.5, title=title,
               title_fontsize=8)
    fig.suptitle(_sup(lay, "Final crater profiles y$_s$(x) (y exaggerated)", one_group=False), fontsize=10)
    _save(fig, out / "sweep_profiles.png")


# ---------------------------------------------------------------- 3 energy loss and rake angle
def energy_rake(out: Path, lay: Layout):
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 6.2), sharex=True, layout="constrained")
    markers = "osD^v<>pX*"
    for k, (lab, rs) in enumerate(lay.groups):
        rs = [r for r in rs if r.get("status") == "done"]
        if not rs:
            continue
        x = np.array([_num(r.get(lay.xkey)) for r in rs])
        for ax, col in zip(axs, ("energy_loss", "rake_angle_deg")):
            y = np.array([_num(r.get(col)) for r in rs])
            ax.plot(x, y, "-", marker=markers[k % len(markers)], ms=5, lw=1.2, label=lab)
    axs[0].set_ylabel("energy loss 1 \u2212 E$_r$/E$_i$")
    axs[1].set_ylabel("rake angle at first contact (deg)")
    axs[1].axhline(0, color="k", lw=0.6)
    axs[1].set_xlabel(_x_label(lay.xkey))
    _angle_ticks(axs[1], lay)
    for ax in axs:
        ax.grid(alpha=0.3)
    if len(lay.groups) > 1:
        axs[0].legend(fontsize=8)
    axs[0].set_title("Energy loss and rake angle" + ("" if lay.gkeys else f": {lay.fixed}"),
                     fontsize=10)
    _save(fig, out / "sweep_energy_rake.png")


def _angle_ticks(ax, lay: Layout):
    if lay.xkey in ("orientation_deg", "angle_deg") and lay.xvalues:
        span = max(lay.xvalues) - min(lay.xvalues)
        if span >= 120:
            ax.xaxis.set_major_locator(matplotlib.ticker.MultipleLocator(60 if span > 240 else 30))
    if lay.xkey == "case_id":
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    if len(lay.xvalues) == 1:  # one value: a tick on it, not a range of 0.1 around it
        v = lay.xvalues[0]
        w = max(1.0, 0.1 * abs(v))
        ax.set_xlim(v - w, v + w)
        ax.set_xticks([v])


# ---------------------------------------------------------------- 4 mechanism map
def mechanisms(out: Path, lay: Layout):
    """The mechanism map: a marker per run, coloured by mechanism, pointing up for backward
    rotation; with realisations (a table column), a case's realisations side by side in its slot."""
    ng = len(lay.groups)
    def realisation(r) -> int:
        k = _num(r.get("realisation", 0))
        return int(k) if np.isfinite(k) else 0

    n_real = 1 + max((realisation(r) for r in lay.all), default=0)
    fig, ax = plt.subplots(figsize=(max(7.5, 0.6 * len(lay.xvalues) + 4.0), 2.0 + 0.75 * ng), layout="constrained")
    seen = set()
    xs_all = lay.xvalues or [0.0]
    dx = (max(xs_all) - min(xs_all)) / max(len(xs_all) - 1, 1) if len(xs_all) > 1 else 1.0
    step = 0.8 * dx / n_real  # the realisations of a case share 80 % of its slot
    for k, (lab, rs) in enumerate(lay.groups):
        yk = ng - 1 - k
        for r in rs:
            x = _num(r.get(lay.xkey)) + (realisation(r) - 0.5 * (n_real - 1)) * step
            if r.get("status") != "done":
                ax.plot(x, yk, "x", color="0.3", ms=8, mew=1.5)
                seen.add("failed")
                continue
            mech = r.get("mechanism") or "unclassified"
            mech = mech if mech in MECH_COLOURS else str(mech)
            col = MECH_COLOURS.get(mech, "tab:purple")
            seen.add(mech)
            w = _num(r.get("rebound_omega"))
            mk = "^" if w > 0 else ("v" if w < 0 else "s")
            ax.plot(x, yk, mk, color=col, ms=11 if n_real == 1 else max(5, 12 - 1.5 * n_real), mec="k", mew=0.6)
            if np.isfinite(w) and n_real == 1:
                ax.annotate(f"{w / 1e3:.0f}", (x, yk), xytext=(0, -12), textcoords="offset points", ha="center",
                            va="top", fontsize=6.5, color="0.25")
    ax.set_yticks(range(ng))
    ax.set_yticklabels([lab for lab, _ in lay.groups][::-1], fontsize=8)
    ax.set_ylim(-0.7, ng - 0.4)
    ax.set_xlim(min(xs_all) - 0.6 * dx, max(xs_all) + 0.6 * dx)
    ax.set_xlabel(_x_label(lay.xkey))
    if lay.xkey in ("orientation_deg", "angle_deg") or len(xs_all) <= 16:
        ax.set_xticks(xs_all)
        ax.tick_params(axis="x", labelsize=7 if len(xs_all) > 12 else 8)
    ax.grid(alpha=0.3)
    h = [Line2D([], [], ls="", marker="o", color=MECH_COLOURS[m], mec="k", mew=0.6, ms=8, label=m)
         for m in MECHANISMS]
    h += [Line2D([], [], ls="", marker="o", color=MECH_COLOURS.get(m, "tab:purple"), mec="k", mew=0.6, ms=8,
                 label=m) for m in sorted(seen - set(MECHANISMS) - {"failed"})]
    h += [Line2D([], [], ls="", marker="^", color="w", mec="k", ms=8, label="rebound \u03c9 > 0 (backward)"),
          Line2D([], [], ls="", marker="v", color="w", mec="k", ms=8, label="rebound \u03c9 < 0 (forward)")]
    if "failed" in seen:
        h.append(Line2D([], [], ls="", marker="x", color="0.3", ms=8, mew=1.5, label="failed"))
    fig.legend(handles=h, loc="outside right center", fontsize=7.5, title="mechanism / rotation", title_fontsize=8)
    title = ("Mechanism map (numbers: rebound \u03c9 in 10$^3$ rad/s, + = backward)" if n_real == 1 else
             f"Mechanism map, {n_real} realisations a case side by side")
    fig.suptitle(_sup(lay, title), fontsize=10)
    _save(fig, out / "sweep_mechanisms.png")


# ---------------------------------------------------------------- 5 trajectories
def trajectories(out: Path, lay: Layout, data: dict, n_outlines: int = 8):
    grid, ncols = lay.grid()
    good = {k: v for k, v in data.items() if isinstance(v, CaseData) and v.body0 is not None}
    if not good:
        raise ValueError("no case with a body history")
    picks = {}
    xs, ys = [], []
    tmax = max(float(cd.time[-1]) for cd in good.values()) or 1.0
    for k, cd in good.items():
        t_targets = np.linspace(0.0, cd.time[-1], n_outlines)
        idx = np.unique(np.clip(np.searchsorted(cd.time, t_targets), 0, cd.time.size - 1))
        picks[k] = idx
        v = np.vstack([cd.outline(i) for i in idx])
        xs += [v[:, 0].min(), v[:, 0].max()]
        ys.append(v[:, 1].max())
    x0, x1 = min(xs), max(xs)
    y1 = max(ys)
    surf = min(cd.y_surface for cd in good.values())
    y0 = surf - max(0.15 * (y1 - surf), 2 * max(cd.d for cd in good.values()))
    padx, pady = 0.04 * (x1 - x0), 0.06 * (y1 - y0)
    x0, x1, y0, y1 = x0 - padx, x1 + padx, y0 - pady, y1 + pady
    nrows = len(grid)
    fig, axs, cax, _ = _panel_grid(nrows, ncols, (y1 - y0) / (x1 - x0),
                                   _sup(lay, f"Particle trajectories: outlines at {n_outlines} times over the final "
                                        "surface; grey: centroid path"))
    cmap = plt.get_cmap("viridis")
    # square-root time scale: the short runs still get more than the first shades
    norm = matplotlib.colors.PowerNorm(0.5, 0.0, tmax * US)
    for ax, r, cd in _panels(axs, grid, lay, data, good, nrows):
        ax.set_xlim(x0 * MM, x1 * MM)
        ax.set_ylim(y0 * MM, y1 * MM)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
        if cd.crater_y.size:
            ax.fill_between(cd.crater_x * MM, cd.crater_y * MM, y0 * MM, color="0.85", lw=0, step="mid")
            ax.step(cd.crater_x * MM, cd.crater_y * MM, where="mid", color="k", lw=0.8)
        ax.plot(cd.xc * MM, cd.yc * MM, "-", color="0.6", lw=0.6)
        for k in picks[r["case_id"]]:
            v = cd.outline(k)
            v = np.vstack([v, v[:1]])
            ax.plot(v[:, 0] * MM, v[:, 1] * MM, "-", color=cmap(norm(cd.time[k] * US)), lw=0.9)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax, label="t (\u00b5s)")
    _save(fig, out / "sweep_trajectories.png")


# ---------------------------------------------------------------- 6 angular velocity
def omega(out: Path, lay: Layout, data: dict):
    groups = [(lab, [r for r in rs if r.get("status") == "done" and isinstance(data.get(r["case_id"]), CaseData)
                     and data[r["case_id"]].body0 is not None]) for lab, rs in lay.groups]
    groups = [g for g in groups if g[1]]
    n = len(groups)
    ncols = 1 if n <= 3 else 2
    nrows = math.ceil(n / ncols)
    fig, axs = plt.subplots(nrows, ncols, figsize=(8.5 if ncols == 1 else 12, 1.0 + 2.4 * nrows), sharex=True,
                            sharey=True, squeeze=False, layout="constrained")
    handles = {}
    for ax, (lab, rs) in zip(axs.flat, groups):
        for r in rs:
            cd = data[r["case_id"]]
            (ln,) = ax.plot(cd.time * US, cd.direction * cd.omega / 1e3, "-", lw=1.1, color=lay.colour(r))
            key = _fmt_value(lay.xkey, r.get(lay.xkey)) if lay.xkey != "case_id" else f"#{int(_num(r['case_id']))}"
            handles.setdefault(key, ln)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_title(lab if lay.gkeys else lay.fixed, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axs.flat[n:]:
        ax.set_axis_off()
    for ax in axs[:, 0]:
        ax.set_ylabel("\u03c9 (10$^3$ rad/s), + = backward", fontsize=8)
    for j in range(ncols):
        col = [axs[i, j] for i in range(nrows) if i * ncols + j < n]
        if col:
            col[-1].set_xlabel("t (\u00b5s)")
            col[-1].tick_params(labelbottom=True)
    title = KEY_TEXT.get(lay.xkey, (lay.xkey, lay.xkey))[1]
    fig.legend(list(handles.values()), list(handles), loc="outside right upper", fontsize=7.5, title=title,
               title_fontsize=8)
    fig.suptitle(_sup(lay, "Angular velocity of the particle", one_group=False), fontsize=10)
    _save(fig, out / "sweep_omega.png")


# ---------------------------------------------------------------- all of them
FIGURES = ("sweep_morphology.png", "sweep_profiles.png", "sweep_energy_rake.png", "sweep_mechanisms.png",
           "sweep_trajectories.png", "sweep_omega.png")


def study_figures(out, table, realisations=None) -> list:
    """Draw the study's figures into out; returns the paths written.

    realisations: the rows of every realisation (each at its case's nominal values); the
    mechanism map then shows them all, the other figures the rows of ``table``. A figure that
    cannot be drawn is reported on stderr and the others are still drawn; with no finished
    case nothing is drawn.
    """
    out = Path(out)
    lay = Layout(list(table))
    lay_all = Layout(list(realisations)) if realisations else lay
    if not lay.done:
        print("sweep figures: no finished case, nothing drawn", file=sys.stderr)
        return []
    data = _load(out, lay.done)
    jobs = [("sweep_morphology.png", lambda: morphology(out, lay, data)),
            ("sweep_profiles.png", lambda: profiles(out, lay, data)),
            ("sweep_energy_rake.png", lambda: energy_rake(out, lay)),
            ("sweep_mechanisms.png", lambda: mechanisms(out, lay_all)),
            ("sweep_trajectories.png", lambda: trajectories(out, lay, data)),
            ("sweep_omega.png", lambda: omega(out, lay, data))]
    return draw(out, jobs)


def draw(out: Path, jobs) -> list:
    """Run the figure jobs [(file name, callable), ...]; a failure is reported and the rest drawn."""
    written = []
    for name, job in jobs:
        try:
            job()
            written.append(out / name)
        except Exception as exc:  # noqa: BLE001 - one figure's failure must not lose the others
            plt.close("all")
            print(f"sweep figures: {name} not drawn: {type(exc).__name__}: {exc}", file=sys.stderr)
    return written
