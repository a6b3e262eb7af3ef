"""A study's ensemble figure: each case's mean with its 95 % interval over its
realisations, and the probability of the backward sense of rotation with its Wilson
interval, against the swept key."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import _save  # noqa: E402

PANELS = (("erosion_ratio", "erosion ratio (displaced)", 1.0), ("energy_loss", "energy loss", 1.0),
          ("rebound_omega", "rebound omega (rad/s, > 0 backward)", 1.0),
          ("crater_depth", "crater depth (um)", 1e6), ("p_backward", "P(backward rotation)", 1.0))


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def ensemble_figure(out, rows: list) -> Path | None:
    """OUT/ensemble.png from the rows of ensemble.csv (None when there is nothing to draw)."""
    out = Path(out)
    if not rows:
        return None
    xkey = next((k for k in ("orientation_deg", "angle_deg", "speed")
                 if len({r.get(k) for r in rows}) > 1), "case_id")
    fig, axs = plt.subplots(1, len(PANELS), figsize=(3.3 * len(PANELS), 3.4), layout="constrained")
    groups = sorted({(str(r.get("particle", "")), str(r.get("model", "sph"))) for r in rows})
    for i, g in enumerate(groups):
        rs = sorted((r for r in rows if (str(r.get("particle", "")), str(r.get("model", "sph"))) == g),
                    key=lambda r: _num(r.get(xkey)))
        x = np.array([_num(r.get(xkey)) for r in rs])
        for ax, (q, label, scale) in zip(axs, PANELS):
            mean_key = q if q.startswith("p_") else f"{q}_mean"
            y = np.array([_num(r.get(mean_key)) for r in rs]) * scale
            lo = np.array([_num(r.get(f"{q}_ci_low")) for r in rs]) * scale
            hi = np.array([_num(r.get(f"{q}_ci_high")) for r in rs]) * scale
            err = np.vstack([np.where(np.isfinite(lo), y - lo, 0), np.where(np.isfinite(hi), hi - y, 0)])
            ax.errorbar(x, y, yerr=err, fmt="o-", ms=3, capsize=2, color=f"C{i}", label=" ".join(g))
            ax.set_title(label, fontsize=9)
            ax.set_xlabel(xkey)
    axs[0].legend(fontsize=7)
    n = min(int(_num(r.get("n", 0))) for r in rows)
    fig.suptitle(f"means over at least {n} realisations per case, 95 % intervals", fontsize=10)
    path = out / "ensemble.png"
    _save(fig, path)
    plt.close(fig)
    return path
