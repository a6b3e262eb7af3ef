"""The rigid body's boundary points (paper Figs. 4-5, Eq. 7): points at a nearly fixed
spacing along the polygon, every corner kept, with their Surface_List neighbours and
outward normals."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .section import _as_polygon, _check_positive


class BoundaryPoints(NamedTuple):
    """Boundary points of the rigid body (paper Figs. 4-5, Eq. 7).

    points (K, 2) [m]; normals (K, 2) unit outward normals; neighbours
    (K, 2) int, the Surface_List (k-1, k+1) with wrap-around; corner_index
    (N,) int, the point index of each polygon vertex (corner i is point
    ``corner_index[i]``).  Points run CCW starting at vertex 0.
    """

    points: np.ndarray
    normals: np.ndarray
    neighbours: np.ndarray
    corner_index: np.ndarray

    @property
    def is_corner(self):
        """(K,) bool mask, True at the points that are polygon corners."""
        mask = np.zeros(len(self.points), dtype=bool)
        mask[self.corner_index] = True
        return mask


def boundary_points(polygon, spacing):
    """Boundary points at (nearly) fixed spacing, with every corner kept.

    Each edge of length L is split into ``ceil(L / spacing)`` equal segments
    (so the actual spacing on that edge is L / ceil(L / spacing) <= spacing),
    corners included as points.  Neighbours are the adjacent points k-1 and
    k+1 along the outline (the paper's Surface_List).  Normals follow the
    paper's Eq. 7 with the sign that points out of the CCW polygon::

        d = x_{k+1} - x_{k-1},   n_k = (d_y, -d_x) / |d|

    On an edge this is the exact edge normal.  At a corner it is the normal
    of the chord joining the two neighbouring points: for equal spacing on
    the two edges it is the bisector of the exterior angle (the average
    direction of the two edge normals); for unequal spacings it tilts
    towards the edge with the longer spacing.  It points outwards at convex
    and reflex corners alike.
    """
    poly = _as_polygon(polygon)
    s = _check_positive("spacing", spacing)
    v = poly.vertices
    n = len(v)
    counts = np.maximum(1, np.ceil(poly.edge_lengths / s - 1e-9).astype(int))
    pts = []
    corner = np.empty(n, dtype=int)
    k = 0
    for i in range(n):
        corner[i] = k
        t = np.arange(counts[i])[:, None] / counts[i]
        pts.append(v[i] + t * poly.edges[i])
        k += counts[i]
    points = np.concatenate(pts)
    kk = len(points)
    idx = np.arange(kk)
    neighbours = np.stack([(idx - 1) % kk, (idx + 1) % kk], axis=1)
    d = points[neighbours[:, 1]] - points[neighbours[:, 0]]
    normals = np.stack([d[:, 1], -d[:, 0]], axis=1)
    normals /= np.hypot(normals[:, 0], normals[:, 1])[:, None]
    return BoundaryPoints(points, normals, neighbours, corner)

