"""The impact's figures: the crater profile, the snapshots and the animation of the contact."""

from __future__ import annotations

import numpy as np

from ..io import files as io
from .common import _save, plt, target_field


def _outline(ax, verts, s=1e3, **kw):
    v = np.vstack([verts, verts[:1]])
    ax.plot(v[:, 0] * s, v[:, 1] * s, **kw)


_NICE = (1, 2, 5)


def nice_exaggeration(x_span: float, y_span: float, ratio: float = 0.4) -> int:
    """A round vertical exaggeration (1, 2, 5, 10, 20, ...) that draws y_span at about
    ratio x x_span, never above it (and at least 1)."""
    if y_span <= 0 or x_span <= 0:
        return 1
    raw = ratio * x_span / y_span
    if raw <= 1:
        return 1
    e = 10 ** np.floor(np.log10(raw))
    best = 1
    for k in range(-1, 2):
        for n in _NICE:
            v = n * e * 10.0 ** k
            if v <= raw * (1 + 1e-9) and v > best:
                best = v
    return int(round(best))


def crater_window(xc, ys, d: float, margin: float = 0.5) -> tuple:
    """(x0, x1) of the crater: the bins below -d/4, or else those off the surface by more
    than d/4, widened by margin x their span (at least 4 d) on each side; the whole
    profile when it is flat."""
    y = np.nan_to_num(np.asarray(ys, dtype=float), nan=0.0)
    sel = y < -d / 4
    if not np.any(sel):
        sel = np.abs(y) > d / 4
    if not np.any(sel):
        return float(xc[0] - d / 2), float(xc[-1] + d / 2)
    a, b = float(xc[sel].min() - d / 2), float(xc[sel].max() + d / 2)
    m = max(margin * (b - a), 4 * d)
    return max(a - m, float(xc[0] - d / 2)), min(b + m, float(xc[-1] + d / 2))


def _length_unit(span_m: float):
    return (1e6, "um") if span_m < 2e-3 else (1e3, "mm")


