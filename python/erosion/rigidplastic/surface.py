"""The rigid-plastic model's target: its material near the surface y = 0 held by columns on a
uniform grid, each swept (its material removed) over one interval (erosion.rigidplastic.model)."""

from __future__ import annotations

import math

import numpy as np

from ..case import CaseError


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
