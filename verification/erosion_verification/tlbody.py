"""The kinematics of the total-Lagrangian SPH bar (erosion_verification.tlsph): the kernel, the
pairs of the lattice and those a failed particle's cell cuts, the body (TLBody: the corrected
deformation gradient, the internal and hourglass forces), and its arrays in the layout of the
core's fused step."""

from __future__ import annotations

import numpy as np

from . import fcore


def cubic_spline(r: np.ndarray, h: float):
    """The 2D cubic-spline kernel W(r, h) and dW/dr (support 2 h), the core's skf = 1."""
    q = r / h
    s = 10.0 / (7.0 * np.pi * h * h)
    w = np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0)) * s
    dw = np.where(q < 1.0, -3.0 * q + 2.25 * q**2, np.where(q < 2.0, -0.75 * (2.0 - q) ** 2, 0.0)) * s / h
    return w, dw


def lattice_pairs(col: np.ndarray, row: np.ndarray, reach: float, X: np.ndarray | None = None,
                  radius: float = 0.0, col_reach: int = 0):
    """The pairs (i, j), each once, of particles on a square lattice (integer columns and rows)
    less than reach lattice spacings apart; with X (a lattice mapped onto other positions), the
    pairs up to col_reach columns and reach rows apart that are less than radius apart in X."""
    ncol, nrow = int(col.max()) + 1, int(row.max()) + 1
    grid = np.full((ncol, nrow), -1, dtype=np.int64)
    grid[col, row] = np.arange(col.size)
    k = int(np.ceil(reach))
    kc = max(k, col_reach) if X is not None else k
    pi, pj = [], []
    for dj in range(0, k + 1):
        for di in range(-kc, kc + 1):
            if (dj == 0 and di <= 0) or (X is None and di * di + dj * dj >= reach * reach) or abs(dj) >= reach:
                continue
            c, r = col + di, row + dj
            ok = (c >= 0) & (c < ncol) & (r < nrow)
            j = np.full(col.size, -1, dtype=np.int64)
            j[ok] = grid[c[ok], r[ok]]
            keep = j >= 0
            if X is not None:
                keep[keep] = ((X[:, j[keep]] - X[:, keep]) ** 2).sum(axis=0) < radius * radius
            pi.append(np.flatnonzero(keep))
            pj.append(j[keep])
    return np.concatenate(pi), np.concatenate(pj)


def crossing_pairs(X: np.ndarray, half: np.ndarray, pi: np.ndarray, pj: np.ndarray, k: int,
                   longest: float | None = None) -> np.ndarray:
    """The pairs (i, j) whose reference segment X_i X_j meets particle k's reference cell, the closed
    rectangle X_k +- half[:, k] (its corners included, so that a crack of failed cells that touch
    only at their corners is closed too; a pair with k at one end meets it). A boolean mask. longest:
    the longest pair's length, if the caller has it."""
    lo, hi = X[:, k] - half[:, k] * (1.0 + 1e-9), X[:, k] + half[:, k] * (1.0 + 1e-9)
    if longest is None:
        longest = float(np.sqrt(((X[:, pj] - X[:, pi]) ** 2).sum(axis=0)).max())
    reach = longest + float(np.abs(half[:, k]).sum())
    near = np.flatnonzero(((X[:, pi] - X[:, [k]]) ** 2).sum(axis=0) <= reach * reach)
    p0, dv = X[:, pi[near]], X[:, pj[near]] - X[:, pi[near]]
    tmin, tmax = np.zeros(near.size), np.ones(near.size)
    for a in range(2):  # the segment p0 + t dv, 0 <= t <= 1, clipped to the slab lo_a <= x_a <= hi_a
        flat = dv[a] == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo[a] - p0[a]) / dv[a], (hi[a] - p0[a]) / dv[a]
        inside = (p0[a] >= lo[a]) & (p0[a] <= hi[a])
        tmin = np.maximum(tmin, np.where(flat, np.where(inside, 0.0, 2.0), np.minimum(t1, t2)))
        tmax = np.minimum(tmax, np.where(flat, np.where(inside, 1.0, -1.0), np.maximum(t1, t2)))
    out = np.zeros(pi.size, dtype=bool)
    out[near] = tmin <= tmax
    return out


def _inv(a: np.ndarray):
    det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    inv = np.empty_like(a)
    inv[:, 0, 0], inv[:, 1, 1] = a[:, 1, 1] / det, a[:, 0, 0] / det
    inv[:, 0, 1], inv[:, 1, 0] = -a[:, 0, 1] / det, -a[:, 1, 0] / det
    return inv, det


