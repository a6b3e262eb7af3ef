"""Figures of the rigid-plastic model: one case (crater profile, trajectory) and SPH vs rigid-plastic sweeps."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import _save  # noqa: E402

MM, UM, US = 1e3, 1e6, 1e6


def _crater_window(x, y, pad=0.15):
    cut = np.flatnonzero(y < 0.0)
    if cut.size == 0:
        return float(x[0]), float(x[-1])
    a, b = x[cut[0]], x[cut[-1]]
    w = max(b - a, 1e-9)
    return float(a - pad * w), float(b + pad * w)


def outline_at(verts, xc, yc, theta):
    c, s = math.cos(theta), math.sin(theta)
    return verts @ np.array([[c, s], [-s, c]]) + np.array([xc, yc])


def case_figures(out, verts, hist, x, y, summary):
    """crater_profile.png, trajectory.png and angular_velocity.png of one rigid-plastic run."""
    out = Path(out)
    x0, x1 = _crater_window(x, y)
    w = (x >= x0) & (x <= x1)
    unit, ul = (UM, "\u00b5m") if x1 - x0 < 2e-3 else (MM, "mm")
    fig, ax = plt.subplots(figsize=(9, 3.4), layout="constrained")
    ax.plot(x[w] * unit, y[w] * unit, "k-", lw=1.2, label="final surface (rigid-plastic)")
    ax.axhline(0.0, color="0.6", ls="--", lw=0.8, label="initial surface")
    ax.set_xlabel(f"x ({ul})")
    ax.set_ylabel(f"y ({ul})")
    ax.set_title(f"rigid-plastic crater, P = {summary['flow_pressure'] / 1e6:.0f} MPa: depth "
                 f"{summary['crater_depth'] * unit:.3g} {ul}, length {summary['crater_length'] * unit:.3g} {ul}, "
                 f"area {summary['crater_area'] * unit**2:.3g} {ul}$^2$", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, out / "crater_profile.png")
    # trajectory: outlines over the final surface, coloured by time
    t = hist["time"]
    on = np.flatnonzero(hist["contact_length"] > 0)
    k0 = max(int(on[0]) - 1, 0) if on.size else 0
    k1 = min(int(on[-1]) + 1, t.size - 1) if on.size else t.size - 1
    picks = np.unique(np.linspace(k0, k1, 9).round().astype(int))
    fig, ax = plt.subplots(figsize=(9, 5), layout="constrained")
    cmap = plt.get_cmap("viridis")
    xs_all = [x0, x1]
    for i, k in enumerate(picks):
        o = outline_at(verts, hist["xc"][k], hist["yc"][k], hist["theta"][k])
        o = np.vstack([o, o[:1]])
        col = cmap(i / max(len(picks) - 1, 1))
        ax.plot(o[:, 0] * unit, o[:, 1] * unit, color=col, lw=1, label=f"{t[k] * US:.2f} \u00b5s")
        xs_all += [o[:, 0].min(), o[:, 0].max()]
    ax.plot(hist["xc"][k0:k1 + 1] * unit, hist["yc"][k0:k1 + 1] * unit, ":", color="0.4", lw=0.8)
    a, b = min(xs_all), max(xs_all)
    ww = (x >= a) & (x <= b)
    ax.plot(x[ww] * unit, y[ww] * unit, "k-", lw=1.2)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({ul})")
    ax.set_ylabel(f"y ({ul})")
    ax.legend(fontsize=7, loc="upper right", ncol=3)
    ax.set_title(f"rigid-plastic trajectory: rebound {summary['rebound_speed']:.1f} m/s at "
                 f"{summary['rebound_angle_deg']:.1f}\u00b0, \u03c9 {summary['rebound_omega']:.3g} rad/s "
                 f"(+ = backward), energy loss {summary['energy_loss']:.3f}", fontsize=9)
    _save(fig, out / "trajectory.png")
    direction = 1.0 if hist["vx"][0] >= 0 else -1.0
    fig, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
    ax.plot(t * US, direction * hist["omega"], "-", lw=1.2)
    ax.axhline(0, color="k", lw=0.6)
    ax2 = ax.twinx()
    ax2.fill_between(t * US, 0, hist["contact_length"] * unit, color="0.85", step="post")
    ax2.set_ylabel(f"active outline length ({ul})", color="0.5")
    ax.set_zorder(ax2.get_zorder() + 1)
    ax.patch.set_visible(False)
    ax.set_xlabel("t (\u00b5s)")
    ax.set_ylabel("angular velocity (rad/s), + = backward")
    _save(fig, out / "angular_velocity.png")


#: the overlay's panels: (column, label, scale)
OVERLAY = (("rebound_speed", "rebound speed (m/s)", 1.0), ("rebound_angle_deg", "rebound angle (deg)", 1.0),
           ("rebound_omega", "\u03c9 (10$^3$ rad/s), + = backward", 1e-3), ("energy_loss", "energy loss", 1.0),
           ("crater_area", "crater area (\u00b5m$^2$)", 1e12), ("crater_depth", "crater depth (\u00b5m)", 1e6))


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def overlay(path, rows, xkey="orientation_deg", title=""):
    """SPH and rigid-plastic against the swept value: a panel per quantity, a line per model (and group)."""
    done = [r for r in rows if r.get("status") == "done"]
    groups = sorted({str(r.get("particle", "")) for r in done})
    fig, axs = plt.subplots(3, 2, figsize=(10, 8.5), sharex=True, layout="constrained")
    style = {"sph": dict(ls="-", marker="o"), "rigid-plastic": dict(ls="--", marker="s")}
    colours = plt.get_cmap("tab10")
    for ax, (col, lab, sc) in zip(axs.flat, OVERLAY):
        for gi, g in enumerate(groups):
            for model in ("sph", "rigid-plastic"):
                rs = sorted((r for r in done if str(r.get("particle", "")) == g and r.get("model", "sph") == model),
                            key=lambda r: _num(r.get(xkey)))
                if not rs:
                    continue
                xv = np.array([_num(r.get(xkey)) for r in rs])
                yv = np.array([_num(r.get(col)) for r in rs]) * sc
                dense = len(rs) > 40
                st = dict(style[model])
                if dense:
                    st["marker"] = None
                name = g.replace("particle_", "particle ") + " " + model if len(groups) > 1 else model
                ax.plot(xv, yv, color=colours(2 * gi + (model != "sph")), lw=1.1, ms=4, label=name, **st)
        ax.set_ylabel(lab, fontsize=9)
        ax.grid(alpha=0.3)
        if col == "rebound_omega":
            ax.axhline(0, color="k", lw=0.6)
    for ax in axs[-1]:
        ax.set_xlabel("initial orientation \u03b8$_i$ (deg)" if xkey == "orientation_deg" else xkey)
        if xkey == "orientation_deg":
            ax.xaxis.set_major_locator(matplotlib.ticker.MultipleLocator(60))
    axs[0, 0].legend(fontsize=8)
    fig.suptitle(title or "SPH and rigid-plastic model against orientation", fontsize=10)
    _save(fig, Path(path))


#: more values along the swept axis than this: the mechanism map is a strip (sweep_plots.mechanisms draws a
#: marker and a number per case, 0.6 inch apart: 220 inches wide for a sweep every degree)
DENSE = 60


def mechanism_strip(path, lay):
    """The mechanism map of a dense sweep: a row per group, a coloured bar per case (its mechanism), a
    marker above it for the sense of rotation (up: backward, down: forward)."""
    from matplotlib.lines import Line2D

    from . import study as sweep_plots

    ng = len(lay.groups)
    fig, ax = plt.subplots(figsize=(10, 1.6 + 0.7 * ng), layout="constrained")
    xs = np.array(lay.xvalues, dtype=float) if lay.xvalues else np.zeros(1)
    width = float(np.min(np.diff(np.unique(xs)))) if np.unique(xs).size > 1 else 1.0
    seen = set()
    for k, (_, rs) in enumerate(lay.groups):
        yk = ng - 1 - k
        done = [r for r in rs if r.get("status") == "done"]
        for mech in sorted({r.get("mechanism") or "unclassified" for r in done}):
            x = [_num(r.get(lay.xkey)) for r in done if (r.get("mechanism") or "unclassified") == mech]
            ax.bar(x, 0.5, width=width, bottom=yk - 0.3, color=sweep_plots.MECH_COLOURS.get(mech, "tab:purple"),
                   lw=0, align="center")
            seen.add(mech)
        w = np.array([_num(r.get("rebound_omega")) for r in done])
        x = np.array([_num(r.get(lay.xkey)) for r in done])
        ax.plot(x[w > 0], np.full((w > 0).sum(), yk + 0.3), "^", color="k", ms=2.5)
        ax.plot(x[w < 0], np.full((w < 0).sum(), yk + 0.3), "v", color="0.45", ms=2.5)
        bad = [_num(r.get(lay.xkey)) for r in rs if r.get("status") != "done"]
        if bad:
            ax.plot(bad, [yk] * len(bad), "x", color="0.3", ms=5)
            seen.add("failed")
    ax.set_yticks(range(ng))
    ax.set_yticklabels([lab for lab, _ in lay.groups][::-1], fontsize=8)
    ax.set_ylim(-0.6, ng - 0.3)
    ax.set_xlabel(sweep_plots._x_label(lay.xkey))
    if lay.xkey == "orientation_deg":
        ax.xaxis.set_major_locator(matplotlib.ticker.MultipleLocator(30))
    ax.grid(alpha=0.3, axis="x")
    h = [Line2D([], [], ls="", marker="s", color=sweep_plots.MECH_COLOURS.get(m, "tab:purple"), ms=7, label=m)
         for m in sorted(seen - {"failed"})]
    h += [Line2D([], [], ls="", marker="^", color="k", ms=5, label="\u03c9 > 0 (backward)"),
          Line2D([], [], ls="", marker="v", color="0.45", ms=5, label="\u03c9 < 0 (forward)")]
    if "failed" in seen:
        h.append(Line2D([], [], ls="", marker="x", color="0.3", ms=5, label="failed"))
    fig.legend(handles=h, loc="outside right center", fontsize=7.5, title="mechanism / rotation", title_fontsize=8)
    fig.suptitle(sweep_plots._sup(lay, f"Mechanism map, {len(lay.all)} cases (rigid-plastic)"), fontsize=10)
    _save(fig, Path(path))


def sweep_figures(out, table) -> list:
    """The figures of a sweep with rigid-plastic rows: the overlay (sweep_models.png) and, when
    there are no SPH rows, the table's energy/rake and mechanism figures of the rigid-plastic rows."""
    import sys

    from . import study as sweep_plots

    out = Path(out)
    rows = [r for r in table if r.get("status") == "done"]
    if not rows:
        print("sweep figures: no finished case, nothing drawn", file=sys.stderr)
        return []
    lay = sweep_plots.Layout([r for r in table if r.get("model") == "rigid-plastic"])
    xkey = lay.xkey
    jobs = [("sweep_models.png", lambda: overlay(out / "sweep_models.png", rows, xkey=xkey))]
    if all(r.get("model") == "rigid-plastic" for r in table):
        dense = len(lay.xvalues) > DENSE
        jobs += [("sweep_energy_rake.png", lambda: sweep_plots.energy_rake(out, lay)),
                 ("sweep_mechanisms.png", (lambda: mechanism_strip(out / "sweep_mechanisms.png", lay)) if dense
                  else (lambda: sweep_plots.mechanisms(out, lay)))]
    return sweep_plots.draw(out, jobs)
