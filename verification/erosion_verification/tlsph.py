"""A third discretisation of the notched bar: total-Lagrangian SPH.

The SPH core is updated-Lagrangian: its kernel is evaluated between the
particles' current positions. Under tension that form is unstable (the tensile
instability that the artificial stress holds back), and docs/damage.md shows
that the artificial stress the bar needs holds its neck back by about 40 % at
every spacing. A total-Lagrangian SPH evaluates the kernel once, between the
particles' reference positions, and keeps each particle's neighbours for the
whole run; it has no tensile instability (Bonet & Kulasegaram, Int. J. Numer.
Meth. Eng. 52 (2001) 1203-1220; Belytschko, Guo, Liu & Xiao, IJNME 48 (2000)
1359-1400). Its own weakness is zero-energy (hourglass) modes of the particle
pattern, which this module controls by a pair penalty in the manner of
Ganzenmueller (Comput. Methods Appl. Mech. Eng. 286 (2015) 87-106,
arXiv:1410.7221). This module is written for the comparison with the
finite elements of erosion_verification.febar, on the SPH bar's own particles
(the lattice with the notches cut out in steps) or on that lattice mapped onto
the bar as the finite elements' mesh is (notch = "mapped": smooth notches),
with the same material law (febar.MaterialPoints: the core's Jaumann rate,
the product's compiled Johnson-Cook return and damage, Taylor-Quinney
heating, Mie-Grueneisen pressure):

* reference positions X and volumes V = d^2 (with smooth notches, the row's
  width over its particles, times d), the cubic-spline kernel of
  smoothing length h = h_factor d between reference positions, g_ij the
  gradient of W(|X_j - X_i|) with respect to X_j, and each particle's
  correction L_i = sum_j V_j (X_j - X_i) (x) g_ij, so that the deformation
  gradient F_i = [sum_j V_j (x_j - x_i) (x) g_ij] L_i^-1 is exact for every
  affine motion, at the free surfaces too;
* the forces from the first Piola-Kirchhoff stress P = J sigma F^-T:
  f_i = sum_j V_i V_j (P_i L_i^-T + P_j L_j^-T) g_ij, the negative gradient
  of sum_i V_i psi(F_i) for a stored energy psi, so momentum is kept pair by
  pair and the free surfaces carry no traction without any boundary term;
* the velocity gradient Fdot F^-1 at the half step drives the material law,
  the density is rho0 / det F;
* the hourglass control: for each pair the part of x_j - x_i that the two
  particles' F do not predict, delta = [(F_i + F_j)(X_j - X_i) / 2 -
  (x_j - x_i)] . e_ij (e_ij the pair's current direction), is pulled back by
  the pair force alpha E V_i V_j W(|X_j - X_i|) / |X_j - X_i|^2 delta e_ij
  (E the Young's modulus). It is zero for every affine motion, so it acts only
  on the deformation that the particles' F do not describe (the error vector
  of Ganzenmueller's scheme). alpha = 0.01 by default: with alpha near 1 the
  penalty holds the plastic neck back as the artificial stress does, with 0
  the strain gathers at particle scale (docs/damage.md, measured). With
  beta > 0 the same part's rate is damped too, by the pair viscosity
  beta rho0 c_l |X_j - X_i| (off by default);
* the time step: cfl d / (c_l sqrt(1 + alpha)) with c_l the largest
  longitudinal sound speed; central differences (the velocity at half steps)
  as in the finite elements;
* the bulk viscosity of the finite elements in compression only, with the
  particle's length d sqrt(det F); no artificial stress, density diffusion or
  XSPH.

A failed particle (D = 1) keeps no deviatoric stress and no tension, as in the
core and the finite elements. But its intact neighbours on the two sides of it
are paired with each other directly (up to 2 h apart), and through it, so a
crack would not open if the pairs were kept (crack = "keep"). By default
(crack = "cut") a crack opens by a visibility rule on the reference
configuration, the rule of meshless methods for cracks (Belytschko, Lu & Gu,
IJNME 37 (1994) 229-256; here the crack is the failed particles' cells, not a
line):

* each particle owns its reference cell, the rectangle of its row's spacing
  across and d along the bar centred on it (the cells tile the bar);
* when a particle fails, every pair whose reference segment meets its closed
  cell is cut: its own pairs, and the pairs of others that pass through it,
  so that a row of failed cells, even one whose cells touch only at their
  corners, leaves no pair across it;
* the failed particle is then cut loose: a free mass with no pairs, keeping
  its mass, momentum and internal energy (so it also carries no compression:
  this module pulls bars, it does not close cracks);
* each particle that lost a pair re-forms its correction L_i from the pairs
  left, so that a crack's faces are free surfaces as the bar's edges are, and
  its velocity gradient is again exact for affine motions. Its F and its
  stress are kept and go on from there: F re-formed from the pairs left, on
  one side of a neck strained 1.3, jumped the particle's volume by up to 13 %
  (measured, 0.1 mm), and the Mie-Grueneisen pressure with it, which put 180
  J/m of kinetic energy into the bar from nowhere;
* a particle left with the smaller singular value of L_i below DETACH (0.2),
  and below every particle's of the uncut bar, is too poorly supported for
  its correction and is cut loose too, with its pairs. (At h = 1.5 d a corner
  of the bar has 0.236, a particle on an edge 0.507 and one inside 1.007. The
  forces scale with L_i^-1, so the time step that holds the bar does not hold
  a particle much less well supported than its corners: a particle left at
  0.096 by a crack, det L_i = 0.053, doubled its velocity's swing each step
  until it failed at 600 m/s, measured at 0.05 mm.)

``python -m erosion_verification.tlsph D_MM [JSON of run_tl_bar's keywords [PNG]]``: the report as
JSON, and with PNG the end state drawn there (figure).

The parts: erosion_verification.tlbody (the kernel, the pairs and their cuts, TLBody, the fused
step's arrays) and .tlreport (the neck, section and failure reports, the figure); this module
runs the bar. Every name of the parts is importable from here too.
"""