class TLBody:
    """The kinematics of a total-Lagrangian SPH body: reference positions X (2, n), volumes vol,
    pairs (i, j), kernel smoothing length h."""

    def __init__(self, X: np.ndarray, vol: np.ndarray, i: np.ndarray, j: np.ndarray, h: float,
                 backend: str = "fortran", detach: float | None = None):
        if backend not in ("fortran", "numpy"):
            raise ValueError(f"backend {backend!r}: 'fortran' (the core's pair sums) or 'numpy'")
        self.X, self.vol, self.i, self.j, self.n, self.backend = X, vol, i, j, X.shape[1], backend
        n = self.n
        self.dX = X[:, j] - X[:, i]
        self.r0 = np.sqrt((self.dX**2).sum(axis=0))
        self.w0, dw = cubic_spline(self.r0, h)
        self.g = dw * self.dX / self.r0  # grad of W(|X_j - X_i|) with respect to X_j
        if backend == "numpy":  # one bincount for each sum over the pairs: the (2, 2) components of
            # particle i's (j's) sum at the indices i + k n (j + k n), k = 2 a + b
            self._idx4 = np.concatenate([np.concatenate([i + k * n, j + k * n]) for k in range(4)])
            self._gw = [np.concatenate([vol[j] * self.g[b], vol[i] * self.g[b]]) for b in range(2)]
            self._idx2 = np.concatenate([np.concatenate([i + k * n, j + k * n]) for k in range(2)])
        self.vv = vol[i] * vol[j]
        # the core's arguments, once: 1-based int32 pairs, Fortran-ordered arrays
        self._f = {"pi": np.asfortranarray(i + 1, dtype=np.int32), "pj": np.asfortranarray(j + 1, dtype=np.int32),
                   "g": np.asfortranarray(self.g), "dX": np.asfortranarray(self.dX),
                   "vol": np.asfortranarray(vol, dtype=np.float64), "x": np.zeros((2, n), order="F"),
                   "b": np.zeros((2, 2, n), order="F"), "coef": np.zeros(i.size)}
        lmat = self.gradient_sum(X)
        det = lmat[:, 0, 0] * lmat[:, 1, 1] - lmat[:, 0, 1] * lmat[:, 1, 0]
        norm2 = (lmat**2).sum(axis=(1, 2))
        smin = np.sqrt(np.maximum(0.5 * (norm2 - np.sqrt(np.maximum(norm2**2 - 4.0 * det**2, 0.0))), 0.0))
        self.smin = smin  # L's smaller singular value: how well the particle's pairs support it
        if detach is None and np.any(det <= 0):
            raise ValueError("a particle has too few neighbours for the kernel correction")
        # with detach: a particle with smin below it is weak (too few neighbours, or all to one side):
        # its L^-1 is 0, so it has no F and takes no part in the sums
        self.weak = smin < detach if detach is not None else np.zeros(n, dtype=bool)
        lmat[self.weak] = np.eye(2)
        self.linv, _ = _inv(lmat)
        self.linv[self.weak] = 0.0
        self.linv_t = np.ascontiguousarray(np.transpose(self.linv, (0, 2, 1)))

    def gradient_sum(self, q: np.ndarray) -> np.ndarray:
        """sum_j V_j (q_j - q_i) (x) g_ij for a field q (2, n): (n, 2, 2)."""
        if self.backend == "fortran":
            a = self._f
            out, _, _ = fcore.tl_pairs(1, a["pi"], a["pj"], a["dX"], a["g"], a["vol"], np.asfortranarray(q), a["b"],
                                      a["coef"])
            return out.transpose(2, 0, 1)
        dq = q[:, self.j] - q[:, self.i]
        dq2 = np.concatenate([dq, dq], axis=1)
        w = np.concatenate([dq2[a] * self._gw[b] for a in range(2) for b in range(2)])
        return np.bincount(self._idx4, weights=w, minlength=4 * self.n).reshape(2, 2, self.n).transpose(2, 0, 1)

    def _pair_forces(self, fp: np.ndarray) -> np.ndarray:
        """fp (2, npairs) on each pair's i, -fp on its j, summed: (2, n)."""
        w = np.concatenate([np.concatenate([fp[k], -fp[k]]) for k in range(2)])
        return np.bincount(self._idx2, weights=w, minlength=2 * self.n).reshape(2, self.n)

    def deformation_gradient(self, x: np.ndarray) -> np.ndarray:
        return self.gradient_sum(x) @ self.linv

    def forces(self, piola: np.ndarray) -> np.ndarray:
        """The internal forces (2, n) of the first Piola-Kirchhoff stresses piola (n, 2, 2)."""
        b = piola @ self.linv_t
        if self.backend == "fortran":
            a = self._f
            return fcore.tl_pairs(2, a["pi"], a["pj"], a["dX"], a["g"], a["vol"], a["x"], _fortran22(b), a["coef"])[1]
        bi, bj = b[self.i], b[self.j]
        g = self.g
        fp = np.stack([(bi[:, a, 0] + bj[:, a, 0]) * g[0] + (bi[:, a, 1] + bj[:, a, 1]) * g[1] for a in range(2)])
        return self._pair_forces(fp * self.vv)

    def hourglass(self, x: np.ndarray, F: np.ndarray, stiffness: float, v=None, fdot=None, damping: float = 0.0):
        """The hourglass control (2, n) at positions x: a stiffness on the part of each pair's
        separation that the mean of its two particles' F does not predict (stiffness = alpha E), and
        with damping > 0 (beta rho0 c_l) a damping of that part's rate (from the velocities v and
        dF/dt fdot, the pair's length r0 times damping for the stiffness); and the stiffness's
        energy (sum over the pairs of c delta^2 / 2)."""
        geo = self.vv * self.w0 / self.r0**2
        f, energy = self._penalty(x, x, F, stiffness * geo)
        if damping > 0:
            f = f + self._penalty(x, v, fdot, damping * self.r0 * geo)[0]
        return f, energy

    def _penalty(self, x, u, G, c):
        if self.backend == "fortran":
            a = self._f
            _, f, energy = fcore.tl_pairs(3, a["pi"], a["pj"], a["dX"], a["g"], a["vol"], np.asfortranarray(x),
                                         _fortran22(G), np.asfortranarray(c), u=np.asfortranarray(u))
            return f, energy
        dx = x[:, self.j] - x[:, self.i]
        e = dx / np.sqrt((dx**2).sum(axis=0))
        pred = 0.5 * np.einsum("pab,bp->ap", G[self.i] + G[self.j], self.dX)
        delta = ((pred - (u[:, self.j] - u[:, self.i])) * e).sum(axis=0)
        return self._pair_forces(-c * delta * e), float((0.5 * c * delta**2).sum())  # -c delta e on i


