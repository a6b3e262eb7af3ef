"""The pair correction that makes a graded lattice zeroth-order consistent (docs/model.md).

The SPH momentum equation of the target, a_i = sum_j m_j A_ij grad_i W_ij, gives
node i under a uniform stress sigma the force 2 V_i sigma r_i, with

    r_i = sum_j V_j grad_i W_ij(h_ij),   V_j = m_j / rho_j.

On a uniform square lattice r_i vanishes wherever the kernel support is full
(by symmetry). At a level jump of a graded lattice it does not (|r_i| h_i up to
0.09 at a 2:1 jump), so a uniform pre-stress pushes the nodes there.

The correction changes the kernel gradient of each pair to

    g_ij = grad_i W_ij + W_ij ((x_i - x_j) . (c_i - c_j)) (x_i - x_j)

with one vector c_i per node, set once on the initial lattice. The added term
is radial and antisymmetric in i, j (g_ji = -g_ij), so every pair force stays
equal and opposite and central: linear momentum is kept exactly, and angular
momentum too where the stress is a pressure, as without the correction. The
c_i solve

    sum_j V_j g_ij = 0    for every node whose kernel support lies inside the block,

with c_i = 0 at the nodes near the block's sides and bottom. The nodes under the free
surface (whose support the surface cuts) keep their residual, the surface's, unchanged:
sum_j V_j (g_ij - grad_i W_ij) = 0 there (``keep``). Multiplied by V_i these are the
equations of a weighted, symmetric positive definite "Laplacian" of the 2-vectors c,
sum_j V_i V_j W_ij (x_i - x_j)(x_i - x_j)^T (c_i - c_j) = V_i (target_i - r_i), solved
here by conjugate gradients. Of the corrections of this form it is the one of least
weighted norm (the c_i are the Lagrange multipliers of min sum_ij mu_ij^2 / (V_i V_j W_ij)
under the constraints), so it is largest at the jumps; on a uniform lattice every c_i is
zero (r = 0). It does not vanish away from the jumps: c varies smoothly there, and the
pair gradients change by a few 1e-3 (measured on the study case at 2.5 um: the first
moment sum_j V_j (x_j - x_i) (x) g_ij changes by at most 6.4e-4 over the crater, 6e-2 at
the jumps). Keeping the surface rows, rather than holding c = 0 there, is what keeps it
that small at the surface (3.1e-3 with c = 0 under the surface).

The core applies g_ij in the velocity gradient and in the momentum equation (its
first pair pass computes g_ij and keeps it for the second; the energy equation
reuses the pair forces, so the internal work still cancels exactly); with all c_i
zero it runs its uncorrected arithmetic unchanged.
"""

from __future__ import annotations

import numpy as np

from .. import core

#: kernel support radius in units of h, per kernel code (sph_kernels kernel_support)
SUPPORT = {1: 2.0, 2: 3.0, 3: 3.0}


