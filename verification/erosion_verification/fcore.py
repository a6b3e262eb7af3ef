"""The boundary to the checks' own compiled routines (``erosion_verification._core``): the
total-Lagrangian SPH step (verification/fortran/sph_tlsph.f90) and the Johnson-Cook material
point of the product core (fortran/material), for the finite-element bar. The extension links the
product's core library, so the material laws are the product's own compiled code. The
conventions are erosion.core's: float64 Fortran-ordered state arrays, a status code and a message
from every routine, raised as :class:`erosion.core.CoreError`."""

from __future__ import annotations

import importlib

import numpy as np

from erosion import core
from erosion.core import check

_EXTENSION = "erosion_verification._core"


def extension():
    """The compiled routines of the checks; the product's core is loaded first, so that libgomp,
    which both extensions share, is loaded with the variables erosion.core.ompenv chose."""
    core.extension()
    return importlib.import_module(_EXTENSION)


def tl_pairs(which: int, pi, pj, dq, g, vol, x, bmat, coef, u=None):
    """The pair sums of a total-Lagrangian SPH body (erosion_verification.tlsph; the core's
    sph_tlsph): pi, pj the pairs (1-based int32, each once), the (2, npairs) and (2, n) arrays in
    Fortran order (f2py copies any other). which 1: the (2, 2, n) gradient sum of the field x; 2: the (2, n)
    forces of bmat (2, 2, n); 3: the (2, n) hourglass penalty on the field u (default x) with
    gradients bmat, at positions x, dq the reference separations, coef the pair coefficients, and
    sum coef delta^2 / 2. Returns (out, f, work)."""
    out, f, work, ierr, msg = extension().api_tl_pairs(int(which), pi, pj, dq, g, vol, x, x if u is None else u, bmat,
                                                 coef)
    check(ierr, msg)
    return out, f, float(work)



def tl_step_forces(pi, pj, ptr, ent, g, vol, dx0, x, v, fmat, fdot, linv, tau, p, q, cstiff, cdamp, damped: bool,
                   work: dict):
    """The fused total-Lagrangian step's first half (the core's sph_tlsph.tl_step_forces;
    erosion_verification.tlsph): the (2, n) internal forces of the stresses (tau (n, 4), p, q) at
    the deformation gradients fmat (2, 2, n), and the (2, n) hourglass control, with the
    stiffness's energy. ptr, ent: the pairs by particle (erosion_verification.tlsph.pairs_by_particle);
    work: tl_step_work's arrays. Returns (fint, fhg, energy)."""
    fint, fhg, energy, ierr, msg = extension().api_tl_step_forces(pi, pj, ptr, ent, g, vol, dx0, x, v, fmat, fdot, linv,
                                                            tau, p, q, cstiff, cdamp, int(bool(damped)),
                                                            *work["forces"])
    check(ierr, msg)
    return fint, fhg, float(energy)


def tl_step_update(pi, pj, ptr, ent, g, vol, v, linv, dt: float, spacing: float, mat, rate_law: int, damage: bool,
                   state: dict, work: dict) -> bool:
    """The fused step's second half (sph_tlsph.tl_step_update): dF/dt, the material update and F
    to the step's end, in place on the arrays of state (fmat, fdot, tau (n, 4), p, q, e, eps_p,
    rate, temp, dmg, failed (int32), w_eta, w_rate, w_temp, rho, c2: float64 and Fortran
    ordered, or the core refuses them); work: tl_step_work's arrays. Returns whether a particle not
    failed is inverted."""
    s = state
    inverted, ierr, msg = extension().api_tl_step_update(pi, pj, ptr, ent, g, vol, v, linv, float(dt), float(spacing), mat,
                                                   int(rate_law), int(bool(damage)), s["fmat"], s["fdot"], s["tau"],
                                                   s["p"], s["q"], s["e"], s["eps_p"], s["rate"], s["temp"], s["dmg"],
                                                   s["failed"], s["w_eta"], s["w_rate"], s["w_temp"], s["rho"],
                                                   s["c2"], *work["update"])
    check(ierr, msg)
    return bool(inverted)


def tl_step_work(n: int, npairs: int) -> dict:
    """The work arrays of the fused step for n particles and npairs pairs, to keep from step to step."""
    z = lambda *shape: np.zeros(shape, order="F")  # noqa: E731
    return {"forces": (z(2, 2, n), z(2, npairs), z(2, npairs), z(npairs)),
            "update": (z(2, 2, n), z(n), z(n), z(n))}




#: the rules of jc_return's flow-stress rate (sph_strength's JC_RATE_GIVEN, JC_RATE_OWN)
JC_RATE_GIVEN, JC_RATE_OWN = 0, 1


def jc_constants(m: dict) -> np.ndarray:
    """The Johnson-Cook constants of jc_return from a material's dict (erosion.model.materials)."""
    return np.array([m[k] for k in ("jc_a", "jc_b", "jc_n", "jc_c", "jc_m", "t_ref", "t_melt", "eps_rate_0")],
                    dtype=float)


def jc_damage_constants(m: dict) -> np.ndarray:
    """The Johnson-Cook damage constants of jc_damage: D1..D5, T_ref, T_melt, the reference rate."""
    return np.array([m[k] for k in ("jc_d1", "jc_d2", "jc_d3", "jc_d4", "jc_d5", "t_ref", "t_melt", "eps_rate_0")],
                    dtype=float)


def jc_return(law: int, jc, g: float, dt: float, eps_p, rate, temp, tau):
    """The product's Johnson-Cook material point (fortran/material/sph_strength.f90, jc_return) at n
    points: the trial deviators tau (4, n) returned at the plastic strains eps_p, the rates `rate`
    (law JC_RATE_GIVEN) or each increment's own over dt (JC_RATE_OWN), the temperatures temp.
    Returns the returned deviators (4, n), the plastic increments and the flow stresses returned to."""
    out, deps, sy, ierr, msg = extension().api_jc_return(int(law), jc, float(g), float(dt), eps_p, rate, temp, tau)
    check(ierr, msg)
    return out, deps, sy


def jc_damage(dc, deps, p, sigma_eq, rate, temp, triax=None):
    """The product's Johnson-Cook damage (fortran/material/sph_damage.f90) at n points: the damage
    increments of the plastic increments deps at the pressures p and von Mises stresses sigma_eq,
    and the failure strains at the triaxialities triax (default -p / sigma_eq, 0 where sigma_eq is
    0), each at the plastic rates and temperatures. Returns (increments, failure strains)."""
    deps, p, sigma_eq, rate, temp = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (deps, p, sigma_eq, rate, temp))
    if triax is None:
        triax = np.where(sigma_eq > 0, -p / np.where(sigma_eq > 0, sigma_eq, 1.0), 0.0)
    dd, eps_f = extension().api_jc_damage(dc, deps, p, sigma_eq, np.atleast_1d(np.asarray(triax, dtype=float)),
                                          rate, temp)
    return dd, eps_f