from __future__ import annotations

import sys
import time as _time

import numpy as np

from erosion import core
from erosion.model import materials, solid
from . import febar, fcore, tensile
from .tlbody import (TLBody, _cut, _fortran22, _fused_args, _inv, crossing_pairs, cubic_spline,  # noqa: F401
                     lattice_pairs, pairs_by_particle)
from .tlreport import _failure_report, _neck, _row_width_strains, _rows_report, figure

NOTCH_RADIUS = 2.5e-4
WIDTH, LENGTH = 1.0e-3, 3.0e-3
ALPHA = 0.01  # the hourglass stiffness, a fraction of the Young's modulus (docs/damage.md, measured)
DETACH = 0.2  # L's smaller singular value below this: the particle is cut loose (docs/damage.md: a bar's
# corner has 0.236, an edge particle 0.507, one inside 1.007; a particle left at 0.096 by a crack went unstable)


def mapped_bar(d: float, grip_rows: int, speed: float, notch_radius: float = NOTCH_RADIUS):
    """The notched bar's particles mapped as the finite elements' nodes are (febar.notched_mesh):
    the lattice of the plain bar (W / d columns, L / d + 2 grip_rows rows), each row's particles
    spread evenly across the bar's width at its height, so that the notches' flanks are smooth.
    Returns X, the volumes, rows, columns, itype (0 the bottom grip, -1 the top grip, 1 the gauge),
    the initial velocity (the ramp of a uniform stretch) and the number of rows."""
    nx = int(round(WIDTH / d))
    ny = int(round(LENGTH / d)) + 2 * grip_rows
    col, row = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    y = (row + 0.5) * d
    ym = 0.5 * ny * d
    half = 0.5 * WIDTH - np.sqrt(np.maximum(notch_radius**2 - (y - ym) ** 2, 0.0))
    X = np.stack([((col + 0.5) / nx * 2.0 - 1.0) * half, y])
    vol = 2.0 * half / nx * d
    itype = np.where(row < grip_rows, 0, np.where(row >= ny - grip_rows, -1, 1))
    v = np.zeros((2, col.size))
    v[1] = np.clip((y - grip_rows * d) / ((ny - 2 * grip_rows) * d), 0.0, 1.0) * speed
    return X, vol, row, col, itype, v, ny


