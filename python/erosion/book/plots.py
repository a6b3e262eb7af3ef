"""Figures of the book's fluid cases: the shock tube against the exact solution, the cavity."""

from __future__ import annotations

import numpy as np

from ..plots.common import _save, plt


def shock_tube(path, st, title: str):
    """rho, v, p, u against x with the exact Riemann solution."""
    from . import riemann

    x = st.x[0]
    xe = np.linspace(-0.6, 0.6, 1201)
    er, ev, ep, ee = riemann.sample(xe, max(st.time, 1e-12), 1.0, 0.0, 1.0, 0.25, 0.0, 0.1795, gamma=1.4)
    fig, axs = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for ax, y, ye, lab in zip(axs.flat, (st.rho, st.v[0], st.p, st.u), (er, ev, ep, ee),
                              ("density", "velocity", "pressure", "internal energy")):
        ax.plot(xe, ye, "k-", lw=1, label="exact")
        ax.plot(x, y, ".", ms=3, label="SPH")
        ax.set_ylabel(lab)
        ax.set_xlim(-0.6, 0.6)
    axs[0, 0].legend()
    for ax in axs[1]:
        ax.set_xlabel("x")
    fig.suptitle(f"{title}: t = {st.time:.3f}")
    fig.tight_layout()
    _save(fig, path)


def cavity(path, st, n_real: int, title: str):
    """Velocity field of the lid-driven cavity."""
    x, v = st.x[:, :n_real], st.v[:, :n_real]
    speed = np.hypot(v[0], v[1])
    fig, ax = plt.subplots(figsize=(6.5, 6))
    q = ax.quiver(x[0] * 1e3, x[1] * 1e3, v[0], v[1], speed, cmap="viridis")
    fig.colorbar(q, ax=ax, label="speed (m/s)")
    ax.plot(st.x[0, n_real:] * 1e3, st.x[1, n_real:] * 1e3, "k.", ms=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{title}: t = {st.time:.4f} s")
    fig.tight_layout()
    _save(fig, path)
