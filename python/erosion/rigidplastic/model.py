"""The rigid-plastic model of one impact: a second, independent model of the same case.

After Hutchings (1977, square plates) and Papini & Spelt (2000, angular
particles); derivation, choices and the comparison with the SPH in
docs/rigid-plastic.md.

* The particle is a rigid polygon (plane strain, per unit thickness: mass
  m = rho A, moment of inertia I = rho J about the centroid, from
  :mod:`erosion.geometry.polygon`), state (x, y, vx, vy, theta, omega).
* The target is rigid-perfectly plastic with flow pressure P (the dynamic
  hardness), held by columns on a uniform grid (no material beyond the
  target's length): column x has been swept from lo(x) to hi(x), material is
  y < 0 outside that interval (:class:`Surface`). After every accepted step
  the region the outline swept (its end position and its vertices' paths) is
  removed.
* An element ds of the outline that lies in the material (as the step's
  start left it) and moves into it (u . n > 0, u = v + omega x r, n the
  outward normal) carries the traction -P n ds, and, with a friction
  coefficient mu, -mu P t ds against the slip (t the tangent in the
  direction of the slip). Per edge these integrals are exact: u . n is
  linear along an edge, u . t is constant, the surface is piecewise linear.
* m dv/dt = sum of the tractions, I domega/dt = sum of r x traction; an
  embedded Runge-Kutta 5(4) pair (Dormand & Prince 1980) with error control
  integrates it; the run ends when no element is active and the particle can
  no longer touch the surface in free flight (or comes to rest in it).
* Energy: the kinetic energy lost equals P times the swept crater area plus
  the friction work (per unit thickness), up to the integration error.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..geometry import polygon as geometry
from ..io import files as io
from ..model import materials
from ..case import CaseError

MM = 1.0e-3

#: Tabor's constraint factor: hardness = C x flow stress in fully plastic indentation (Tabor 1951)
TABOR_FACTOR = 3.0
#: Tabor's representative strain of an indentation by a pyramid (Tabor 1951: 0.08 for Vickers)
REPRESENTATIVE_STRAIN = 0.08
#: representative strain rate of these impacts [1/s]: speed / crater size, 1e4 (the 5 mm
#: validation particle) to 1e6 (the 400 um study particles); the geometric mean
REPRESENTATIVE_RATE = 1.0e5

#: outline points within this fraction of the particle's size of a vertex belong to that vertex
#: (impacts are counted by the striking corner, as in the SPH's analysis.vertex_impacts)
CORNER_FRACTION = 0.02


def flow_pressure_estimate(material: str) -> float:
    """A priori flow pressure P [Pa] of a target material: Tabor's 3 x flow stress.

    P = 3 (A + B eps_r^n)(1 + C ln(rate_r / rate_0)) with the material's
    Johnson-Cook constants (Johnson & Cook 1983), eps_r = 0.08 (Tabor's
    representative strain of an indentation, Tabor 1951), rate_r = 1e5 1/s,
    at the reference temperature (no thermal softening). For OFHC copper
    this is 863 MPa.
    """
    m = materials.target(material)
    if m.get("strength") != "johnson-cook":
        raise CaseError(f"target.material = {material!r}: no Johnson-Cook data to estimate the flow pressure; "
                        "set rigid_plastic.flow_pressure")
    sigma = (m["jc_a"] + m["jc_b"] * REPRESENTATIVE_STRAIN ** m["jc_n"]) * \
        (1.0 + m["jc_c"] * math.log(REPRESENTATIVE_RATE / m["eps_rate_0"]))
    return TABOR_FACTOR * sigma


# ---------------------------------------------------------------- the target surface
class Surface:
    """The target's material near its surface y = 0, by columns x_j = x0 + j dx, j = 0..n-1.

    Column j has been swept (its material removed) from y = lo[j] to y = hi[j]
    (hi <= 0; unswept: lo = +inf, hi = -inf); the material is y < 0 outside
    [lo, hi]. One interval per column: it holds the swept region of a particle
    that comes from above, and an overhang (material above a swept cavity, the
    chip ahead of a positive-rake face) while it lasts. Outside [x0, x_{n-1}]
    there is no material.
    """

    def __init__(self, x0: float, x1: float, dx: float):
        if not (x1 > x0 and dx > 0):
            raise CaseError(f"rigid-plastic surface: need x1 > x0 and dx > 0 (got {x0}, {x1}, {dx})")
        n = int(math.ceil((x1 - x0) / dx - 1e-9)) + 1
        self.x0, self.n = float(x0), n
        self.dx = (x1 - x0) / (n - 1)
        self.lo = np.full(n, np.inf)
        self.hi = np.full(n, -np.inf)
        self.smax = 0.0  # the highest material: the original surface (no pile-up in this model)

    @property
    def x(self) -> np.ndarray:
        return self.x0 + self.dx * np.arange(self.n)

    @property
    def s(self) -> np.ndarray:
        """The crater profile: the lowest swept point of each column (0 where unswept)."""
        return np.minimum(self.lo, 0.0)

    def swept_area(self) -> float:
        """Area removed below y = 0 [m^2 per unit thickness] (sum over the columns x dx)."""
        w = self.hi > self.lo
        return float(np.add.reduce(np.where(w, self.hi - self.lo, 0.0)) * self.dx)

    def overhang_area(self) -> float:
        """Material left above swept cavities [m^2]: 0 when every swept column is open to the surface."""
        w = self.hi > self.lo
        return float(np.add.reduce(np.where(w, -self.hi, 0.0)) * self.dx)

    def material_gap(self, j, y, tol):
        """G <= 0 where the points (x_j, y) of column j are in the material (G ~ the depth inside)."""
        g_in = np.minimum(y - self.lo[j] - tol, self.hi[j] - tol - y)
        return np.minimum(np.maximum(y - tol, g_in), 1.0)

    def nodes_between(self, xa, xb):
        """Grid nodes strictly between xa and xb for each pair, ordered from xa towards xb.

        Returns (owner, j): the index of the pair and the node index, concatenated.
        """
        lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
        j0 = np.maximum(np.floor((lo - self.x0) / self.dx).astype(np.int64) + 1, 0)
        j1 = np.minimum(np.ceil((hi - self.x0) / self.dx).astype(np.int64) - 1, self.n - 1)
        cnt = np.maximum(j1 - j0 + 1, 0)
        tot = int(np.add.reduce(cnt))
        owner = np.repeat(np.arange(cnt.size), cnt)
        off = np.arange(tot) - np.repeat(np.add.accumulate(cnt) - cnt, cnt)
        rev = (xb < xa)[owner]
        j = np.where(rev, j1[owner] - off, j0[owner] + off)
        return owner, j

    def sweep(self, xa, ya, xb, yb) -> None:
        """Remove the material of the columns the segments (xa, ya)-(xb, yb) span, between their
        lowest and highest points there (the outline of a region swept in a step)."""
        xa, ya, xb, yb = (np.asarray(a, dtype=float).ravel() for a in (xa, ya, xb, yb))
        lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
        j0 = np.maximum(np.ceil((lo - self.x0) / self.dx - 1e-12).astype(np.int64), 0)
        j1 = np.minimum(np.floor((hi - self.x0) / self.dx + 1e-12).astype(np.int64), self.n - 1)
        cnt = np.maximum(j1 - j0 + 1, 0)
        if not np.logical_or.reduce(cnt > 0):
            return
        owner = np.repeat(np.arange(cnt.size), cnt)
        j = j0[owner] + np.arange(int(np.add.reduce(cnt))) - np.repeat(np.add.accumulate(cnt) - cnt, cnt)
        xj = self.x0 + self.dx * j
        dxs = (xb - xa)[owner]
        flat = np.abs(dxs) <= 1e-14 * self.dx
        f = np.minimum(np.maximum(np.where(flat, 0.0, (xj - xa[owner]) / np.where(flat, 1.0, dxs)), 0.0), 1.0)
        y_lo = np.where(flat, np.minimum(ya, yb)[owner], ya[owner] + f * (yb - ya)[owner])
        y_hi = np.where(flat, np.maximum(ya, yb)[owner], y_lo)
        a, b = int(np.minimum.reduce(j)), int(np.maximum.reduce(j))
        tlo = np.full(b - a + 1, np.inf)
        thi = np.full(b - a + 1, -np.inf)
        np.minimum.at(tlo, j - a, y_lo)
        np.maximum.at(thi, j - a, y_hi)
        cut = tlo < 0.0
        sl = slice(a, b + 1)
        self.lo[sl] = np.where(cut, np.minimum(self.lo[sl], tlo), self.lo[sl])
        self.hi[sl] = np.where(cut, np.maximum(self.hi[sl], np.minimum(thi, 0.0)), self.hi[sl])


# ---------------------------------------------------------------- contact tractions
@dataclass
class Tractions:
    force: np.ndarray        # (2,) [N per m of thickness]
    torque: float            # [N m / m]
    cut_rate: float          # sum of u.n ds over active elements [m^2/s]: area swept per unit time
    friction_power: float    # mu P sum |u.t| ds [W/m]
    length: float            # active length [m]
    corners: int             # bit v set: vertex v is in contact


def _below(f1, f2):
    """Interval [lo, hi] of tau in [0, 1] where f1 + tau (f2 - f1) <= 0 (empty: lo >= hi)."""
    d = f1 - f2
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(d != 0.0, f1 / d, 0.0)
    lo = np.where(f1 <= 0.0, 0.0, np.where(f2 <= 0.0, tau, 1.0))
    hi = np.where(f2 <= 0.0, 1.0, np.where(f1 <= 0.0, tau, 0.0))
    return lo, hi


def world_vertices(verts, state) -> np.ndarray:
    c, s = math.cos(state[4]), math.sin(state[4])
    return verts @ np.array([[c, s], [-s, c]]) + state[0:2]


def tractions(verts, state, surf: Surface, P: float, mu: float, tol: float, v_slip: float,
              corner_len: float) -> Tractions:
    """The contact tractions on the particle at state (x, y, vx, vy, theta, omega).

    verts: (N, 2) CCW vertices in the body frame (centroid at the origin). An
    element is active where it lies at or below surf + tol and moves into the
    material (u . n > 0). v_slip regularises the friction's sign (|u.t| below it:
    the traction scales down linearly).
    """
    w = world_vertices(verts, state)
    c = state[0:2]
    v = state[2:4]
    om = state[5]
    a = w
    b = np.concatenate([w[1:], w[:1]])
    level = surf.smax + tol
    cand = np.flatnonzero(np.minimum(a[:, 1], b[:, 1]) <= level)
    if cand.size == 0:
        return Tractions(np.zeros(2), 0.0, 0.0, 0.0, 0.0, 0)
    a, b = a[cand], b[cand]
    e = b - a
    L = np.hypot(e[:, 0], e[:, 1])
    t = e / L[:, None]
    n = np.stack([t[:, 1], -t[:, 0]], axis=1)
    ra = a - c
    rxn = ra[:, 0] * n[:, 1] - ra[:, 1] * n[:, 0]        # (A - c) x n
    rxt = ra[:, 0] * t[:, 1] - ra[:, 1] * t[:, 0]        # (A - c) x t, = r x t all along the edge
    vn = v @ n.T
    # the part of each edge below the level: [ta, tb] in the edge parameter
    ya, yb = a[:, 1], b[:, 1]
    lo, hi = _below(ya - level, yb - level)
    keep = hi > lo
    if not np.logical_or.reduce(keep):
        return Tractions(np.zeros(2), 0.0, 0.0, 0.0, 0.0, 0)
    k = np.flatnonzero(keep)
    ta, tb = lo[k], hi[k]
    xa, xb = a[k, 0] + ta * e[k, 0], a[k, 0] + tb * e[k, 0]
    owner, j = surf.nodes_between(xa, xb)
    ex = e[k, 0]
    tj = (surf.x0 + surf.dx * j - a[k, 0][owner]) / np.where(ex[owner] != 0.0, ex[owner], 1.0)
    ne = k.size
    # breakpoints per edge: ta, the nodes, tb (in order along the edge)
    cnt = np.bincount(owner, minlength=ne) + 2
    start = np.add.accumulate(cnt) - cnt
    tot = int(np.add.reduce(cnt))
    tt = np.empty(tot)
    gg = np.empty(tot)
    tt[start] = ta
    tt[start + cnt - 1] = tb
    edge_of = np.repeat(np.arange(ne), cnt)
    inner = np.ones(tot, dtype=bool)
    inner[start] = False
    inner[start + cnt - 1] = False
    tt[inner] = tj
    yy = a[k, 1][edge_of] + tt * e[k, 1][edge_of]
    gg[inner] = surf.material_gap(j, yy[inner], tol)
    ends = ~inner
    # an end of the part below the level: in the material if it is by either node of its cell
    xx_end = a[k, 0][edge_of[ends]] + tt[ends] * e[k, 0][edge_of[ends]]
    u = (xx_end - surf.x0) / surf.dx
    jl = np.floor(u).astype(np.int64)
    inside = (u >= 0.0) & (u <= surf.n - 1)
    jl = np.minimum(np.maximum(jl, 0), surf.n - 2)
    y_end = yy[ends]
    g_end = np.minimum(surf.material_gap(jl, y_end, tol), surf.material_gap(jl + 1, y_end, tol))
    gg[ends] = np.where(inside, g_end, 1.0)  # beyond the grid: no material
    # the parts of each edge in the material: runs of breakpoints with G <= 0, cut at the crossings
    inb = gg <= 0.0
    last = np.zeros(tot, dtype=bool)
    last[start + cnt - 1] = True
    i1 = np.flatnonzero(~last)
    i1 = i1[inb[i1] != inb[i1 + 1]]
    g1, g2 = gg[i1], gg[i1 + 1]
    tc = tt[i1] + g1 / (g1 - g2) * (tt[i1 + 1] - tt[i1])
    opens = inb[start]
    closes = inb[start + cnt - 1]
    # events along each edge in order: an opening at ta, the crossings (already in order), a closing at tb
    ce = edge_of[i1]
    ncr = np.bincount(ce, minlength=ne)
    nev = opens.astype(np.int64) + ncr + closes
    first = np.add.accumulate(nev) - nev
    ntot = int(first[-1] + nev[-1])
    if ntot == 0:
        return Tractions(np.zeros(2), 0.0, 0.0, 0.0, 0.0, 0)
    ev_t = np.empty(ntot)
    ev_e = np.empty(ntot, dtype=np.int64)
    eo = np.flatnonzero(opens)
    ev_t[first[eo]] = ta[eo]
    ev_e[first[eo]] = eo
    rank = np.arange(ce.size) - (np.add.accumulate(ncr) - ncr)[ce]
    pos = first[ce] + opens[ce] + rank
    ev_t[pos] = tc
    ev_e[pos] = ce
    ec = np.flatnonzero(closes)
    ev_t[first[ec] + nev[ec] - 1] = tb[ec]
    ev_e[first[ec] + nev[ec] - 1] = ec
    o_t, c_t, own = ev_t[0::2], ev_t[1::2], ev_e[0::2]
    # moving into the material: u . n = vn + omega (rxn - s) > 0, s = t L (linear along the edge)
    Lo = L[k][own]
    h0 = vn[k][own] + om * rxn[k][own]
    slope = -om * Lo
    with np.errstate(divide="ignore", invalid="ignore"):
        tz = np.where(slope != 0.0, -h0 / slope, 0.0)
    lo_h = np.where(slope > 0.0, tz, -np.inf)
    hi_h = np.where(slope < 0.0, tz, np.inf)
    dead = (slope == 0.0) & (h0 <= 0.0)
    tlo = np.maximum(o_t, lo_h)
    thi = np.minimum(c_t, hi_h)
    act = (thi > tlo) & ~dead
    if not np.logical_or.reduce(act):
        return Tractions(np.zeros(2), 0.0, 0.0, 0.0, 0.0, 0)
    tlo, thi, own, Lo, h0, slope = tlo[act], thi[act], own[act], Lo[act], h0[act], slope[act]
    ds = (thi - tlo) * Lo                                 # active length
    tmid = 0.5 * (tlo + thi)
    smid = tmid * Lo                                      # arc length of its centre from vertex A
    h_mid = h0 + slope * tmid
    la = np.bincount(own, weights=ds, minlength=ne)
    sa = np.bincount(own, weights=ds * smid, minlength=ne)
    cut = float(np.add.reduce(ds * h_mid))
    kk = k
    force = -P * (la[:, None] * n[kk]).sum(axis=0)
    torque = -P * float(np.add.reduce(rxn[kk] * la - sa))
    fpow = 0.0
    if mu > 0.0:
        ut = v @ t[kk].T + om * rxt[kk]
        sig = np.minimum(np.maximum(ut / v_slip, -1.0), 1.0)
        force = force - mu * P * ((sig * la)[:, None] * t[kk]).sum(axis=0)
        torque -= mu * P * float(np.add.reduce(sig * rxt[kk] * la))
        fpow = mu * P * float(np.add.reduce(sig * ut * la))
    # corners: an active element within corner_len of an edge's end, longer than tol (a graze of round-off
    # length, 1e-21 m where a corner passes the material's edge, is no impact)
    edge_idx = cand[kk]
    s_a, s_b = tlo * Lo, thi * Lo
    real = ds > tol
    nv = len(verts)
    bits = 0
    for vtx in set(edge_idx[own[(s_a <= corner_len) & real]].tolist()):
        bits |= 1 << vtx
    for vtx in set(edge_idx[own[(s_b >= Lo - corner_len) & real]].tolist()):
        bits |= 1 << ((vtx + 1) % nv)
    return Tractions(force, torque, cut, fpow, float(np.add.reduce(la)), bits)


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


#: the integrators of simulate(): the compiled kernel (fortran/rigidplastic/sph_rigidplastic.f90, the default) and this
#: module's numpy code, the reference it is tested against (the same algorithm)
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


# ---------------------------------------------------------------- a case
@dataclass
class Setup:
    case: dict
    verts: np.ndarray            # body frame, CCW
    state0: np.ndarray
    mass: float                  # per unit thickness
    inertia: float
    thickness: float
    P: float
    mu: float
    descriptors: object
    x_range: tuple
    grid: float


def setup(case: dict) -> Setup:
    """The particle placed as the SPH places it (same vertex, x and velocity), over a flat surface y = 0."""
    from ..model.particle import build_polygon

    p, im, t, rp = case["particle"], case["impact"], case["target"], case["rigid_plastic"]
    poly = build_polygon(p)
    gap = im["gap_mm"] * MM
    try:
        pl = geometry.place(poly, im["orientation_deg"], im["angle_deg"], im["speed"], gap,
                            reference_vertex=p["reference_vertex"])
    except geometry.GeometryError as exc:
        raise CaseError(f"particle/impact: {exc}") from None
    desc = pl.descriptors()
    shift = np.array([im["x_mm"] * MM - desc.point[0], 0.0])
    length = t["length_mm"] * MM
    if not (-length / 2 < im["x_mm"] * MM < length / 2):
        raise CaseError(f"impact.x_mm = {im['x_mm']}: the impacting vertex must start above the target "
                        f"(x from {-length / 2 / MM:.3f} to {length / 2 / MM:.3f} mm)")
    centroid = pl.centroid + shift
    density = p["density"] or materials.particle_density(p["material"])
    mp = geometry.mass_properties(pl.polygon, density, 1.0)
    P = rp["flow_pressure"] or flow_pressure_estimate(t["material"])
    dmax = poly.feret_diameters[1]
    grid = rp["grid_mm"] * MM or dmax / 2000.0
    state0 = np.array([centroid[0], centroid[1], pl.velocity[0], pl.velocity[1], 0.0, im["omega"]])
    return Setup(case, np.asarray(pl.vertices) - pl.centroid, state0, mp.mass, mp.moment_of_inertia,
                 p["thickness_mm"] * MM, float(P), case["contact"]["friction"], desc, (-length / 2, length / 2),
                 grid)


def run(s: Setup, engine: str = "fortran") -> Result:
    surf = Surface(s.x_range[0], s.x_range[1], s.grid)
    return simulate(s.verts, s.state0, s.mass, s.inertia, s.P, surf, mu=s.mu, rtol=s.case["rigid_plastic"]["rtol"],
                    engine=engine)


def summary(s: Setup, r: Result) -> dict:
    """summary.json of a rigid-plastic run: the SPH's keys where they mean the same (SI units)."""
    from ..analysis import measures as analysis

    b0, b = s.state0, r.state
    v_i, v_r = math.hypot(b0[2], b0[3]), math.hypot(b[2], b[3])
    e_i = 0.5 * s.mass * v_i**2 + 0.5 * s.inertia * b0[5] ** 2
    e_r = 0.5 * s.mass * v_r**2 + 0.5 * s.inertia * b[5] ** 2
    direction = 1.0 if b0[2] >= 0 else -1.0
    surf = r.surface
    m = analysis.crater_measures(surf.x, surf.s, surf.dx)
    m["crater_area"] = surf.swept_area()
    h = r.hist
    hits = analysis.vertex_impacts(h["corners"], h["time"])
    eps = analysis.contact_episodes(h["contact_length"], h["time"], min_gap=5e-6)
    plastic = s.P * m["crater_area"]  # the swept area
    bt = s.thickness
    out = {
        "case": s.case["name"], "erosion_version": __version__, "summary_version": analysis.SUMMARY_VERSION,
        "model": "rigid-plastic",
        "flow_pressure": s.P, "friction": s.mu,
        "n_steps": r.n_steps, "n_rejected_steps": r.n_rejected, "t_end": float(h["time"][-1]),
        "wall_time_s": r.wall, "stop_reason": r.stop_reason, "grid_spacing": surf.dx,
        "rebound_speed": float(v_r),
        "rebound_angle_deg": float(np.degrees(np.arctan2(b[3], direction * b[2]))),
        "rebound_omega": float(direction * b[5]),
        "rebound_velocity": [float(b[2]), float(b[3])],
        "energy_loss": float(1.0 - e_r / e_i),
        "particle_energy_initial_per_thickness": float(e_i),
        "particle_energy_final_per_thickness": float(e_r),
        "plastic_work_per_thickness": float(plastic),
        "friction_work_per_thickness": r.friction_work,
        "energy_balance_error": float((e_i - e_r - plastic - r.friction_work) / e_i),
        "crater_depth": float(max(m["crater_depth"], -r.deepest)),
        "crater_length": m["crater_length"], "crater_area": m["crater_area"],
        "crater_volume": m["crater_area"] * bt, "craters": m["craters"],
        "overhang_area": surf.overhang_area(),
        "swept_area_integral": r.cut_area,
        "contact_episodes": len(hits),
        "impacts": hits,
        "contact_intervals": [[float(a), float(c)] for a, c in eps],
        "rake_angle_deg": float(s.descriptors.rake_deg), "angularity_deg": float(s.descriptors.angularity_deg),
        "offset_angle_deg": float(s.descriptors.offset_deg), "impacting_vertex": int(s.descriptors.vertex),
        "particle_mass": float(s.mass * bt), "particle_inertia": float(s.inertia * bt), "thickness": bt,
    }
    out["mechanism"] = classify(out, radius=float(np.hypot(s.verts[:, 0], s.verts[:, 1]).max()), speed=v_i)
    return out


