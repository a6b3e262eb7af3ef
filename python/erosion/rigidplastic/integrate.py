"""The rigid-plastic model's integration of one impact (simulate): the embedded Runge-Kutta
5(4) pair of Dormand & Prince with error control in numpy (the reference, engine "python"),
or the compiled kernel (engine "fortran"), and the material each step sweeps from the target
(erosion.rigidplastic.model)."""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np

from ..case import CaseError
from .contact import tractions, world_vertices
from .surface import Surface

#: outline points within this fraction of the particle's size of a vertex belong to that vertex
#: (impacts are counted by the striking corner, as in the SPH's analysis.vertex_impacts)
CORNER_FRACTION = 0.02


# ---------------------------------------------------------------- the integrator
# Dormand & Prince (1980) RK5(4)7M
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [np.array([]), np.array([1 / 5]), np.array([3 / 40, 9 / 40]), np.array([44 / 45, -56 / 15, 32 / 9]),
      np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
      np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]),
      np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])]
_B5 = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_B4 = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_E = _B5 - _B4

HIST = ("time", "xc", "yc", "vx", "vy", "theta", "omega", "fx", "fy", "torque", "contact_length", "corners")


@dataclass
class Result:
    hist: dict
    surface: Surface
    deepest: float               # lowest y any vertex reached over the target [m]
    cut_area: float              # integral of the cut rate [m^2]
    friction_work: float         # [J/m]
    n_steps: int
    n_rejected: int
    stop_reason: str
    wall: float
    state: np.ndarray = field(repr=False)


#: the integrators of simulate(): the compiled kernel (fortran/rigidplastic/sph_rigidplastic.f90, the default) and the
#: numpy code of this module, .contact and .surface, the reference it is tested against (the same algorithm)
ENGINES = ("fortran", "python")
_STOPS = {2: "the particle came to rest in the target",
          3: "the particle left the target and cannot touch it again in free flight",
          4: "the particle left the target's length"}


def simulate(verts, state0, mass: float, inertia: float, P: float, surf: Surface, mu: float = 0.0,
             rtol: float = 1e-7, max_steps: int = 200000, n_sub: int = 4, engine: str = "fortran") -> Result:
    """Integrate one impact from state0 = (x, y, vx, vy, theta, omega) until the particle has left.

    verts: (N, 2) CCW body-frame vertices (centroid at the origin); mass and
    inertia per unit thickness (inertia = inf: the particle cannot rotate).
    surf is swept in place. n_sub: sub-samples of each step's vertex paths
    (cubic Hermite) when the swept region is removed from the target.
    engine: "fortran" (compiled, default) or "python" (the reference).
    """
    if engine == "fortran":
        return _simulate_fortran(verts, state0, mass, inertia, P, surf, mu, rtol, max_steps, n_sub)
    if engine != "python":
        raise CaseError(f"rigid-plastic engine = {engine!r}: allowed values are {', '.join(ENGINES)}")
    t0 = _time.perf_counter()
    verts = np.ascontiguousarray(verts, dtype=float)
    y = np.array(list(state0) + [0.0, 0.0], dtype=float)
    radius = float(np.hypot(verts[:, 0], verts[:, 1]).max())
    size = 2.0 * radius
    speed0 = float(np.hypot(y[2], y[3]) + abs(y[5]) * radius)
    if not speed0 > 0:
        raise CaseError("rigid-plastic: the particle does not move")
    tol = 1e-9 * size
    v_slip = 1e-3 * speed0  # friction falls linearly to 0 below this slip speed (no sticking)
    corner_len = CORNER_FRACTION * size
    inv_i = 0.0 if math.isinf(inertia) else 1.0 / inertia
    scale = np.array([size, size, speed0, speed0, 1.0, speed0 / radius])
    x_lo, x_hi = surf.x0 - radius, surf.x0 + (surf.n - 1) * surf.dx + radius

    def deriv(yv):
        tr = tractions(verts, yv, surf, P, mu, tol, v_slip, corner_len)
        return np.array([yv[2], yv[3], tr.force[0] / mass, tr.force[1] / mass, yv[5], tr.torque * inv_i,
                         tr.cut_rate, tr.friction_power]), tr

    t = 0.0
    dt = 1e-4 * size / speed0
    k1, tr = deriv(y)
    rows = [(t, *y[:6], *tr.force, tr.torque, tr.length, tr.corners)]
    deepest = np.inf
    n_acc = n_rej = 0
    reason = ""
    vlast = world_vertices(verts, y)
    while True:
        if n_acc >= max_steps:
            reason = f"the step limit ({max_steps} steps)"
            break
        # largest step: a point moves at most 1 % of the size, or half the gap above the surface
        vmax = float(np.hypot(y[2], y[3]) + abs(y[5]) * radius)
        gap = float(vlast[:, 1].min() - surf.smax)
        dmax = max(0.01 * size, 0.5 * gap) if tr.length == 0.0 else 0.01 * size
        dt = min(dt, dmax / max(vmax, 1e-300))
        ks = [k1]
        for st in range(1, 7):
            yi = y + dt * sum(a * kk for a, kk in zip(_A[st], ks))
            ki, _ = deriv(yi)
            ks.append(ki)
        y5 = y + dt * sum(b * kk for b, kk in zip(_B5, ks) if b != 0.0)
        err = dt * sum(e_ * kk for e_, kk in zip(_E, ks) if e_ != 0.0)
        en = float(np.sqrt(np.mean((err[:6] / (rtol * scale)) ** 2)))
        if en > 1.0:
            n_rej += 1
            dt *= max(0.2, 0.9 * en ** -0.2)
            if dt < 1e-14 * size / speed0:
                raise CaseError("rigid-plastic: the step size underflowed")
            continue
        # accepted: add the swept region to the surface
        ynew = y5
        _sweep(surf, verts, y, ynew, dt, n_sub)
        wnew = world_vertices(verts, ynew)
        deepest = min(deepest, _deepest(verts, y, ynew, dt, n_sub, surf))
        t += dt
        y = ynew
        vlast = wnew
        n_acc += 1
        k1, tr = deriv(y)  # against the swept target
        rows.append((t, *y[:6], *tr.force, tr.torque, tr.length, tr.corners))
        dt *= min(5.0, 0.9 * max(en, 1e-10) ** -0.2)
        if float(np.hypot(y[2], y[3]) + abs(y[5]) * radius) < 1e-4 * speed0:
            reason = "the particle came to rest in the target"
            break
        if tr.length == 0.0:
            if y[3] > 0.0 and y[1] - radius > surf.smax:
                reason = "the particle left the target and cannot touch it again in free flight"
                break
            if y[0] < x_lo and y[2] <= 0.0 or y[0] > x_hi and y[2] >= 0.0:
                reason = "the particle left the target's length"
                break
    h = np.array(rows)
    hist = {name: h[:, i] for i, name in enumerate(HIST)}
    hist["corners"] = hist["corners"].astype(np.int64)
    return Result(hist, surf, deepest, float(y[6]), float(y[7]), n_acc, n_rej, reason,
                  _time.perf_counter() - t0, y[:6].copy())


