"""The particle's polygon: :class:`Polygon` (validated, counter-clockwise, with its section
properties: area, centroid, second moments, angles, hull, Feret diameters), the rigid
particle's pose, and its mass and moment of inertia (:func:`mass_properties`).

Pure numpy, SI units (metres); the conventions are erosion.geometry.polygon's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: length units accepted by :meth:`Polygon.from_vertices` (factor to metres)
UNITS = {"m": 1.0, "mm": 1.0e-3, "um": 1.0e-6, "\u00b5m": 1.0e-6}

# Relative tolerance on lengths (times the polygon's size) for coincident
# vertices, collinearity and touching edges.
_REL_TOL = 1.0e-10


class GeometryError(ValueError):
    """An invalid polygon or placement input; the message names the fault."""


# --------------------------------------------------------------------------
# helpers


def _cross(a, b):
    """z-component of the 2D cross product a x b (broadcasting)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def pose(points, xc, yc, theta):
    """Body-frame points (N, 2) about the centroid, rotated by theta (rad, CCW) and
    moved to the centroid (xc, yc): world coordinates (N, 2). The one pose of the
    rigid particle, used by the driver, the figures and the results reader."""
    c, sn = np.cos(theta), np.sin(theta)
    rot = np.array([[c, -sn], [sn, c]])
    return (rot @ np.asarray(points, dtype=float).T).T + np.array([xc, yc])


def rotate_points(points, angle_deg, about=(0.0, 0.0)):
    """Rotate points (K, 2) by ``angle_deg`` counter-clockwise about ``about``."""
    p = np.asarray(points, dtype=float)
    c = np.asarray(about, dtype=float)
    t = math.radians(angle_deg)
    ct, st = math.cos(t), math.sin(t)
    rot = np.array([[ct, -st], [st, ct]])
    return (p - c) @ rot.T + c


def _edge_name(i, n):
    return f"{i}-{(i + 1) % n}"


def _fmt_point(p):
    return f"({p[0]:.6g}, {p[1]:.6g})"


def _first_intersection(v, tol_len):
    """First pair of intersecting or overlapping edges, or None.

    Returns ``(i, j, kind)`` with edge i from vertex i to i+1 (i < j) and
    kind "intersect" (non-adjacent edges cross or touch) or "overlap"
    (adjacent edges fold back onto each other).
    """
    n = len(v)
    a = v
    b = np.roll(v, -1, axis=0)
    d = b - a
    # Adjacent edges i, i+1 share vertex i+1; they overlap only when the
    # outline doubles back along the same line.
    for i in range(n):
        k = (i + 1) % n
        len_i = np.hypot(*d[i])
        len_k = np.hypot(*d[k])
        if (
            abs(_cross(d[i], d[k])) <= tol_len * max(len_i, len_k)
            and np.dot(d[i], d[k]) < 0.0
        ):
            return (min(i, k), max(i, k), "overlap")
    if n < 4:
        return None
    lens = np.hypot(d[:, 0], d[:, 1])
    # o_a[i, j]: side of a_j relative to edge i, scaled to a distance.
    o_a = _cross(d[:, None, :], a[None, :, :] - a[:, None, :]) / lens[:, None]
    o_b = _cross(d[:, None, :], b[None, :, :] - a[:, None, :]) / lens[:, None]
    s_a = np.where(np.abs(o_a) <= tol_len, 0.0, np.sign(o_a))
    s_b = np.where(np.abs(o_b) <= tol_len, 0.0, np.sign(o_b))
    straddle = s_a * s_b <= 0.0  # edge j meets the line of edge i
    hit = straddle & straddle.T
    collinear = (s_a == 0.0) & (s_b == 0.0)
    idx = np.arange(n)
    gap = (idx[None, :] - idx[:, None]) % n
    nonadjacent = (gap != 0) & (gap != 1) & (gap != n - 1)
    cand = np.argwhere(hit & nonadjacent & (idx[:, None] < idx[None, :]))
    for i, j in cand:
        if collinear[i, j] and collinear[j, i]:
            # Collinear: intersect only if the projections onto edge i overlap.
            l2 = lens[i] ** 2
            ta = np.dot(a[j] - a[i], d[i]) / l2
            tb = np.dot(b[j] - a[i], d[i]) / l2
            eps = tol_len / lens[i]
            if min(ta, tb) > 1.0 + eps or max(ta, tb) < -eps:
                continue
        return (int(i), int(j), "intersect")
    return None


