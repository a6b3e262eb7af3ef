"""Figures of the solid verification cases: the elastic wave, the rings, the flat punch."""

from __future__ import annotations

import numpy as np

from ..plots.common import _save, plt, target_field  # noqa: F401  (cases.py draws the punch with it)


def elastic_wave(path, run, length: float, plateau: float, c_l: float):
    """sigma_xx and v along the column at several times, with the exact fronts."""
    fig, axs = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    cmap = plt.get_cmap("viridis")
    frames = run.frames[1::2]
    for k, (step, t, f, _) in enumerate(frames):
        col = cmap(k / max(len(frames) - 1, 1))
        xs = (f["x"][0] - length / 2) * 1e3
        axs[0].plot(xs, (-f["p"] + f["stress"][:, 0]) / 1e6, color=col, lw=1, label=f"t = {t * 1e6:.1f} us")
        axs[1].plot(xs, f["v"][0], color=col, lw=1)
        for s in (-1, 1):
            axs[0].axvline(s * c_l * t * 1e3, color=col, ls=":", lw=0.8)
    axs[0].axhline(plateau / 1e6, color="k", ls="--", lw=0.8, label="-rho0 c_L dv/2")
    axs[0].set_ylabel("sigma_xx (MPa)")
    axs[1].set_ylabel("v (m/s)")
    axs[1].set_xlabel("x from the middle (mm)")
    axs[0].legend(fontsize=7, ncol=2)
    fig.suptitle("Elastic wave in uniaxial strain (copper); dotted: exact fronts at c_L")
    fig.tight_layout()
    _save(fig, path)


def rings(path, run):
    """The colliding rings before, during and after, coloured by von Mises stress."""
    picks = [run.frames[0], run.frames[len(run.frames) // 2], run.frames[-1]]
    fig, axs = plt.subplots(1, 3, figsize=(13, 4.4))
    vmax = max(np.percentile(f["von_mises"], 99) for _, _, f, _ in picks) or 1.0
    for ax, (step, t, f, _) in zip(axs, picks):
        sc = ax.scatter(f["x"][0], f["x"][1], c=f["von_mises"], s=1.5, cmap="magma", vmin=0, vmax=vmax)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t * 1e6:.0f} us")
        ax.set_xlim(-0.1, 0.1)
        ax.set_ylim(-0.065, 0.065)
    fig.colorbar(sc, ax=axs, label="von Mises stress", shrink=0.8)
    _save(fig, path)


def punch_pressure(path, pen_ratio, p_ratio):
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ax.plot(pen_ratio, p_ratio, "-", lw=1)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="(2 + pi) k")
    ax.set_xlabel("penetration / punch width")
    ax.set_ylabel("mean contact pressure / (2 + pi) k")
    ax.set_ylim(0, 1.6)
    ax.legend()
    fig.tight_layout()
    _save(fig, path)