def piola(F: np.ndarray, mp: febar.MaterialPoints) -> np.ndarray:
    """P = J sigma F^-T (in plane), sigma the deviator less the pressure and bulk viscosity."""
    finv, det = _inv(F)
    sig = np.empty_like(F)
    sig[:, 0, 0] = mp.tau[0] - mp.p - mp.q
    sig[:, 1, 1] = mp.tau[1] - mp.p - mp.q
    sig[:, 0, 1] = sig[:, 1, 0] = mp.tau[2]
    return det[:, None, None] * sig @ np.transpose(finv, (0, 2, 1))


def run_tl_bar(d: float = 5.0e-5, max_time: float = 1.0e-5, h_factor: float = 1.5, alpha: float = ALPHA,
               beta: float = 0.0, cfl: float = 0.3, speed: float = 20.0, notch_radius: float = NOTCH_RADIUS,
               grip_rows: int = 3, material: str = "ofhc-copper", damage: bool = True, rate_law: str = "plastic",
               until: str = "first", probe_times: tuple = (), bins: int = 10, fields: bool = False,
               backend: str = "fused", notch: str = "lattice", warm_k: float = 0.0,
               warm_width: float | None = None, crack: str = "cut", record_every: int = 0,
               threads: int | None = None, progress: float = 0.0, detach: float = DETACH,
               cell_reach: float = 1.0) -> dict:
    """The notched bar by total-Lagrangian SPH, on the SPH bar's particles (notch = "lattice":
    tensile.bar_state, the notches cut out of the lattice in steps) or on the lattice mapped onto
    the bar as the finite elements' mesh is ("mapped": mapped_bar, smooth notches), to max_time, or
    to its first failed particle (until = "first"), to its fracture (until = "fracture": no chain of
    pairs joins the two grips any more), or on to max_time ("time").
    crack = "cut": a failed particle is cut loose, and with it every pair whose reference segment
    meets its reference cell (crossing_pairs), so that a crack opens across the failed material; the
    particles that lose pairs re-form their kernel correction from the pairs left (their F and stress
    go on as they were), and one left less well supported than DETACH and than every particle of the uncut bar (L's smaller
    singular value) is cut loose too. "keep": the pairs are kept (no crack opens). detach (default
    DETACH) and cell_reach (the failed cells' half widths, a fraction of the cells', default 1: the
    cells tile the bar) are the crack rule's two parameters, for trials of its effect (docs/damage.md).
    record_every > 0: "history", every that many steps, of (time, grip force, failed particles,
    particles cut loose, the middle section's strain). Every section's width is read from its
    attached particles where they are and its loose ones where they were cut loose: after that a
    loose particle is debris, and its drift is not the section's (at 0.05 mm it would add 0.24 to
    the plain bar's section strain at the separation).
    Returns "neck", the plastic strain across the notch's section at the end (the readings of
    erosion_verification.neck), "probes", the same at each of probe_times (s) that the run reaches
    (the steps end on them), "first_failure" (if any: its time, the section through the failed
    particle's material row, its strain from the width, the history averages of the triaxiality,
    rate and temperature there, eps_f and the ratio), "energy" (the grips' work against the
    kinetic and internal energy and the hourglass penalty's work) and, with fields, the end
    state. warm_k: the particles in a band warm_width (default 0.2 mm) wide at mid length start that
    many kelvin warmer (the SPH bar's seed of a neck, for the bar without notches, notch_radius =
    0); warm_width without warm_k is an error. backend: "fused" (the default: each step is two
    calls of the core, sph_tlsph's tl_step_forces and tl_step_update), "fortran" (the core's pair
    sums, the material law febar.MaterialPoints: numpy around the product's Johnson-Cook point) or "numpy"; all three are the same
    scheme and law, and agree to round-off (tests/verification/test_tlsph.py). threads: the core's
    threads for this run (default: as they are; the fused step gives the same result on any number).
    progress > 0: a line on stderr every that many seconds (the time, step, grip force and its
    peak, failed and loose particles)."""
    kw = dict(locals())  # the arguments
    threads = kw.pop("threads")
    if threads is None:
        return _run_tl_bar(**kw)
    before = core.threads()
    core.set_threads(threads)
    try:
        return _run_tl_bar(**kw)
    finally:
        core.set_threads(before)


