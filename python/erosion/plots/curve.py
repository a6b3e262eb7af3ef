"""The erosion curve's figure: the erosion ratio against the impact angle with its 95 %
bands (SPH and rigid-plastic on the same axes), and each curve over its own maximum beside
Finnie's (1960) cutting model in its own normalisation."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import _save  # noqa: E402


def finnie(alpha_deg, k: float = 2.0) -> np.ndarray:
    """Finnie's (1960) volume cut by one particle over m V^2 / (p psi K), against the
    impact angle: sin 2a - (6/K) sin^2 a for tan a <= K/6, else K cos^2 a / 6."""
    a = np.radians(np.asarray(alpha_deg, dtype=float))
    low = np.sin(2 * a) - 6.0 / k * np.sin(a) ** 2
    high = k * np.cos(a) ** 2 / 6.0
    return np.where(np.tan(a) <= k / 6.0, low, high)


def _finite(v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def curve_figure(path, rows: list, summary: dict | None = None) -> None:
    """curve.png: (left) E against the angle with its 95 % bands, displaced and, where
    the runs have a failure model, removed; (right) E / E_max with Finnie's Q / Q_max."""
    fig, (ax, axn) = plt.subplots(1, 2, figsize=(11.5, 4.2), layout="constrained")
    styles = {"sph": ("C0", "o"), "rigid-plastic": ("C3", "s")}
    groups = sorted({(r["particle"], r["model"]) for r in rows})
    for i, (p, m) in enumerate(groups):
        rs = sorted((r for r in rows if r["particle"] == p and r["model"] == m), key=lambda r: r["angle_deg"])
        a = np.array([r["angle_deg"] for r in rs], dtype=float)
        color, marker = styles.get(m, (f"C{i}", "o"))
        if len(groups) > len(styles):
            color = f"C{i}"
        for q, ls in (("erosion_ratio", "-"), ("erosion_ratio_removed", "--")):
            y = np.array([_finite(r.get(f"{q}_mean")) for r in rs])
            if not np.isfinite(y).any():
                continue
            lo = np.array([_finite(r.get(f"{q}_ci_low")) for r in rs])
            hi = np.array([_finite(r.get(f"{q}_ci_high")) for r in rs])
            what = "displaced" if q == "erosion_ratio" else "removed"
            n = int(min(r["n"] for r in rs))
            ax.plot(a, y, ls, color=color, marker=marker, ms=4, label=f"{p}, {m}, {what} (n >= {n})")
            ok = np.isfinite(lo) & np.isfinite(hi)
            if ok.any():
                ax.fill_between(a[ok], lo[ok], hi[ok], color=color, alpha=0.18 if ls == "-" else 0.1, lw=0)
            top = np.nanmax(y)
            if top > 0:
                axn.plot(a, y / top, ls, color=color, marker=marker, ms=4, label=f"{p}, {m}, {what}")
    aa = np.linspace(0.5, 90, 400)
    f = finnie(aa)
    axn.plot(aa, f / f.max(), "k:", lw=1.5, label="Finnie (1960), K = 2: Q / Q_max")
    ax.set_xlabel("impact angle (deg)")
    ax.set_ylabel("erosion ratio E (target mass / erodent mass)")
    ax.set_xlim(0, 92)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7.5, loc="best")
    ax.set_title("mean over orientations, 95 % interval")
    axn.set_xlabel("impact angle (deg)")
    axn.set_ylabel("E / E_max (each curve over its own maximum)")
    axn.set_xlim(0, 92)
    axn.set_ylim(0, 1.3)
    axn.legend(fontsize=7.5, loc="upper right")
    axn.set_title("shape against Finnie's cutting model (not fitted)")
    if summary:
        fig.suptitle(f"erosion curve of case {summary.get('case', '')}: {summary.get('orientations', '')} "
                     f"orientations per angle, seed {summary.get('seed', '')}", fontsize=10)
    _save(fig, path)
    plt.close(fig)