def _convex_hull(points):
    """Convex hull (CCW, no collinear points) by Andrew's monotone chain."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and (
                (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
            ) <= 0.0:
                out.pop()
            out.append(p)
        return out

    lower = half(pts)
    upper = half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


# --------------------------------------------------------------------------
# polygon


class Polygon:
    """A simple (non-self-intersecting) polygon, vertices stored CCW, metres.

    Build with :meth:`from_vertices` (or the constructor, same arguments),
    which validates the outline and raises :class:`GeometryError` naming the
    fault.  The object is immutable; ``rotated`` and ``translated`` return
    new polygons.  ``np.asarray(polygon)`` gives the (N, 2) vertex array.
    """

    def __init__(self, vertices, *, units="m"):
        v, was_cw = self._validate(vertices, units)
        v.setflags(write=False)
        self._v = v
        #: True when the input was clockwise and has been reversed
        self.was_clockwise = was_cw

    @classmethod
    def from_vertices(cls, vertices, *, units="m"):
        """Validate corner vertices (N x 2) and build a CCW polygon.

        ``units`` is one of "m", "mm", "um" (the vertices are converted to
        metres).  Raises :class:`GeometryError` for fewer than 3 vertices,
        non-finite coordinates, repeated consecutive vertices (the outline
        closes itself: do not repeat vertex 0 at the end), zero area or
        collinear vertices, and self-intersection (naming the edges by their
        vertex indices in input order, e.g. "edges 1-2 and 3-4 intersect").
        Clockwise input is reversed to ``[0, N-1, ..., 1]``.
        """
        return cls(vertices, units=units)

    @classmethod
    def _trusted(cls, v):
        """Build from an already valid CCW array (internal, no checks)."""
        obj = cls.__new__(cls)
        v = np.array(v, dtype=float)
        v.setflags(write=False)
        obj._v = v
        obj.was_clockwise = False
        return obj

    @staticmethod
    def _validate(vertices, units):
        if units not in UNITS:
            raise GeometryError(
                f"unknown units {units!r}; allowed: {', '.join(UNITS)}"
            )
        try:
            v = np.array(vertices, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"vertices are not numeric: {exc}") from None
        if v.ndim != 2 or v.shape[1] != 2:
            raise GeometryError(
                f"vertices must be an (N, 2) array, got shape {v.shape}"
            )
        n = len(v)
        if n < 3:
            raise GeometryError(f"a polygon needs at least 3 vertices, got {n}")
        bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
        if bad.size:
            k = int(bad[0])
            raise GeometryError(
                f"vertex {k} is not finite: {_fmt_point(v[k])}"
            )
        v = v * UNITS[units]
        size = float(np.max(np.ptp(v, axis=0)))
        tol = _REL_TOL * size
        step = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
        rep = np.flatnonzero(step <= tol)
        if size == 0.0 or rep.size:
            k = int(rep[0]) if rep.size else 0
            k1 = (k + 1) % n
            hint = (
                " (the outline closes itself: do not repeat vertex 0 at the end)"
                if k1 == 0
                else ""
            )
            raise GeometryError(
                f"vertices {k} and {k1} coincide at {_fmt_point(v[k])}: "
                f"repeated consecutive vertex{hint}"
            )
        centred = v - v.mean(axis=0)
        if np.linalg.svd(centred, compute_uv=False)[-1] <= tol * math.sqrt(n):
            raise GeometryError(
                "polygon has zero area: all vertices are collinear"
            )
        hit = _first_intersection(v, tol)
        if hit is not None:
            i, j, kind = hit
            raise GeometryError(
                f"polygon is self-intersecting: edges {_edge_name(i, n)} and "
                f"{_edge_name(j, n)} {kind}"
            )
        x, y = centred[:, 0], centred[:, 1]
        area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if abs(area2) <= tol * size:
            raise GeometryError("polygon has zero area")
        was_cw = area2 < 0.0
        if was_cw:
            v = v[np.r_[0, np.arange(n - 1, 0, -1)]]
        return np.ascontiguousarray(v), was_cw

    # -- basic access ------------------------------------------------------
    @property
    def vertices(self):
        """(N, 2) read-only array of the CCW vertices [m]."""
        return self._v

    @property
    def n_vertices(self):
        """Number of corner vertices N."""
        return len(self._v)

    def __len__(self):
        return len(self._v)

    def __array__(self, dtype=None, copy=None):
        return np.array(self._v, dtype=dtype)

    def __repr__(self):
        return (
            f"Polygon(n_vertices={self.n_vertices}, area={self.area:.6g} m^2, "
            f"shape_factor={self.shape_factor:.4f})"
        )

    # -- section properties -----------------------------------------------
    @cached_property
    def edges(self):
        """(N, 2) edge vectors, edge i from vertex i to vertex i+1 [m]."""
        return np.roll(self._v, -1, axis=0) - self._v

    @cached_property
    def edge_lengths(self):
        """(N,) edge lengths [m]."""
        return np.hypot(self.edges[:, 0], self.edges[:, 1])

    @cached_property
    def area(self):
        """Area A [m^2] (shoelace formula; positive, CCW)."""
        p = self._v - self._v[0]
        return 0.5 * float(np.sum(_cross(p, np.roll(p, -1, axis=0))))

    @cached_property
    def centroid(self):
        """Centroid (area centre) [m]: (1/6A) sum (x_i + x_i+1) cross_i."""
        o = self._v[0]
        p = self._v - o
        q = np.roll(p, -1, axis=0)
        c = _cross(p, q)
        return o + ((p + q) * c[:, None]).sum(axis=0) / (6.0 * self.area)

    @cached_property
    def perimeter(self):
        """Perimeter P [m]."""
        return float(self.edge_lengths.sum())

    @cached_property
    def second_moments(self):
        """(Ixx, Iyy, Ixy) about the centroid, per unit thickness [m^4].

        Ixx = int y^2 dA, Iyy = int x^2 dA, Ixy = int x y dA, with x, y
        measured from the centroid (Green's theorem on each edge).
        """
        p = self._v - self.centroid
        q = np.roll(p, -1, axis=0)
        c = _cross(p, q)
        x0, y0, x1, y1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
        ixx = np.sum((y0 * y0 + y0 * y1 + y1 * y1) * c) / 12.0
        iyy = np.sum((x0 * x0 + x0 * x1 + x1 * x1) * c) / 12.0
        ixy = np.sum((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c) / 24.0
        return float(ixx), float(iyy), float(ixy)

    @property
    def polar_moment(self):
        """Polar second moment J = Ixx + Iyy about the centroid [m^4]."""
        ixx, iyy, _ = self.second_moments
        return ixx + iyy

    @cached_property
    def interior_angles(self):
        """(N,) interior angle at each vertex [deg]; reflex vertices > 180."""
        e_next = np.roll(self._v, -1, axis=0) - self._v
        e_prev = np.roll(self._v, 1, axis=0) - self._v
        # CCW: the interior is swept counter-clockwise from e_next to e_prev.
        ang = np.degrees(
            np.arctan2(_cross(e_next, e_prev), np.sum(e_next * e_prev, axis=1))
        )
        return np.mod(ang, 360.0)

    @property
    def shape_factor(self):
        """Shape factor (circularity) 4 pi A / P^2: 1 disc, pi/4 square."""
        return 4.0 * math.pi * self.area / self.perimeter**2

    @cached_property
    def convex_hull(self):
        """Vertices of the convex hull (CCW) [m]."""
        return _convex_hull(self._v)

    @cached_property
    def feret_diameters(self):
        """(min, max) Feret diameter (caliper width) [m].

        The minimum is taken over the hull's edge directions (where it is
        attained), the maximum is the largest vertex-to-vertex distance.
        """
        h = self.convex_hull
        e = np.roll(h, -1, axis=0) - h
        u = e / np.hypot(e[:, 0], e[:, 1])[:, None]
        nrm = np.stack([u[:, 1], -u[:, 0]], axis=1)
        widths = np.ptp(h @ nrm.T, axis=0)
        dmax = np.max(np.hypot(*(h[:, None, :] - h[None, :, :]).transpose(2, 0, 1)))
        return float(widths.min()), float(dmax)

    @property
    def elongation(self):
        """Slenderness: max Feret diameter / min Feret diameter (>= 1)."""
        dmin, dmax = self.feret_diameters
        return dmax / dmin

    # -- queries and transforms -------------------------------------------
    def contains(self, points):
        """Boolean array: strictly inside (even-odd rule) for points (K, 2).

        Points on the outline are not classified reliably.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        a = self._v
        b = np.roll(a, -1, axis=0)
        px, py = p[:, 0][:, None], p[:, 1][:, None]
        ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        crosses = (ay > py) != (by > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = ax + (py - ay) * (bx - ax) / (by - ay)
        inside = np.sum(crosses & (px < xint), axis=1) % 2 == 1
        return inside

    def rotated(self, angle_deg, about=None):
        """New polygon rotated CCW by ``angle_deg`` about ``about`` (centroid)."""
        c = self.centroid if about is None else about
        return Polygon._trusted(rotate_points(self._v, angle_deg, c))

    def translated(self, offset):
        """New polygon translated by ``offset`` [m]."""
        return Polygon._trusted(self._v + np.asarray(offset, dtype=float))


def _as_polygon(polygon):
    return polygon if isinstance(polygon, Polygon) else Polygon(polygon)


def _check_positive(name, value, allow_zero=False):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        what = "non-negative" if allow_zero else "positive"
        raise GeometryError(f"{name} must be finite and {what}, got {value!r}")
    return x


# --------------------------------------------------------------------------
# mass


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of a particle of constant thickness B (plane strain).

    mass = rho A B [kg]; moment_of_inertia = I_z = rho B J [kg m^2] about
    the z axis through the centroid; volume = A B [m^3].  Divide by B for
    the per-unit-thickness values; B cancels in the rigid-body motion.
    """

    mass: float
    moment_of_inertia: float
    area: float
    volume: float
    centroid: np.ndarray
    density: float
    thickness: float


def mass_properties(polygon, density, thickness):
    """Mass M = rho A B and moment of inertia I_z = rho B J (paper Eqs. 5-6).

    ``polygon``: a :class:`Polygon` or an (N, 2) vertex array [m];
    ``density`` rho [kg/m^3]; ``thickness`` B [m].  J = Ixx + Iyy is the
    polar second moment of area about the centroid, so I_z is about the
    centroid's z axis.  Masses carry the thickness B (plane strain with the
    particle and the target both of thickness B).
    """
    poly = _as_polygon(polygon)
    rho = _check_positive("density", density)
    b = _check_positive("thickness", thickness)
    return MassProperties(
        mass=rho * poly.area * b,
        moment_of_inertia=rho * b * poly.polar_moment,
        area=poly.area,
        volume=poly.area * b,
        centroid=np.array(poly.centroid),
        density=rho,
        thickness=b,
    )
