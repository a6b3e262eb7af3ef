"""Graded target lattices: the finest spacing only where the particle can reach.

A graded block is a quadtree tiling of the target [-L/2, L/2] x [-H, 0] by
square cells of sizes d, 2d, 4d, ... (levels 0, 1, 2, ...), one node at each
cell centre, with mass rho0 x cell area: the cells tile the block exactly, so
sum m = rho0 L H. Level 0 (the spacing d of ``target.spacing_mm``) fills a
surface zone (x0 <= x <= x1, -D <= y <= 0). Outside it the level grows by
one per band: a cell may be of level l when its distance (Chebyshev, in
units of d) to the fine zone is at least T_l, with T_1 = 0 and
T_(l+1) = T_l + (band + 1) 2^l, so every band is more than ``band`` of its
own spacings thick and the level jumps stay apart by several kernel supports.
Cells that straddle the block's right or bottom edge (L or H not a multiple
of the coarsest spacing) are split, and a final pass splits any cell beside
one more than one level finer (2:1 balance, diagonal neighbours included).

h follows the local spacing: h_i = h_factor * dbar_i, where dbar_i is the
mean cell size over a disc of radius 2 d_i about the node (sampled on a grid
of d_i/2). Away from a jump dbar_i = d_i exactly; across a jump h ramps over
a few fine spacings instead of doubling between neighbours (Zhang, Rezavand
& Hu 2020 smooth their spacing field in the same spirit; SPHinXsys
``SmoothedSpacing``).

``fine_zone`` derives the zone from the impact: the normal impact energy
per thickness E_n = m v_n^2 / 2 pressed against a hardness 3 sigma_flow
(sigma_flow = Johnson-Cook A + B, the flow stress at unit plastic strain)
over a contact about twice as wide as deep gives the depth scale
delta = sqrt(E_n / (3 sigma_flow)); the contact lasts about 2 delta / v_n,
over which the impacting vertex slides 2 delta v_t / v_n. The zone covers that
slide and the particle's own extent along x at the start (a particle that
rotates may come down with another corner, as the default case's rhombus
does 4 mm behind its first), with a margin of 2 delta + 12 d on each side, and
is 3 delta + 12 d deep (12 d: three coarse kernel supports beyond the
plastic zone).
It is an estimate; ``target.fine_x_mm`` and ``target.fine_depth_mm`` set the
zone explicitly.

``target_block`` is the uniform target (one spacing d everywhere) of the
impact cases and of the solid verification cases.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import consistency, solid

#: radius of the disc over which h is averaged, in local spacings
H_SMOOTH_RADIUS = 2.0
#: the margin of the derived fine zone beyond the crater estimate, in fine spacings
MARGIN_SPACINGS = 12


@dataclass
class Layout:
    """A graded lattice in whole fine spacings (d-units), top-left corner at (-L/2, 0)."""

    nx: int                 # block length / d
    ny: int                 # block depth / d
    levels: int             # number of spacings d .. d 2^(levels-1)
    band: int
    zone: tuple             # fine zone (ix0, ix1, jz): columns ix0..ix1-1, rows 0..jz-1 from the top
    cells: np.ndarray       # (n, 3) int: level l, column i, row j (in cells of size 2^l, rows from the top)


def auto_levels(length: float, depth: float, d: float, cap: int = 6) -> int:
    """The most levels whose coarsest spacing is at most min(L, H)/6 (at least 1, at most cap)."""
    k = 1
    while k < cap and d * 2**k <= min(length, depth) / 6.0 * (1 + 1e-12):
        k += 1
    return k


def _threshold(levels: int, band: int) -> np.ndarray:
    """T_l (d-units) for l = 0 .. levels: the distance from the fine zone from which level l may start."""
    t = np.zeros(levels + 1, dtype=np.int64)
    for lev in range(1, levels + 1):
        t[lev] = 0 if lev == 1 else t[lev - 1] + (band + 1) * 2 ** (lev - 1)
    return t


def layout(nx: int, ny: int, zone: tuple, levels: int, band: int) -> Layout:
    """The quadtree cells of a block of nx x ny fine cells with the fine zone given in d-units."""
    if levels < 1:
        raise ValueError(f"levels = {levels}: must be >= 1")
    ix0, ix1, jz = zone
    thr = _threshold(levels, band)

    def allowed(lev, i, j):
        s = 1 << lev
        x0, x1, y0 = i * s, (i + 1) * s, j * s
        if x1 > ix0 and x0 < ix1 and y0 < jz:
            return 0
        dist = max(0, ix0 - x1, x0 - ix1, y0 - jz)
        return int(np.searchsorted(thr[1:], dist, side="right"))  # the largest l >= 1 with T_l <= dist

    top = levels - 1
    cells = set()
    stack = [(top, i, j) for i in range(-(-nx // (1 << top))) for j in range(-(-ny // (1 << top)))]
    while stack:
        lev, i, j = stack.pop()
        s = 1 << lev
        if i * s >= nx or j * s >= ny:
            continue
        inside = (i + 1) * s <= nx and (j + 1) * s <= ny
        if lev == 0 or (inside and min(allowed(lev, i, j), top) >= lev):
            cells.add((lev, i, j))
        else:
            stack += [(lev - 1, 2 * i + a, 2 * j + b) for a in (0, 1) for b in (0, 1)]
    # 2:1 balance: split any cell with a neighbour (edges and corners) more than one level finer
    while True:
        lmap = level_map(nx, ny, cells)
        split = []
        for lev, i, j in cells:
            if lev < 2:
                continue
            s = 1 << lev
            a0, a1 = max(i * s - 1, 0), min((i + 1) * s + 1, nx)
            b0, b1 = max(j * s - 1, 0), min((j + 1) * s + 1, ny)
            if lmap[a0:a1, b0:b1].min() < lev - 1:
                split.append((lev, i, j))
        if not split:
            break
        for lev, i, j in split:
            cells.discard((lev, i, j))
            cells.update((lev - 1, 2 * i + a, 2 * j + b) for a in (0, 1) for b in (0, 1))
    arr = np.array(sorted(cells), dtype=np.int64).reshape(-1, 3)
    return Layout(nx, ny, levels, band, (ix0, ix1, jz), arr)


def level_map(nx: int, ny: int, cells) -> np.ndarray:
    """(nx, ny) int array: the level of the cell covering each fine cell (column, row from the top)."""
    lmap = np.full((nx, ny), -1, dtype=np.int64)
    for lev, i, j in cells:
        s = 1 << lev
        lmap[i * s:(i + 1) * s, j * s:(j + 1) * s] = lev
    return lmap


def smoothed_spacing(lay: Layout, xc: np.ndarray, yc: np.ndarray, dloc: np.ndarray) -> np.ndarray:
    """Mean cell size (d-units) over a disc of radius H_SMOOTH_RADIUS d_i about each node (d-units in, out).

    xc, yc: node centre in d-units from the top-left corner (y downwards); dloc: the node's own cell size.
    Exactly dloc where the disc sees one level only.
    """
    lmap = level_map(lay.nx, lay.ny, map(tuple, lay.cells))
    g = np.arange(-H_SMOOTH_RADIUS, H_SMOOTH_RADIUS + 1e-9, 0.5)
    ox, oy = np.meshgrid(g, g, indexing="ij")
    disc = ox**2 + oy**2 <= H_SMOOTH_RADIUS**2 + 1e-9
    ox, oy = ox[disc], oy[disc]
    px = xc[:, None] + dloc[:, None] * ox[None, :]
    py = yc[:, None] + dloc[:, None] * oy[None, :]
    ok = (px >= 0) & (px < lay.nx) & (py >= 0) & (py < lay.ny)
    ia = np.clip(np.floor(px).astype(np.int64), 0, lay.nx - 1)
    ib = np.clip(np.floor(py).astype(np.int64), 0, lay.ny - 1)
    size = np.where(ok, 2.0 ** lmap[ia, ib], 0.0)
    mean = size.sum(axis=1) / ok.sum(axis=1)
    lo = np.where(ok, size, np.inf).min(axis=1)
    hi = np.where(ok, size, -np.inf).max(axis=1)
    return np.where(lo == hi, dloc, mean)


def graded_block(cfg: solid.SolidConfig, length: float, depth: float, d: float, fine_x: tuple, fine_depth: float,
                 levels: int = 0, band: int = 6, h_over_d: float = 1.2, fixed_layers: int = 3,
                 fixed_sides: bool = True, correct: bool = True):
    """The graded target block under Y = 0, x in [-L/2, L/2]; returns (SolidState, local spacing (n,)).

    L and H are rounded to whole numbers of d as in the uniform block; the fine
    zone [fine_x[0], fine_x[1]] x [-fine_depth, 0] is widened to whole fine cells
    and clipped to the block. levels = 0 picks ``auto_levels``. The nodes within
    fixed_layers of their own spacing of the bottom (and of the sides when
    fixed_sides) are held fixed (itype 0). Nodes are ordered by x, then y.
    With correct (the default) the state carries the pair correction of erosion.model.consistency
    (st.gcor), so that sum_j V_j grad W_ij vanishes at every node with a full kernel support,
    and the nodes under the free surface keep their own sum.
    """
    nx, ny = max(int(round(length / d)), 1), max(int(round(depth / d)), 1)
    length, depth = nx * d, ny * d
    if levels <= 0:
        levels = auto_levels(length, depth, d)
    ix0 = int(np.clip(np.floor((fine_x[0] + length / 2) / d + 1e-9), 0, nx))
    ix1 = int(np.clip(np.ceil((fine_x[1] + length / 2) / d - 1e-9), 0, nx))
    jz = int(np.clip(np.ceil(fine_depth / d - 1e-9), 1, ny))
    if ix1 <= ix0:
        raise ValueError(f"the fine zone x = [{fine_x[0]}, {fine_x[1]}] m lies outside the target")
    lay = layout(nx, ny, (ix0, ix1, jz), levels, band)
    lev, ci, cj = lay.cells.T
    s = (1 << lev).astype(float)
    xu = (ci + 0.5) * s  # centre in d-units from the left edge
    yu = (cj + 0.5) * s  # and down from the top
    hbar = smoothed_spacing(lay, xu, yu, s)
    x = -length / 2 + d * xu
    y = -d * yu
    order = np.lexsort((y, x))
    x, y, s, hbar = x[order], y[order], s[order], hbar[order]
    spacing = d * s
    fixed = y < -depth + fixed_layers * spacing
    if fixed_sides:
        fixed |= np.abs(x) > length / 2 - fixed_layers * spacing
    n = x.size
    st = solid.SolidState(x=np.stack([x, y]), v=np.zeros((2, n)), mass=cfg.rho0 * spacing**2,
                          rho=np.full(n, cfg.rho0), h=h_over_d * d * hbar, itype=np.where(fixed, 0, 1),
                          t_ref=cfg.t_ref)
    if correct:
        free = consistency.full_support(st.x, st.h, (-length / 2, length / 2, -depth, 0.0), cfg.skf)
        top = consistency.full_support(st.x, st.h, (-length / 2, length / 2, -depth, np.inf), cfg.skf) & ~free
        st.gcor[...] = consistency.pair_correction(st.x, st.h, st.mass / st.rho, free, cfg.skf, keep=top)
    return st, spacing


def fine_zone(x_vertex: float, velocity, mass: float, cfg: solid.SolidConfig, d: float, extent=None) -> tuple:
    """The derived fine zone ((x0, x1), depth) [m] of an impact (the module's docstring).

    extent: (min, max) x of the particle's outline at the start (default: the vertex alone).
    """
    vx, vy = float(velocity[0]), float(velocity[1])
    vn, vt = abs(vy), abs(vx)
    hardness = 3.0 * (cfg.jc_a + (cfg.jc_b if cfg.strength == 1 else 0.0))
    delta = float(np.sqrt(0.5 * mass * vn**2 / hardness)) if vn > 0 else 0.0
    slide = 2.0 * delta * vt / vn if vn > 0 else 0.0
    margin = 2.0 * delta + MARGIN_SPACINGS * d
    lo, hi = extent if extent is not None else (x_vertex, x_vertex)
    if vx >= 0:
        x0, x1 = min(lo, x_vertex) - margin, max(hi, x_vertex + slide) + margin
    else:
        x0, x1 = min(lo, x_vertex - slide) - margin, max(hi, x_vertex) + margin
    return (x0, x1), 3.0 * delta + MARGIN_SPACINGS * d


def target_block(cfg: solid.SolidConfig, length: float, depth: float, d: float, h_over_d: float = 1.2,
                 fixed_layers: int = 3, fixed_sides: bool = True) -> solid.SolidState:
    """The target block: a lattice of spacing d under Y = 0, x in [-L/2, L/2].

    L and H are rounded to whole numbers of d (the top surface stays at Y = 0).

    The bottom layers (and the side layers when fixed_sides) are held fixed
    (itype 0); the top is free.
    """
    # whole numbers of nodes; the top stays at Y = 0 when L or H is not a multiple of d
    nx, ny = max(int(round(length / d)), 1), max(int(round(depth / d)), 1)
    length, depth = nx * d, ny * d
    x = solid.lattice(-length / 2, length / 2, -depth, 0.0, d)
    n = x.shape[1]
    fixed = x[1] < -depth + fixed_layers * d
    if fixed_sides:
        fixed |= np.abs(x[0]) > length / 2 - fixed_layers * d
    itype = np.where(fixed, 0, 1)
    return solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * d * d),
                            rho=np.full(n, cfg.rho0), h=np.full(n, h_over_d * d), itype=itype, t_ref=cfg.t_ref)
