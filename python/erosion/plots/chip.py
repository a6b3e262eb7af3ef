"""The chip figure: the final state zoomed on the crater, nodes coloured by damage."""

from __future__ import annotations

import numpy as np

from .impact import _outline
from .common import _save, plt


def chip_figure(path, s, frames, summary, body=None, title: str = ""):
    """Final frame around the crater and the chips: damage D (failed nodes D = 1 ringed), the particle.

    body: the target-body mask (erosion.analysis.removal); removed nodes are drawn larger.
    The view spans the touched nodes' initial x range plus 1 mm, and up to the
    removed nodes that are within 3 mm of the surface.
    """
    from ..geometry.polygon import pose
    from ..analysis.removal import V_AWAY, target_body
    from ..model.solid import body_pose

    _, t, f, b = frames[-1]
    outline = pose(s.polygon.vertices, *body_pose(b))
    if body is None:
        body = target_body(np.asarray(f["x"]), np.asarray(f["v"]), np.asarray(f["itype"]), f.get("damage"), s.node_spacing,
                           V_AWAY * s.case["impact"]["speed"])
    x = np.asarray(f["x"]) * 1e3
    dmg = np.asarray(f.get("damage", np.zeros(x.shape[1])))
    x0 = np.asarray(frames[0].fields["x"]) * 1e3
    hit = s.state.tcon[0] >= 0
    xs = x0[0][hit] if np.any(hit) else x0[0]
    x_lo, x_hi = xs.min() - 1.0, xs.max() + 1.0
    removed = ~body
    near = removed & (x[1] < 3.0) & (x[0] > x_lo - 2.0) & (x[0] < x_hi + 2.0)
    if np.any(near):
        x_lo, x_hi = min(x_lo, x[0][near].min() - 0.2), max(x_hi, x[0][near].max() + 0.2)
    y_hi = max(0.6, float(x[1][near].max()) + 0.2) if np.any(near) else 0.6
    y_lo = -max(0.8, 3.0 * summary.get("crater_depth", 0.0) * 1e3)
    view = (x[0] >= x_lo) & (x[0] <= x_hi) & (x[1] >= y_lo) & (x[1] <= y_hi)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.6), gridspec_kw={"width_ratios": [2.2, 1]})
    ms = 6.0 * (s.d * 1e3 / 0.1) ** 2 * (10.0 / max(x_hi - x_lo, 1.0)) ** 2
    kept = view & ~removed
    sc = ax.scatter(x[0][kept], x[1][kept], c=dmg[kept], s=ms, cmap="inferno_r", vmin=0.0, vmax=1.0,
                    linewidths=0)
    rv = view & removed
    ax.scatter(x[0][rv], x[1][rv], c=dmg[rv], s=3 * ms, cmap="inferno_r", vmin=0.0, vmax=1.0,
               edgecolors="tab:blue", linewidths=0.8, label="off the body")
    _outline(ax, outline, color="0.4", lw=1)
    fig.colorbar(sc, ax=ax, label="damage D (1: failed)")
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    mass = summary.get("removed_mass", 0.0) * 1e6
    ax.set_title(title or f"crater at t = {t * 1e6:.1f} us: {summary.get('failed_nodes', 0)} failed nodes")
    if np.any(removed):
        ax.legend(loc="upper right", fontsize=8)
    # where the removed material went: the whole scene
    ax2.scatter(x[0][~removed], x[1][~removed], s=0.3, c="0.75", linewidths=0)
    ax2.scatter(x[0][removed], x[1][removed], c=dmg[removed], s=8, cmap="inferno_r", vmin=0.0, vmax=1.0,
                edgecolors="tab:blue", linewidths=0.5)
    _outline(ax2, outline, color="0.4", lw=1)
    ax2.set_aspect("equal")
    top = max(float(x[1][removed].max()) if np.any(removed) else 0.0, float(outline[:, 1].max() * 1e3))
    ax2.set_ylim(-0.25 * (top + 2.0), top + 1.0)
    ax2.set_xlabel("x (mm)")
    sep = summary.get("numerical_separation_mass", 0.0) * 1e6
    ax2.set_title(f"off the body (blue rims): removed {mass:.2f} mg, numerical separation {sep:.2f} mg",
                  fontsize=10)
    fig.tight_layout()
    _save(fig, path)
