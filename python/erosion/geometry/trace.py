"""A clean mask's outline and its corners (steps 2 and 3 of erosion.geometry.silhouette):
the marching-squares outline (:func:`trace_outline`), its simplification to corner vertices
(:func:`simplify`: Ramer-Douglas-Peucker and a clean-up) and the refinement of each corner
to the meeting point of lines fitted to its two edges."""

from __future__ import annotations

import math

import numpy as np

from .mask import SilhouetteError, _largest_filled, _skimage

#: vertices with an interior angle within this of 180 deg are dropped
COLLINEAR_DEG = 5.0


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _trace_dense(mask):
    """Closed CCW marching-squares outline (pixel-edge midpoints) of a clean mask.

    ``mask`` must be one 4-connected component without holes (as made by
    :func:`_largest_filled`).  One point per boundary pixel edge, in pixels,
    x right, y up, starting at the lowest (then leftmost) one.
    """
    _, measure = _skimage()
    m = np.asarray(mask, bool)
    h, w = m.shape
    pad = np.zeros((h + 2, w + 2))
    pad[1:-1, 1:-1] = m
    contours = measure.find_contours(pad, 0.5)
    if not contours:
        raise SilhouetteError("the mask is empty: no outline")
    if len(contours) > 1:
        raise SilhouetteError("the mask has several outlines (holes or pieces); clean it with load_mask")
    rc = contours[0][:-1]  # closed: the first point is repeated at the end
    # padded (row, column) -> x right, y up: pixel (r, c) has its centre at (c + 0.5, h - r - 0.5)
    p = np.stack([rc[:, 1] - 0.5, h + 0.5 - rc[:, 0]], axis=1)
    if np.unique(p, axis=0).shape[0] != p.shape[0]:
        raise SilhouetteError("the mask's outline touches itself (clean it with load_mask)")
    x, y = p[:, 0], p[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0.0:
        p = p[::-1]
    return np.roll(p, -int(np.lexsort((p[:, 0], p[:, 1]))[0]), axis=0)


def _drop_straight(points):
    """Remove points exactly on the line of their neighbours."""
    p = points
    while len(p) > 3:
        prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        cr = _cross(p - prev, nxt - p)
        keep = np.abs(cr) > 1e-12
        if keep.all():
            break
        p = p[keep]
    return p


def trace_outline(mask):
    """Outer boundary of the particle as a closed CCW polygon (M, 2) [pixels].

    The marching-squares contour at level 1/2 of the binary mask: the
    polygon through the midpoints of the pixel edges between particle and
    background, with the points that lie on straight runs removed; x right,
    y up, origin at the image's bottom-left corner (pixel row r, column c is
    centred at ``(c + 0.5, H - r - 0.5)``).  The first point is not repeated
    at the end.  Only the largest 4-connected component is traced, its
    holes ignored.
    """
    m = _largest_filled(np.asarray(mask, bool))
    if m is None:
        raise SilhouetteError("the mask is empty: no outline")
    return _drop_straight(_trace_dense(m))


# ------------------------------------------------------------- simplify


def _seg_dist(p, a, b):
    """Distances of points p (K, 2) from the segment a-b."""
    d = b - a
    l2 = float(d @ d)
    if l2 == 0.0:
        return np.hypot(*(p - a).T)
    t = np.clip((p - a) @ d / l2, 0.0, 1.0)
    q = a + t[:, None] * d
    return np.hypot(*(p - q).T)


def _rdp_open(p, tol):
    """Indices kept by Ramer-Douglas-Peucker on the open chain p (skimage.measure.approximate_polygon,
    which returns a subset of the points themselves)."""
    _, measure = _skimage()
    kept = measure.approximate_polygon(p, tol)
    return np.flatnonzero((p[:, None, :] == kept[None, :, :]).all(axis=2).any(axis=1))


def _farthest_pair(p):
    """Indices of two mutually farthest points (exact: over the convex hull)."""
    order = np.lexsort((p[:, 1], p[:, 0]))

    def half(seq):
        out = []
        for i in seq:
            while len(out) >= 2:
                o, a = p[out[-2]], p[out[-1]]
                if (a[0] - o[0]) * (p[i][1] - o[1]) - (a[1] - o[1]) * (p[i][0] - o[0]) <= 0.0:
                    out.pop()
                else:
                    break
            out.append(int(i))
        return out

    lower, upper = half(order), half(order[::-1])
    hull = np.array(lower[:-1] + upper[:-1]) if len(order) > 2 else order
    hp = p[hull]
    d2 = np.sum((hp[:, None, :] - hp[None, :, :]) ** 2, axis=2)
    i, j = np.unravel_index(int(np.argmax(d2)), d2.shape)
    return int(hull[i]), int(hull[j])


def _angles(v):
    """Interior angles [deg] of the CCW polygon v (reflex > 180)."""
    e_next = np.roll(v, -1, axis=0) - v
    e_prev = np.roll(v, 1, axis=0) - v
    ang = np.degrees(np.arctan2(_cross(e_next, e_prev), np.sum(e_next * e_prev, axis=1)))
    return np.mod(ang, 360.0)


def _between(n, a, b):
    """Outline indices strictly between a and b, going forward (cyclic)."""
    return np.arange(a + 1, b) if b > a else np.r_[np.arange(a + 1, n), np.arange(0, b)]


def _chord_error(p, a, b):
    """Largest distance of the outline points from index a to b (cyclic) to the chord a-b."""
    seg = _between(len(p), a, b)
    if seg.size == 0:
        return 0.0
    return float(_seg_dist(p[seg], p[a], p[b]).max())


def _merge_cost(p, idx, j):
    """A single outline point m to replace vertices j and j+1, and its error.

    m is the point from vertex j to vertex j+1 farthest from the chord of
    vertices j-1 and j+2 (or one of its 3 neighbours on either side, the best
    of them); the error is the larger chord error of (j-1, m) and (m, j+2).
    """
    n, k = len(p), len(idx)
    a, b = idx[j - 1], idx[(j + 2) % k]
    span = np.r_[a, _between(n, a, b), b]
    lo = int(np.flatnonzero(span == idx[j])[0])
    hi = int(np.flatnonzero(span == idx[(j + 1) % k])[0])
    q = p[span]
    far = lo + int(np.argmax(_seg_dist(q[lo:hi + 1], q[0], q[-1])))
    best = (np.inf, 0)
    for c in range(max(1, far - 3), min(len(span) - 2, far + 3) + 1):
        d1 = _seg_dist(q[1:c], q[0], q[c]).max(initial=0.0)
        d2 = _seg_dist(q[c + 1:-1], q[c], q[-1]).max(initial=0.0)
        cost = max(float(d1), float(d2))
        if cost < best[0]:
            best = (cost, int(span[c]))
    return best


def _simplify_idx(points, tolerance, collinear_deg):
    p = np.asarray(points, float)
    n = len(p)
    if n <= 3:
        return np.arange(n)
    i0, i1 = sorted(_farthest_pair(p))
    chain_a = np.arange(i0, i1 + 1)
    chain_b = np.r_[np.arange(i1, n), np.arange(0, i0 + 1)]
    ka = chain_a[_rdp_open(p[chain_a], tolerance)]
    kb = chain_b[_rdp_open(p[chain_b], tolerance)]
    idx = np.r_[ka, kb[1:-1]]
    # back to outline order, starting where the outline starts
    idx = np.sort(idx)
    # RDP splits a chord nearly parallel to an edge at a point of that edge
    # rather than at the corner.  Repair: slide each vertex to the outline
    # point between its neighbours farthest from their chord (the corner), then
    # drop the vertices made redundant (the chord between the neighbours stays
    # within the tolerance of the outline between them, the best first).
    for _ in range(20):
        before = idx.copy()
        for j in range(len(idx)):
            a, b = idx[j - 1], idx[(j + 1) % len(idx)]
            seg = _between(n, a, b)
            if seg.size:
                idx[j] = seg[int(np.argmax(_seg_dist(p[seg], p[a], p[b])))]
        while len(idx) > 3:
            err = np.array([_chord_error(p, idx[j - 1], idx[(j + 1) % len(idx)]) for j in range(len(idx))])
            k = int(np.argmin(err))
            if err[k] > tolerance:
                break
            idx = np.delete(idx, k)
        # two vertices straddling one corner: merge them into the best single vertex
        while len(idx) > 3:
            best = (np.inf, 0, 0)
            for j in range(len(idx)):
                cost, m = _merge_cost(p, idx, j)
                if cost < best[0]:
                    best = (cost, j, m)
            cost, j, m = best
            if cost > tolerance:
                break
            idx[j] = m
            idx = np.delete(idx, (j + 1) % len(idx))
        if len(idx) == len(before) and np.array_equal(idx, before):
            break
    # drop (near-)collinear vertices, the straightest first
    while len(idx) > 3:
        dev = np.abs(_angles(p[idx]) - 180.0)
        k = int(np.argmin(dev))
        if dev[k] >= collinear_deg:
            break
        idx = np.delete(idx, k)
    return idx


def simplify(points, tolerance, *, collinear_deg=COLLINEAR_DEG):
    """Corner vertices of a closed outline (M, 2): Ramer-Douglas-Peucker.

    1. The closed curve is split at its two mutually farthest points (found
       exactly over the convex hull); RDP with ``tolerance`` (same units as
       the points, pixels for an outline) runs on each half.
    2. Clean-up, repeated until nothing changes: each vertex slides to the
       outline point between its two neighbours that is farthest from their
       chord (RDP splits a chord nearly parallel to an edge somewhere along
       that edge, not at the corner); vertices whose neighbours' chord stays
       within ``tolerance`` of the outline between them are dropped, the
       best first; two vertices that straddle one corner are merged into one
       where the two new chords stay within ``tolerance``.
    3. Vertices whose interior angle is within ``collinear_deg`` degrees of
       180 are dropped, the straightest first.

    Never fewer than 3 vertices.  Returns the kept points in outline order.
    """
    tol = float(tolerance)
    if not (tol > 0.0 and math.isfinite(tol)):
        raise SilhouetteError(f"tolerance must be a positive number, got {tolerance!r}")
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise SilhouetteError(f"an outline needs at least 3 points (M, 2), got shape {p.shape}")
    if np.all(p[0] == p[-1]):
        p = p[:-1]
    return p[_simplify_idx(p, tol, collinear_deg)].copy()


def _fit_line(q):
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    return c, vt[0]


def _refine(p, idx, tol):
    """Each corner moved to the intersection of lines fitted to its two edges.

    Per edge, the outline points farther than max(2 px, tol, 10 % of the
    edge) from both of its ends are fitted by total least squares; a corner
    keeps its RDP position where an edge has fewer than 3 such points, the
    two lines meet at less than 8 deg, or the intersection lies more than
    max(3 px, 2 tol) away.
    """
    n = len(p)
    k = len(idx)
    lines = []
    for e in range(k):
        a, b = int(idx[e]), int(idx[(e + 1) % k])
        seg = np.arange(a, b + 1) if b > a else np.r_[np.arange(a, n), np.arange(0, b + 1)]
        q = p[seg]
        length = float(np.hypot(*(p[b] - p[a])))
        trim = max(2.0, tol, 0.1 * length)
        far = (np.hypot(*(q - p[a]).T) > trim) & (np.hypot(*(q - p[b]).T) > trim)
        q = q[far]
        lines.append(_fit_line(q) if len(q) >= 3 and np.ptp(q, axis=0).max() >= 2.0 else None)
    out = p[idx].copy()
    limit = max(3.0, 2.0 * tol)
    sin_min = math.sin(math.radians(8.0))
    for v in range(k):
        l1, l2 = lines[v - 1], lines[v]        # edge into vertex v, edge out of it
        if l1 is None or l2 is None:
            continue
        (c1, u1), (c2, u2) = l1, l2
        den = u1[0] * u2[1] - u1[1] * u2[0]
        if abs(den) < sin_min:
            continue
        d = c2 - c1
        s = (d[0] * u2[1] - d[1] * u2[0]) / den
        x = c1 + s * u1
        if np.hypot(*(x - out[v])) <= limit:
            out[v] = x
    return out
