"""The Liu & Liu book's two cases, set up exactly as the book's code sets them up.

``shocktube-book`` and ``shearcavity-book`` reproduce the book's code with its
defects that change the output (ideal-gas sound speed without gamma; XSPH
added to the stored velocity) and with its single-precision literals (dt, h,
gamma, 1.e-3, ...: rounded to float32 as the F77 code does). ``shocktube`` and
``shearcavity`` are the same cases in double precision with those defects
corrected. The settings are listed in docs/cases.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fluid import FluidConfig, FluidState


def _f32(value, book: bool):
    """A literal as the book's F77 code holds it (a single-precision constant)."""
    return float(np.float32(value)) if book else float(value)


@dataclass
class BookCase:
    name: str
    config: FluidConfig
    state: FluidState
    dt: float
    default_steps: int
    n_real: int
    vp_save_step: int = 0    # the book writes the virtual particles every 500 steps (cavity)


def shock_tube(book: bool = True, n_scale: int = 1) -> BookCase:
    """1D Sod-like shock tube of the book (input.f, shock_tube): 400 particles.

    n_scale > 1 refines it (n_scale * 400 particles, h and dt scaled with the spacing)
    for cost studies.
    """
    f = lambda v: _f32(v, book)  # noqa: E731
    n_left, n_right = 320 * n_scale, 80 * n_scale
    n = n_left + n_right
    space_x = f(np.float32(0.6) / np.float32(80.0)) if book else 0.6 / 80.0
    space_x /= n_scale
    x = np.zeros((1, n), order="F")
    i = np.arange(n_left)
    x[0, :n_left] = f(-0.6) + space_x / 4.0 * i
    x[0, n_left:] = space_x * np.arange(1, n_right + 1)
    left = x[0] <= 1.0e-8
    rho = np.where(left, 1.0, 0.25)
    p = np.where(left, 1.0, f(0.1795))
    u = np.where(left, 2.5, f(1.795))
    mass = np.full(n, f(np.float32(0.75) / np.float32(400.0)) if book else 0.75 / 400.0) / n_scale
    h = np.full(n, f(0.015) / n_scale)
    cfg = FluidConfig(dim=1, skf=1, pa_sph=2, nnps=1 if book else 2, sle=0,
                      summation_density=True, nor_density=False, average_velocity=False,
                      visc=False, visc_artificial=True, heat_artificial=False, wall_force=False,
                      virtual_part=False, book_sound_speed=book, book_xsph=book,
                      alpha=1.0, beta=1.0, etq=f(0.1), xsph_eps=f(0.3), gamma=f(1.4))
    st = FluidState(x=x, v=np.zeros((1, n), order="F"), mass=mass, rho=rho, p=p, u=u, h=h,
                    itype=np.ones(n, dtype=np.intc))
    return BookCase("shocktube-book" if book else "shocktube", cfg, st, f(0.005) / n_scale,
                    40 * n_scale, n)


def shear_cavity(book: bool = True) -> BookCase:
    """2D lid-driven cavity of the book (input.f shear_cavity + virt_part.f), Re = 1."""
    f = lambda v: _f32(v, book)  # noqa: E731
    mp = 40
    xl = f(1.0e-3)
    dx = xl / mp
    n_real = mp * mp
    ii, jj = np.meshgrid(np.arange(mp), np.arange(mp), indexing="ij")
    xr = np.stack([(ii.ravel()) * dx + dx / 2.0, (jj.ravel()) * dx + dx / 2.0])
    # Monaghan-type virtual particles at dx/2 along the four walls (virt_part.f).
    k = np.arange(2 * mp + 1)
    top = np.stack([k * dx / 2.0, np.full(k.size, xl)])
    bottom = np.stack([k * dx / 2.0, np.zeros(k.size)])
    k = np.arange(1, 2 * mp)
    left = np.stack([np.zeros(k.size), k * dx / 2.0])
    right = np.stack([np.full(k.size, xl), k * dx / 2.0])
    xv = np.concatenate([top, bottom, left, right], axis=1)
    n_virt = xv.shape[1]
    x = np.asfortranarray(np.concatenate([xr, xv], axis=1))
    n = n_real + n_virt
    v = np.zeros((2, n), order="F")
    v[0, n_real:n_real + 2 * mp + 1] = f(1.0e-3)
    rho = np.full(n, 1000.0)
    mass = np.full(n, dx * dx * 1000.0)
    u = np.full(n, f(357.1))
    itype = np.concatenate([np.full(n_real, 2), np.full(n_virt, -2)]).astype(np.intc)
    cfg = FluidConfig(dim=2, skf=1, pa_sph=2, nnps=1 if book else 2, sle=0,
                      summation_density=True, nor_density=True, average_velocity=True,
                      visc=True, visc_artificial=False, heat_artificial=False, wall_force=True,
                      virtual_part=True, book_sound_speed=book, book_xsph=book,
                      xsph_eps=f(0.3), c_water=f(0.01), eta_water=f(1.0e-3),
                      wall_r0=f(1.25e-5), wall_d=f(1.0e-2), virt_rho=1000.0)
    st = FluidState(x=x, v=v, mass=mass, rho=rho, p=np.zeros(n), u=u, h=np.full(n, dx), itype=itype)
    return BookCase("shearcavity-book" if book else "shearcavity", cfg, st, f(5.0e-5), 3000, n_real,
                    vp_save_step=500)


CASES = {
    "shocktube-book": lambda: shock_tube(book=True),
    "shocktube": lambda: shock_tube(book=False),
    "shearcavity-book": lambda: shear_cavity(book=True),
    "shearcavity": lambda: shear_cavity(book=False),
}