def _fortran22(a: np.ndarray) -> np.ndarray:
    """(n, 2, 2) matrices as the core's (2, 2, n) Fortran-ordered array."""
    return np.asfortranarray(a.transpose(1, 2, 0))


def _fused_args(body: TLBody, stiffness: float, damping: float) -> dict:
    """The fused step's arguments of a body: its pairs and kernel gradients (TLBody's), L^-1 in the
    core's layout, and each pair's hourglass stiffness and damping coefficients (TLBody.hourglass's)."""
    geo = body.vv * body.w0 / body.r0**2
    o = np.lexsort((body.j, body.i))  # the pairs in the order of their particles: each particle's terms
    # are then near each other in memory (the lattice's lists go by offset, over the whole bar)
    f = body._f
    ptr, ent = pairs_by_particle(body.n, body.i[o], body.j[o])
    pairs = (np.asfortranarray(f["pi"][o]), np.asfortranarray(f["pj"][o]), ptr, ent, np.asfortranarray(f["g"][:, o]),
             f["vol"])  # the core's (pi, pj, ptr, ent, g, vol)
    return dict(pairs=pairs, dX=np.asfortranarray(f["dX"][:, o]), linv=_fortran22(body.linv),
                stiff=np.asfortranarray(stiffness * geo[o]), damp=np.asfortranarray(damping * (body.r0 * geo)[o]),
                work=fcore.tl_step_work(body.n, body.i.size))


def pairs_by_particle(n: int, i: np.ndarray, j: np.ndarray):
    """The pairs (i, j) (0-based) listed by particle, as the core's fused step takes them: ent[ptr[a] -
    1:ptr[a + 1] - 1] are particle a's entries, +(k + 1) where a is pair k's first particle and -(k + 1)
    where it is its second, in the order of k (first the pairs where a is first); int32, 1-based."""
    ends = np.concatenate([i, j])
    k = np.arange(1, i.size + 1, dtype=np.int64)
    ent = np.concatenate([k, -k])[np.argsort(ends, kind="stable")]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(ends, minlength=n))]) + 1
    return ptr.astype(np.int32), ent.astype(np.int32)


def _cut(X, vol, pi, pj, alive, loose, new, half, h, backend, detach) -> TLBody:
    """Cut the newly failed particles `new` loose, with the pairs that meet their cells (alive and
    loose updated in place), then every particle left with L's smaller singular value below detach;
    the body of the pairs left."""
    longest = float(np.sqrt(((X[:, pj] - X[:, pi]) ** 2).sum(axis=0)).max())
    for k in np.flatnonzero(new):
        alive &= ~crossing_pairs(X, half, pi, pj, int(k), longest)
    loose |= new
    while True:
        body = TLBody(X, vol, pi[alive], pj[alive], h, backend, detach)
        weak = body.weak & ~loose
        if not np.any(weak):
            return body
        loose |= weak
        alive &= ~(loose[pi] | loose[pj])