def _run_tl_bar(d, max_time, h_factor, alpha, beta, cfl, speed, notch_radius, grip_rows, material, damage, rate_law,
                until, probe_times, bins, fields, backend, notch, warm_k, warm_width, crack, record_every,
                progress, detach, cell_reach) -> dict:
    if until not in ("first", "time", "fracture"):
        raise ValueError(f"until {until!r}: 'first', 'fracture' or 'time'")
    if backend not in ("fused", "fortran", "numpy"):
        raise ValueError(f"backend {backend!r}: 'fused' (the whole step in the core), 'fortran' (the core's pair "
                         "sums, the material in numpy) or 'numpy'")
    if crack not in ("cut", "keep"):
        raise ValueError(f"crack {crack!r}: 'cut' (pairs cut across failed particles) or 'keep'")
    if until == "fracture" and crack != "cut":
        raise ValueError("until 'fracture' needs crack 'cut': with the pairs kept the bar cannot break")
    if crack != "cut" and (detach != DETACH or cell_reach != 1.0):
        raise ValueError(f"detach and cell_reach are the crack rule's, and crack {crack!r} cuts nothing: "
                         "give them only with crack 'cut'")
    if not 0.0 < detach < 1.0 or not 0.0 < cell_reach <= 1.0:
        raise ValueError(f"detach {detach}: in (0, 1) (a particle cut loose has 0, one inside 1); "
                         f"cell_reach {cell_reach}: in (0, 1] (1: the failed cells tile the bar)")
    if not progress >= 0:
        raise ValueError(f"progress {progress}: the seconds between progress lines, >= 0 (0: none)")
    if alpha < 0 or beta < 0 or h_factor <= 0.5 or cfl <= 0:
        raise ValueError(f"alpha {alpha} >= 0, beta {beta} >= 0, h_factor {h_factor} > 0.5 and cfl {cfl} > 0 "
                         "are needed")
    if warm_width is not None and warm_k == 0:
        raise ValueError("warm_width without warm_k: the band would not be warmed (give warm_k > 0)")
    warm_width = 0.2e-3 if warm_width is None else warm_width
    if warm_k < 0 or warm_width < 0:
        raise ValueError(f"warm_k {warm_k} and warm_width {warm_width} must be >= 0")
    m = {k: float(v) for k, v in materials.target(material).items() if isinstance(v, (int, float))}
    g = grip_rows
    if notch == "lattice":
        cfg = solid.SolidConfig.from_material(material)
        st, _, row, col, _, ny = tensile.bar_state(cfg, WIDTH, LENGTH, d, grip_rows, 0, speed, 0, 0.0, h_factor,
                                                   True, notch_radius)
        X, vol, itype, v = st.x.copy(), np.full(st.n, d * d), st.itype, st.v.copy()
        pi, pj = lattice_pairs(col, row, 2.0 * h_factor)
    elif notch == "mapped":
        X, vol, row, col, itype, v, ny = mapped_bar(d, grip_rows, speed, notch_radius)
        squeeze = float(vol.min()) / (d * d)  # the narrowest row's spacing, a fraction of d
        pi, pj = lattice_pairs(col, row, 2.0 * h_factor, X, 2.0 * h_factor * d,
                               int(np.ceil(2.0 * h_factor / squeeze)))
    else:
        raise ValueError(f"notch {notch!r}: 'lattice' (the SPH bar's particles) or 'mapped'")
    n = X.shape[1]
    mass = m["rho0"] * vol
    fused = backend == "fused"
    pair_backend = "fortran" if fused else backend  # TLBody's: the pair sums' backend
    body = TLBody(X, vol, pi, pj, h_factor * d, pair_backend)
    half = cell_reach * np.stack([0.5 * vol / d, np.full(n, 0.5 * d)])  # the failed cells' half widths
    detach = min(detach, float(body.smin.min()) * (1.0 - 1e-9))  # never below the uncut bar's worst
    alive, loose = np.ones(pi.size, dtype=bool), np.zeros(n, dtype=bool)
    x_cut = np.zeros((2, n))  # where each particle was when it was cut loose

    def seen():
        """The positions the sections are read from: a loose particle's where it was cut loose (after
        that it is debris, and its drift is not the section's)."""
        return np.where(loose, x_cut, x)
    peak = 0.0
    fixed, driven = itype == 0, itype == -1
    gauge = (row >= g) & (row < ny - g)
    x = X.copy()
    mp = febar.MaterialPoints(m, n, rate_law, damage)
    mp.temp[gauge & (np.abs(X[1] - 0.5 * (X[1].min() + X[1].max())) < 0.5 * warm_width)] += warm_k
    E = 2.0 * m["shear_modulus"] * (1.0 + _poisson(m))
    stiff = alpha * E
    damp = beta * m["rho0"] * float(np.sqrt(m["c0"] ** 2 + 4.0 * m["shear_modulus"] / (3.0 * m["rho0"])))
    t, step, work, hg_work, hg_energy = 0.0, 0, 0.0, 0.0, 0.0
    kinetic0 = 0.5 * float((mass * (v**2).sum(axis=0)).sum())
    rho = np.full(n, m["rho0"])
    _, c2 = febar._pressure(m, rho, mp.e)
    F = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()
    fdot = body.gradient_sum(v) @ body.linv
    if fused:  # the state in the core's layout, updated in place; F and fdot are views of it
        x, v = np.asfortranarray(x), np.asfortranarray(v)
        fs = {"fmat": np.asfortranarray(F.transpose(1, 2, 0)), "fdot": np.asfortranarray(fdot.transpose(1, 2, 0)),
              "tau": mp.tau.T, "p": mp.p, "q": mp.q, "e": mp.e, "eps_p": mp.eps_p, "rate": mp.rate,
              "temp": mp.temp, "dmg": mp.dmg, "failed": mp.failed.astype(np.int32), "w_eta": mp.w_eta,
              "w_rate": mp.w_rate, "w_temp": mp.w_temp, "rho": rho, "c2": np.ascontiguousarray(c2)}
        F, fdot, c2 = fs["fmat"].transpose(2, 0, 1), fs["fdot"].transpose(2, 0, 1), fs["c2"]
        fa = _fused_args(body, stiff, damp)
        mat = np.array([m[k] for k in _FUSED_MAT] + [febar.Q1, febar.Q2])
    res = {"method": "tlsph", "spacing_mm": d * 1e3, "alpha": alpha, "beta": beta, "h_factor": h_factor,
           "notch": notch, "nodes": n,
           "pairs": int(pi.size), "failed": False}
    if crack == "cut":
        res["crack_rule"] = {"detach": detach, "cell_reach": cell_reach}
    mid = (ny - 1) / 2
    rows = sorted({int(np.floor(mid)), int(np.ceil(mid))})
    probes = sorted(p for p in probe_times if 0 < p < max_time)
    res["probes"], res["history"] = [], []
    shown = _time.monotonic()
    while t < max_time * (1.0 - 1e-12):
        cl = np.sqrt(c2 + 4.0 * m["shear_modulus"] / (3.0 * rho))
        dt = min(cfl * d / (float(cl.max()) * np.sqrt(1.0 + alpha)), (probes[0] if probes else max_time) - t)
        if fused:
            fint, fhg, hg_energy = fcore.tl_step_forces(*fa["pairs"], fa["dX"], x, v, fs["fmat"], fs["fdot"],
                                                       fa["linv"], fs["tau"], mp.p, mp.q, fa["stiff"], fa["damp"],
                                                       damp > 0, fa["work"])
        else:
            fint = body.forces(piola(F, mp))
            fhg, hg_energy = body.hourglass(x, F, stiff, v, fdot, damp) if alpha > 0 or beta > 0 else (0.0, 0.0)
        f = fint + fhg
        grip = -float(f[1][driven].sum())
        peak = max(peak, grip)
        v_old = v.copy()
        v = v + dt * f / mass
        v[:, fixed] = 0.0
        v[0, driven] = 0.0
        v[1, driven] = speed
        if alpha > 0 or beta > 0:  # the control's power, at the mean of the step's velocities
            hg_work += dt * float((fhg * 0.5 * (v + v_old)).sum())
        x = x + dt * v
        work += grip * speed * dt
        t += dt
        step += 1
        if fused:  # the same update as below, in the core
            inverted = fcore.tl_step_update(*fa["pairs"], v, fa["linv"], dt, d, mat, _RATE_LAWS[rate_law], damage,
                                           fs, fa["work"])
            mp.failed = fs["failed"] != 0
            if inverted:
                res["inverted"] = True
                break
        else:
            fdot = body.gradient_sum(v) @ body.linv  # F is linear in x: F(x_half) is
            finv_half, _ = _inv(F + 0.5 * dt * fdot)  # F_n + dt / 2 Fdot, and F_n+1 is F_n + dt Fdot
            lv = fdot @ finv_half
            grad = (lv[:, 0, 0], lv[:, 0, 1], lv[:, 1, 0], lv[:, 1, 1])
            deps, sy = mp.stress_step(grad, dt)
            F = F + dt * fdot
            jac = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
            if np.any(jac[~mp.failed] <= 0):
                res["inverted"] = True
                break
            rho = m["rho0"] / np.abs(jac)
            c2 = mp.state_step(grad, rho, dt, d * np.sqrt(np.abs(jac)), deps, sy)
        if progress > 0 and _time.monotonic() >= shown + progress:
            shown = _time.monotonic()
            print(f"tlsph {d * 1e3:g} mm: t = {t * 1e6:.3f} us, step {step}, grip force {grip / 1e3:.1f} kN/m "
                  f"(peak {peak / 1e3:.1f}), {int(mp.failed.sum())} failed, {int(loose.sum())} cut loose",
                  file=sys.stderr, flush=True)
        if record_every and step % record_every == 0:
            res["history"].append((t, grip, int(mp.failed.sum()), int(loose.sum()),
                                   _rows_report(mp, m, seen(), X, row, rows)["section_strain"]))
        if probes and t >= probes[0] * (1.0 - 1e-12):
            probes.pop(0)
            res["probes"].append(_neck(seen(), X, mp, row, rows, bins, t, step))
        failed_now = gauge & mp.failed
        if np.any(failed_now) and not res["failed"]:
            res["failed"] = True
            res["first_failure"] = _failure_report(mp, m, x, X, row, failed_now, t, step)
            if until == "first":
                break
        if res["failed"] and "half_force" not in res and grip < 0.5 * peak:  # febar's fracture
            res["half_force"] = dict(_rows_report(mp, m, seen(), X, row, rows), time=t, steps=step,
                                     failed_nodes=int(mp.failed.sum()), loose=int(loose.sum()))
        if crack == "cut" and np.any(mp.failed & ~loose):
            was = loose.copy()
            body = _cut(X, vol, pi, pj, alive, loose, mp.failed & ~loose, half, h_factor * d, pair_backend, detach)
            x_cut[:, loose & ~was] = x[:, loose & ~was]
            if fused:
                fs["fdot"][...] = (body.gradient_sum(v) @ body.linv).transpose(1, 2, 0)
                fa = _fused_args(body, stiff, damp)
            else:
                fdot = body.gradient_sum(v) @ body.linv
            if "fracture" not in res and febar.separated(n, pi[alive], pj[alive], np.flatnonzero(fixed),
                                                         np.flatnonzero(driven)):
                res["fracture"] = dict(_rows_report(mp, m, seen(), X, row, rows), time=t, steps=step,
                                       force_fraction=grip / peak, failed_nodes=int(mp.failed.sum()),
                                       loose=int(loose.sum()))
                crack_row = int(np.argmax(np.bincount(row[gauge & mp.failed], minlength=ny)))
                res["fracture"]["crack_section"] = dict(row=crack_row,
                                                        **_rows_report(mp, m, seen(), X, row, [crack_row]))
                res["fracture"]["rows_near"] = [_row_width_strains(seen(), X, row, r, loose, mp.failed)
                                                for r in range(max(crack_row - 3, g), min(crack_row + 4, ny - g))]
                if until == "fracture":
                    break
    res["neck"] = _neck(seen(), X, mp, row, rows, bins, t, step)
    kinetic = 0.5 * float((mass * (v**2).sum(axis=0)).sum())
    res.update(time=t, steps=step, peak_force=peak, cut_pairs=int((~alive).sum()), loose=int(loose.sum()),
               loose_intact=int((loose & ~mp.failed).sum()),
               energy={"work": work, "kinetic": kinetic, "kinetic0": kinetic0,
                       "internal": float((mass * mp.e).sum()), "hourglass_work": hg_work,
                       "hourglass_energy": hg_energy})
    if fields:
        res["fields"] = {"x": x, "X": X, "eps_p": mp.eps_p, "damage": mp.dmg, "F": F, "tau": mp.tau, "p": mp.p,
                         "row": row, "loose": loose, "failed": mp.failed}
    return res