def _simulate_fortran(verts, state0, mass, inertia, P, surf: Surface, mu, rtol, max_steps, n_sub) -> Result:
    """simulate() by the compiled kernel (api_rigid_plastic): the same algorithm, steps and stops."""
    from .. import core

    t0 = _time.perf_counter()
    verts = np.ascontiguousarray(verts, dtype=float)
    max_steps = int(max_steps)
    if max_steps < 0:
        raise CaseError(f"rigid-plastic: max_steps = {max_steps}: must be >= 0")
    cap = max_steps + 1
    hist = np.empty((len(HIST) - 1, cap), order="F")
    corners = np.empty(cap, dtype=np.int64)
    state0 = np.asarray(state0, dtype=float)
    yend, deepest, info, ierr, msg = core._core.api_rigid_plastic(
        np.asfortranarray(verts.T), state0, float(mass), float(inertia), float(P), float(mu), float(rtol),
        max_steps, int(n_sub), float(surf.x0), float(surf.dx), surf.lo, surf.hi, hist, corners)
    if ierr != 0:
        raise CaseError(core._message(msg) or f"rigid-plastic: core error {int(ierr)}")
    nrows, n_acc, n_rej, code = (int(i) for i in info)
    hist_d = {name: np.array(hist[i, :nrows]) for i, name in enumerate(HIST[:-1])}
    hist_d["corners"] = corners[:nrows].copy()
    reason = f"the step limit ({max_steps} steps)" if code == 1 else _STOPS[code]
    return Result(hist_d, surf, float(deepest), float(yend[6]), float(yend[7]), n_acc, n_rej, reason,
                  _time.perf_counter() - t0, np.array(yend[:6]))


def _hermite(y0, y1, dt, s):
    """Positions (x, y, theta) at fractions s of the step: cubic Hermite with the end rates."""
    p0, p1 = y0[[0, 1, 4]], y1[[0, 1, 4]]
    m0, m1 = y0[[2, 3, 5]] * dt, y1[[2, 3, 5]] * dt
    s = np.asarray(s)[:, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1


def _path_vertices(verts, y0, y1, dt, n_sub):
    """Vertices (n_sub + 1, N, 2) along the step (cubic Hermite sub-samples)."""
    q = _hermite(y0, y1, dt, np.linspace(0.0, 1.0, n_sub + 1))
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    x = c[:, None] * verts[None, :, 0] - s[:, None] * verts[None, :, 1] + q[:, 0:1]
    yv = s[:, None] * verts[None, :, 0] + c[:, None] * verts[None, :, 1] + q[:, 1:2]
    return np.stack([x, yv], axis=2)


def _deepest(verts, y0, y1, dt, n_sub, surf: Surface):
    """The lowest point a vertex reached in the step over the target (beyond its ends there is none)."""
    pv = _path_vertices(verts, y0, y1, dt, 4 * n_sub)
    x_end = surf.x0 + (surf.n - 1) * surf.dx
    over = (pv[:, :, 0] >= surf.x0) & (pv[:, :, 0] <= x_end)
    return float(np.minimum.reduce(np.where(over, pv[:, :, 1], np.inf).ravel()))


def _sweep(surf: Surface, verts, y0, y1, dt, n_sub):
    """Remove the material the outline swept in the step: the end outline and the vertex paths."""
    pv = _path_vertices(verts, y0, y1, dt, n_sub)
    if float(np.minimum.reduce(pv[:, :, 1].ravel())) >= 0.0:
        return
    a, b = pv[:-1].reshape(-1, 2), pv[1:].reshape(-1, 2)   # vertex paths between sub-samples
    w = pv[-1]
    a = np.vstack([a, w])
    b = np.vstack([b, np.concatenate([w[1:], w[:1]])])      # the outline at the end of the step
    surf.sweep(a[:, 0], a[:, 1], b[:, 0], b[:, 1])

