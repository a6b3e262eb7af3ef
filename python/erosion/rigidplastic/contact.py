"""The contact tractions of the rigid-plastic model: the flow pressure and friction on the
elements of the particle's outline that lie in the target's material and move into it, per
edge exactly (erosion.rigidplastic.model)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .surface import Surface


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