def crater_figure(path, xc, ys, d: float, x_nodes, summary: dict, yf=None):
    """The final crater: the whole profile at true scale above, and below a zoom on the
    crater with a stated vertical exaggeration (nodes as dots, the profile y_s as the line,
    and the exposed floor yf, dashed, where a lip overhangs it)."""
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 6.2), gridspec_kw={"height_ratios": [1, 2.6]})
    ax0.plot(xc * 1e3, ys * 1e3, "k-", lw=1.0)
    ax0.axhline(0.0, color="0.6", ls="--", lw=0.8)
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.set_xlabel("x (mm)", fontsize=8)
    ax0.set_ylabel("y (mm)", fontsize=8)
    ax0.tick_params(labelsize=7)
    x0, x1 = crater_window(xc, ys, d)
    ax0.axvspan(x0 * 1e3, x1 * 1e3, color="C0", alpha=0.15, lw=0)
    ax0.set_title("whole surface, true scale (shaded: the zoom below)", fontsize=8)
    w = (xc >= x0) & (xc <= x1) & np.isfinite(ys)
    overhang = yf is not None and bool(np.any(w & (yf < ys - 1e-3 * d)))  # a lip overhangs the floor
    low = np.fmin(ys, yf) if overhang else ys
    lo = min(float(np.min(low[w])) if np.any(w) else 0.0, 0.0)
    hi = max(float(np.max(ys[w])) if np.any(w) else 0.0, 0.0)
    pad = max(0.15 * (hi - lo), 1.5 * d)
    lo, hi = lo - pad, hi + pad
    ve = nice_exaggeration(x1 - x0, hi - lo)
    sc, unit = _length_unit(x1 - x0)
    xn = np.asarray(x_nodes)
    inside = (xn[0] >= x0) & (xn[0] <= x1) & (xn[1] >= lo) & (xn[1] <= hi)
    ax1.plot(xn[0][inside] * sc, xn[1][inside] * sc, ".", color="0.55", ms=2.5, label="nodes")
    ax1.plot(xc[w] * sc, ys[w] * sc, "k-", lw=1.3, label="final surface y$_s$")
    if overhang:
        ax1.plot(xc[w] * sc, yf[w] * sc, "--", color="C3", lw=1.1, label="floor under the lip y$_f$")
    ax1.axhline(0.0, color="0.6", ls="--", lw=0.8, label="initial surface")
    ax1.set_xlim(x0 * sc, x1 * sc)
    ax1.set_ylim(lo * sc, hi * sc)
    ax1.set_aspect(ve)
    ax1.set_xlabel(f"x ({unit})")
    ax1.set_ylabel(f"y ({unit})")
    ax1.legend(fontsize=7, loc="lower right")
    k, u = (1e3, "mm") if unit == "mm" else (1e6, "um")
    ax1.set_title(f"crater: depth {summary['crater_depth'] * k:.3g} {u}, length {summary['crater_length'] * k:.3g} {u},"
                  f" area {summary['crater_area'] * k * k:.3g} {u}^2, lip {summary['lip_height'] * k:.3g} {u};"
                  f" vertical exaggeration {ve}x", fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def impact_figures(out, s, frames, hist, prof, summary, gif=True, anim=None):
    """The figures of one impact: crater, trajectory, omega(t), plastic strain, GIF."""
    from pathlib import Path

    from ..geometry.polygon import pose
    from ..model.solid import BODY, body_pose

    out = Path(out)
    xc, ys, yf = prof
    crater_figure(out / "crater_profile.png", xc, ys, s.d, frames[-1].fields["x"], summary, yf=yf)
    # trajectory (paper Fig. 13)
    fig, ax = plt.subplots(figsize=(9, 5))
    ax.plot(xc * 1e3, ys * 1e3, "k-", lw=1.2)
    picks = frames[:: max(1, len(frames) // 10)] + [frames[-1]]
    cmap = plt.get_cmap("viridis")
    for k, (_, t, _, b) in enumerate(picks):
        _outline(ax, pose(s.polygon.vertices, *body_pose(b)), color=cmap(k / max(len(picks) - 1, 1)), lw=1)
        ax.plot(b[BODY.xc] * 1e3, b[BODY.yc] * 1e3, ".", color=cmap(k / max(len(picks) - 1, 1)), ms=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"trajectory ({picks[0].time * 1e6:.0f} to {picks[-1].time * 1e6:.0f} us); dots: centroid")
    fig.tight_layout()
    _save(fig, out / "trajectory.png")
    # angular velocity (paper Fig. 14): positive = backward rotation
    direction = 1.0 if frames[0].body[BODY.vx] >= 0 else -1.0
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(hist["time"] * 1e6, direction * hist["omega"], "-", lw=1.2)
    ax2 = ax.twinx()
    ax2.fill_between(hist["time"] * 1e6, 0, hist["contacts"], color="0.85", step="mid")
    ax2.set_ylabel("contact nodes", color="0.5")
    ax.set_zorder(ax2.get_zorder() + 1)
    ax.patch.set_visible(False)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("t (us)")
    ax.set_ylabel("angular velocity (rad/s), + = backward")
    fig.tight_layout()
    _save(fig, out / "angular_velocity.png")
    # plastic strain snapshot
    _, t, f, b = frames[-1]
    target_field(out / "plastic_strain.png", f["x"], f["eps_p"], "equivalent plastic strain",
                 f"t = {t * 1e6:.1f} us", outline=pose(s.polygon.vertices, *body_pose(b)).T, cmap="inferno", vmin=0)
    if gif:
        impact_gif(out / "impact.gif", s, frames, anim)


def contact_window(s, frames) -> tuple:
    """(x0, x1, y0, y1) [m] of the contact zone: the target nodes the particle touched
    (their initial x), widened by half their span (at least 10 d) on each side; the
    height is half the width, two thirds of it below the initial surface."""
    x0 = np.asarray(frames[0].fields["x"])
    touched = np.asarray(s.state.tcon[0]) >= 0.0
    if np.any(touched):
        a, b = float(x0[0][touched].min()), float(x0[0][touched].max())
    else:
        a = b = float(s.case["impact"]["x_mm"]) * 1e-3
    m = max(0.5 * (b - a), 10 * s.d)
    a, b = a - m, b + m
    return a, b, -(b - a) / 3, (b - a) / 6


def impact_gif(path, s, frames, anim=None, fps=12, n_before=10):
    """The impact, zoomed on the contact zone at true scale: up to n_before of the stored
    frames before the first contact, then the animation's frames over the contact (anim:
    animation.ContactFrames); the stored frames alone without it."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from ..geometry.polygon import pose
    from ..model.solid import body_pose

    seq = []
    if anim is not None and len(anim):
        first = anim.steps[0]
        before = [k for k in range(len(frames)) if frames[k].step < first]
        for k in before[-n_before:]:
            seq.append(("store", k))
        seq += [("anim", k) for k in range(len(anim))]
    else:
        seq = [("store", k) for k in range(len(frames))]
    a, b, lo, hi = contact_window(s, frames)
    sc_, unit = _length_unit(b - a)
    fig, ax = plt.subplots(figsize=(8, 4.6))
    vmax = max(float(frames[-1].fields["eps_p"].max()), 1e-6)
    sc = ax.scatter([], [], c=[], s=2.0, cmap="inferno", vmin=0, vmax=vmax, linewidths=0)
    (line,) = ax.plot([], [], "c-", lw=1.2)
    ax.axhline(0.0, color="0.6", ls="--", lw=0.6)
    title = ax.set_title("")
    ax.set_xlim(a * sc_, b * sc_)
    ax.set_ylim(lo * sc_, hi * sc_)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    fig.colorbar(sc, ax=ax, label="plastic strain", shrink=0.8)
    npt = max(1.0, (s.d / (b - a)) * 6.0 * 72.0)  # a node's spacing in points on the axis
    sc.set_sizes([float(np.clip(npt ** 2, 0.5, 40.0))])
    n_anim = sum(1 for kind, _ in seq if kind == "anim")

    def update(j):
        kind, k = seq[j]
        if kind == "store":
            _, t, f, bst = frames[k]
            x, ep = np.asarray(f["x"]), np.asarray(f["eps_p"])
        else:
            _, t, f, bst = anim[k]
            x, ep = f["x"], f["eps_p"]
        w = (x[0] >= a) & (x[0] <= b) & (x[1] >= lo) & (x[1] <= hi)
        sc.set_offsets(np.c_[x[0][w] * sc_, x[1][w] * sc_])
        sc.set_array(ep[w])
        v = pose(s.polygon.vertices, *body_pose(bst))
        v = np.vstack([v, v[:1]])
        line.set_data(v[:, 0] * sc_, v[:, 1] * sc_)
        title.set_text(f"t = {t * 1e6:.2f} us" + (" (contact frames: %d)" % n_anim if n_anim else ""))
        return sc, line, title

    anim_mpl = FuncAnimation(fig, update, frames=len(seq), blit=False, repeat=False)
    with io.atomic_path(path) as tmp:
        anim_mpl.save(str(tmp), writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