class _Pairs:
    """The pairs i < j of a 2-D node set with their W_ij, (dW/dr)/r and separations x_i - x_j."""

    def __init__(self, x: np.ndarray, h: np.ndarray, skf: int):
        self.n = x.shape[1]
        pairs = core.neighbour_pairs(x, h, SUPPORT[skf])
        self.i, self.j = pairs[:, 0], pairs[:, 1]
        self.dx = x[:, self.i] - x[:, self.j]
        r = np.hypot(self.dx[0], self.dx[1])
        hij = 0.5 * (h[self.i] + h[self.j])
        w1, dw1 = core.kernel(skf, 2, r / hij, 1.0)  # the core's kernel at h = 1; in 2D W(r, h) = W(r/h, 1)/h^2
        self.w = w1 / hij**2
        self.g = np.where(r > 0, dw1 / hij**3 / np.where(r > 0, r, 1.0), 0.0)

    def to_nodes(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(2, n): the pair vectors a (2, npairs) summed into node i and b into node j."""
        return np.stack([np.bincount(self.i, a[c], minlength=self.n) + np.bincount(self.j, b[c], minlength=self.n)
                         for c in range(2)])

    def gradient(self, gcor: np.ndarray | None) -> np.ndarray:
        """(npairs,): the scalar s_ij of the corrected gradient g_ij = s_ij (x_i - x_j)."""
        if gcor is None:
            return self.g
        dc = gcor[:, self.i] - gcor[:, self.j]
        return self.g + self.w * (self.dx[0] * dc[0] + self.dx[1] * dc[1])


def residual(x: np.ndarray, h: np.ndarray, vol: np.ndarray, gcor: np.ndarray | None = None,
             skf: int = 1) -> np.ndarray:
    """(2, n): sum_j V_j g_ij, the force per unit uniform stress and volume (with the correction gcor, if given)."""
    p = _Pairs(x, h, skf)
    gd = p.gradient(gcor) * p.dx
    return p.to_nodes(vol[p.j] * gd, -vol[p.i] * gd)


def full_support(x: np.ndarray, h: np.ndarray, box, skf: int = 1) -> np.ndarray:
    """Nodes whose kernel support (the disc of radius kappa h_i) lies inside box (x0, x1, y0, y1)."""
    x0, x1, y0, y1 = box
    dist = np.minimum.reduce([x[0] - x0, x1 - x[0], x[1] - y0, y1 - x[1]])
    return dist >= SUPPORT[skf] * h


#: below this |r_i| h_i at every free node the lattice is taken as consistent (round-off of a uniform lattice)
ROUND_OFF = 1e-12


def pair_correction(x: np.ndarray, h: np.ndarray, vol: np.ndarray, free: np.ndarray, skf: int = 1,
                    tol: float = 1e-14, maxit: int = 20000, keep: np.ndarray | None = None,
                    direct: bool = True) -> np.ndarray:
    """The node vectors c (2, n) of the module's docstring: zero outside ``free`` and ``keep``; with
    them sum_j V_j g_ij = 0 at the free nodes and is unchanged at the ``keep`` nodes (to tol relative
    to the uncorrected residual). All zero when the uncorrected residual is round-off at the free
    nodes (|r_i| h_i < ROUND_OFF: a uniform lattice). The system is solved directly (sparse LU)
    where that meets tol, else (or with direct=False) by preconditioned conjugate gradients of at
    most maxit iterations."""
    p = _Pairs(x, h, skf)
    n = p.n
    free = np.asarray(free, dtype=bool)
    gd = p.g * p.dx
    r0 = p.to_nodes(vol[p.j] * gd, -vol[p.i] * gd)
    rhs = -(vol * r0) * free
    gcor = np.zeros((2, n))
    if not np.any(free) or np.abs(r0 * h)[:, free].max() < ROUND_OFF:
        return gcor
    wv = vol[p.i] * vol[p.j] * p.w
    if keep is not None:  # rows whose residual the correction leaves as it is (rhs 0)
        free = free | np.asarray(keep, dtype=bool)
    scale = np.abs(rhs).max()
    dxx, dxy, dyy = p.dx[0] ** 2, p.dx[0] * p.dx[1], p.dx[1] ** 2

    # sum_j V_i V_j W_ij dx dx^T (c_i - c_j) on the free nodes, as one sparse matrix over
    # (c_x, c_y) of all nodes (rows and columns of the other nodes zero): assembled once, so
    # that each iteration is one compiled product (numpy's pair loop cost 6 ms per iteration
    # at 10,000 nodes, and the solve takes some hundreds)
    from scipy import sparse

    rows, cols, vals = [], [], []
    for ra, cb, m in ((0, 0, dxx), (0, 1, dxy), (1, 0, dxy), (1, 1, dyy)):
        mv = wv * m
        for ri, ci, sign in ((p.i, p.i, 1.0), (p.i, p.j, -1.0), (p.j, p.i, -1.0), (p.j, p.j, 1.0)):
            rows.append(ra * n + ri)
            cols.append(cb * n + ci)
            vals.append(sign * mv)
    mask = np.concatenate([free, free]).astype(float)
    vals = np.concatenate(vals) * mask[np.concatenate(rows)] * mask[np.concatenate(cols)]
    amat = sparse.csr_matrix((vals, (np.concatenate(rows), np.concatenate(cols))), shape=(2 * n, 2 * n))

    def apply(c):
        return (amat @ c.reshape(-1)).reshape(2, n)

    # A direct solve on the free rows first (the matrix is symmetric positive definite there
    # when the nodes of zero correction pin every free region); kept when it meets the
    # tolerance, else the conjugate gradients below
    from scipy.sparse.linalg import splu

    if direct:
        dof = np.flatnonzero(mask)
        sol = np.zeros(2 * n)
        try:
            sol[dof] = splu(amat[dof][:, dof].tocsc(), permc_spec="MMD_AT_PLUS_A").solve(rhs.reshape(-1)[dof])
        except RuntimeError:  # singular: a free region that no node of zero correction pins
            sol[:] = np.nan
        sol = sol.reshape(2, n)
        if np.all(np.isfinite(sol)) and np.abs(rhs - apply(sol)).max() <= tol * np.abs(rhs).max():
            return sol * free

    # Jacobi (2 x 2 block) preconditioner: the inverse of sum_j V_i V_j W_ij dx dx^T per node
    d = np.stack([np.bincount(p.i, wv * a, minlength=n) + np.bincount(p.j, wv * a, minlength=n)
                  for a in (dxx, dxy, dyy)])
    det = np.where(free, d[0] * d[2] - d[1] ** 2, 1.0)

    def precond(r):
        return np.stack([d[2] * r[0] - d[1] * r[1], d[0] * r[1] - d[1] * r[0]]) / det * free

    res = rhs.copy()
    z = precond(res)
    q = z.copy()
    rz = np.sum(res * z)
    for _ in range(maxit):
        aq = apply(q)
        alpha = rz / np.sum(q * aq)
        gcor += alpha * q
        res -= alpha * aq
        if np.abs(res).max() <= tol * scale:
            break
        z = precond(res)
        rz_new = np.sum(res * z)
        q = z + (rz_new / rz) * q
        rz = rz_new
    else:
        raise RuntimeError(f"pair_correction: conjugate gradients did not converge in {maxit} iterations")
    return gcor * free