def classify(r: dict, radius: float, speed: float) -> str:
    """Mechanism of a rigid-plastic impact, from the rotation (Hutchings 1977, square plates).

    There are no lips and no chips in this model (docs/rigid-plastic.md), so the
    SPH's rules (analysis.classify) reduce to the sense of rotation:
    prying-off (backward, rebound angle > 90 deg), cutting-II (backward: the
    particle machines), cutting-I (forward: it rolls over and indents),
    ploughing (no rotation, |omega| R < 1e-3 V, or at rest in the target).
    """
    w = r["rebound_omega"]
    if abs(w) * radius < 1e-3 * speed or r["rebound_speed"] < 1e-3 * speed:
        return "ploughing"
    if w > 0 and r["rebound_angle_deg"] > 90:
        return "prying-off"
    return "cutting-II" if w > 0 else "cutting-I"


#: the case keys the rigid-plastic model reads (besides [particle], [impact] and [rigid_plastic])
READS = ("target.material", "target.length_mm", "contact.friction")
#: keys of [particle] and [impact] only the SPH reads
SPH_ONLY = ("particle.boundary_spacing_mm", "particle.corner_radius_mm")
MODELS = ("sph", "rigid-plastic")


def check_keys(case: dict, model: str, sets=()) -> None:
    """A key the chosen model would ignore is an error.

    model "sph": [rigid_plastic] must keep its defaults; "rigid-plastic": a --set
    key (sets) must be one it reads (a case file may hold SPH keys: the same file
    runs both models); "both": anything goes.
    """
    from ..case import SCHEMA

    if model not in (*MODELS, "both"):
        raise CaseError(f"--model {model!r}: allowed values are {', '.join(MODELS)}" + ("" if not sets else ", both"))
    if model == "sph":
        for k, spec in SCHEMA["rigid_plastic"].items():
            if case["rigid_plastic"][k] != spec[1]:
                raise CaseError(f"rigid_plastic.{k} = {case['rigid_plastic'][k]!r} is read by the rigid-plastic "
                                "model only: run with --model rigid-plastic (or both), or remove the key")
    elif model == "rigid-plastic":
        for k in sets:
            t = k.split(".")[0]
            if k in SPH_ONLY or (t not in ("particle", "impact", "rigid_plastic", "ensemble", "name", "description")
                                 and k not in READS):
                raise CaseError(f"--set {k}: the rigid-plastic model does not read this key (it reads [particle], "
                                f"[impact], [rigid_plastic], {', '.join(READS)})")