_RATE_LAWS = {"plastic": 1, "implicit": 2, "total": 3}  # the core's TL_RATE_* codes
# the material constants of the core's fused step (sph_tlsph.TL_NMAT), before the bulk viscosity's
_FUSED_MAT = ("rho0", "c0", "s", "gamma0", "shear_modulus", "jc_a", "jc_b", "jc_n", "jc_c", "jc_m", "t_ref", "t_melt",
              "eps_rate_0", "jc_d1", "jc_d2", "jc_d3", "jc_d4", "jc_d5", "taylor_quinney", "cv")


def _poisson(m: dict) -> float:
    """Poisson's ratio from the bulk sound speed's modulus rho0 c0^2 and the shear modulus."""
    k, gm = m["rho0"] * m["c0"] ** 2, m["shear_modulus"]
    return (3.0 * k - 2.0 * gm) / (2.0 * (3.0 * k + gm))


if __name__ == "__main__":  # python -m erosion_verification.tlsph [D_MM [JSON of run_tl_bar's keywords [PNG]]]
    import json
    import sys

    d_mm = float(sys.argv[1]) if len(sys.argv) > 1 else 0.05
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    png = sys.argv[3] if len(sys.argv) > 3 else None
    fields = bool(kw.pop("fields", False)) or png is not None
    kw.setdefault("progress", 60.0)  # a line on stderr each minute
    out = run_tl_bar(d_mm * 1e-3, fields=fields, **kw)
    if png:
        figure(png, [out])
    out.pop("fields", None)  # arrays: for the Python API only
    if not out["history"]:
        del out["history"]
    print(json.dumps(out, indent=1))
