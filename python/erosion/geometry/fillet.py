"""Rounded corners: each corner of a polygon replaced by a circular arc (a fillet).

Pure numpy, SI units (metres).  A real angular particle has corners of a
finite tip radius; the library's polygons have perfectly sharp ones.  A
fillet of radius r at a corner whose outline turns by the exterior angle
phi (pi minus the interior angle) is the arc of radius r tangent to both
edges: its tangent points lie t = r tan(|phi|/2) from the corner along each
edge, its centre r from both edges (inside the polygon at a convex corner,
outside at a reflex one), and it sweeps the angle phi.  The arc is written
as a polygon of chords (docs/geometry.md).
"""

from __future__ import annotations

import math

import numpy as np

from .section import GeometryError, Polygon

__all__ = ["tangent_lengths", "max_radius", "fillet"]

#: the largest angle [rad] one chord of an arc may span (its sag is r (1 - cos(pi/16)) < 0.02 r)
MAX_CHORD_ANGLE = math.pi / 8


def _turns(v):
    """(N,) signed exterior angle [rad] at each vertex of a CCW outline (> 0 convex)."""
    e_in = v - np.roll(v, 1, axis=0)
    e_out = np.roll(v, -1, axis=0) - v
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    return np.arctan2(cross, np.sum(e_in * e_out, axis=1))


def tangent_lengths(polygon, radius):
    """(N,) distance from each corner to its fillet's tangent points, r tan(|phi|/2) [m]."""
    return float(radius) * np.tan(0.5 * np.abs(_turns(polygon.vertices)))


def max_radius(polygon):
    """The largest fillet radius that fits every corner, and the edge that sets it.

    The two fillets at the ends of edge i use t_i + t_{i+1} of its length L_i, so
    r <= L_i / (tan(|phi_i|/2) + tan(|phi_{i+1}|/2)) on every edge. Returns
    (r_max [m], i) with i the limiting edge (from vertex i to vertex i+1).
    """
    k = tangent_lengths(polygon, 1.0)
    per_edge = polygon.edge_lengths / (k + np.roll(k, -1))
    i = int(np.argmin(per_edge))
    return float(per_edge[i]), i


def fillet(polygon, radius, step):
    """The polygon with every corner rounded to radius r [m], as a new Polygon.

    Each arc is split into max(ceil(r |phi| / step), ceil(|phi| / (pi/8))) equal
    chords, so that its points are no further apart than ``step`` (the boundary-point
    spacing) and its chords sag at most r (1 - cos(pi/16)) < 0.02 r and at most
    step^2 / (8 r). The outline starts at the tangent point of corner 0 on edge N-1
    and runs CCW. r = 0 returns ``polygon`` itself. A radius larger than
    :func:`max_radius` raises GeometryError naming the limit and the edge.
    """
    r, s = float(radius), float(step)
    if not (math.isfinite(r) and r >= 0.0):
        raise GeometryError(f"corner radius must be finite and >= 0, got {radius!r}")
    if not (math.isfinite(s) and s > 0.0):
        raise GeometryError(f"arc step must be finite and > 0, got {step!r}")
    if r == 0.0:
        return polygon
    v = polygon.vertices
    n = len(v)
    r_max, i = max_radius(polygon)
    if r > r_max * (1.0 + 1e-12):
        raise GeometryError(
            f"corner radius {r:.6g} m does not fit: at most {r_max:.6g} m, set by edge "
            f"{i}-{(i + 1) % n} (length {polygon.edge_lengths[i]:.6g} m, interior angles "
            f"{polygon.interior_angles[i]:.4g} and {polygon.interior_angles[(i + 1) % n]:.4g} deg)"
        )
    turns = _turns(v)
    t = r * np.tan(0.5 * np.abs(turns))
    size = float(np.max(np.ptp(v, axis=0)))
    out = []
    for k in range(n):
        phi = float(turns[k])
        u_in = v[k] - v[k - 1]
        u_in = u_in / math.hypot(*u_in)
        u_out = v[(k + 1) % n] - v[k]
        u_out = u_out / math.hypot(*u_out)
        a = v[k] - t[k] * u_in
        if phi == 0.0:
            out.append(v[k])
            continue
        side = 1.0 if phi > 0 else -1.0   # the centre: left of the edge (inside) at a convex corner
        centre = a + side * r * np.array([-u_in[1], u_in[0]])
        m = max(math.ceil(r * abs(phi) / s - 1e-9), math.ceil(abs(phi) / MAX_CHORD_ANGLE - 1e-9), 1)
        ang = phi * np.arange(m + 1) / m
        c, sn = np.cos(ang), np.sin(ang)
        ra = a - centre
        arc = centre + np.stack([c * ra[0] - sn * ra[1], sn * ra[0] + c * ra[1]], axis=1)
        arc[-1] = v[k] + t[k] * u_out     # the tangent point on the outgoing edge, exactly
        out.extend(arc)
    pts = np.asarray(out)
    # two fillets that use up a whole edge meet at one tangent point: keep it once
    gap = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    return Polygon.from_vertices(pts[gap > 1e-9 * size])