def print_summary(s: dict, out) -> None:
    print(f"{s['case']} (rigid-plastic, P = {s['flow_pressure'] / 1e6:.0f} MPa): {s['n_steps']} steps "
          f"({s['n_rejected_steps']} rejected) to t = {s['t_end'] * 1e6:.2f} us, wall {s['wall_time_s']:.2f} s; "
          f"{s['stop_reason']}")
    print(f"  impact: rake {s['rake_angle_deg']:.1f} deg, angularity {s['angularity_deg']:.1f} deg, "
          f"offset {s['offset_angle_deg']:.1f} deg")
    print(f"  rebound: {s['rebound_speed']:.2f} m/s at {s['rebound_angle_deg']:.1f} deg, omega "
          f"{s['rebound_omega']:.0f} rad/s ({'backward' if s['rebound_omega'] > 0 else 'forward'}), energy loss "
          f"{s['energy_loss']:.3f} (balance error {s['energy_balance_error']:.1e})")
    print(f"  crater: depth {s['crater_depth'] * 1e3:.4f} mm, length {s['crater_length'] * 1e3:.3f} mm, area "
          f"{s['crater_area'] * 1e6:.4f} mm^2, impacts {s['contact_episodes']}, mechanism {s['mechanism']}")
    print(f"results in {out}")


def run_case(case: dict, out=None, figures: bool = True, engine: str = "fortran") -> dict:
    """Run a resolved case with the rigid-plastic model; write summary.json, rigid_plastic.npz, figures."""
    s = setup(case)
    r = run(s, engine)
    summ = summary(s, r)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with io.atomic_path(out / "rigid_plastic.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, surface_x=r.surface.x, surface_y=r.surface.s, vertices_body_frame=s.verts,
                         **{f"hist_{k}": v for k, v in r.hist.items()})
        io.write_json(out / "summary.json", summ)
        if figures:
            from ..plots import rigidplastic as rigidplastic_plots

            rigidplastic_plots.case_figures(out, s.verts, r.hist, r.surface.x, r.surface.s, summ)
    return summ
