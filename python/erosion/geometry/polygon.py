"""Geometry of the rigid angular particle (paper section 2.2, Figs. 4, 5, 8).

Pure numpy, SI units (metres).  The particle is a simple polygon given by
its corner vertices; this module validates it, computes its section
properties, mass and moment of inertia, the boundary points with their
Surface_List neighbours and Eq. 7 normals, places it above the target
(surface Y = 0, target below) and computes the impact descriptors of
docs/definitions.md (rake angle, angularity, offset angle).

Conventions (drawn in ``docs/geometry.md``):

* Vertices are stored counter-clockwise (CCW); clockwise input is reversed
  keeping vertex 0 first, i.e. ``[0, N-1, N-2, ..., 1]``.
* Plane strain with a constant thickness B along z: section properties are
  per unit thickness (area A in m^2, polar second moment J in m^4); masses
  carry B: ``M = rho A B`` [kg], ``I_z = rho B J`` [kg m^2].
* Orientation theta_i: the particle-fixed reference line runs from the
  centroid to a reference vertex (vertex 0 by default).  theta_i is the
  angle from the downward vertical (-Y) to that line, counter-clockwise
  positive; theta_i = 0 puts the reference vertex straight below the
  centroid, theta_i = +90 points it in +x (the direction of travel).
* Impact: centroid velocity ``V (cos a, -sin a)``; a = 90 deg is a normal
  impact, a < 90 deg moves in +x ("forward").
* Rake angle: machining sign (Hutchings 1977).  Positive when the leading
  edge, followed up from the impacting vertex, leans back against the
  direction of travel (the vertex leads like the tip of a positive-rake
  tool); negative when it leans forward over the direction of travel (a
  blunt, ploughing face).  A corner-down square has rake -45 deg.
* Offset angle gamma: from the upward vertical through the impacting vertex
  to the line vertex -> centroid; positive when the centroid lies behind the
  vertex (against the direction of travel), negative when it lies ahead.
  Negative gamma: the contact force (up and backwards) turns the particle
  forwards (top moving in the direction of travel, clockwise for +x travel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

__all__ = [
    "GeometryError",
    "Polygon",
    "MassProperties",
    "BoundaryPoints",
    "Placement",
    "ImpactDescriptors",
    "mass_properties",
    "boundary_points",
    "place",
    "reference_angle",
    "impact_descriptors",
    "rotate_points",
]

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


# --------------------------------------------------------------------------
# boundary points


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


# --------------------------------------------------------------------------
# placement and impact descriptors


@dataclass(frozen=True)
class ImpactDescriptors:
    """Descriptors at the impacting vertex (paper Fig. 8b; docs/definitions.md).

    vertex: index of the impacting vertex (first to reach Y = 0 under pure
    translation: the lowest vertex; ties go to the most forward one).
    point: its position [m].  leading_vertex: the other end of the leading
    edge.  rake_deg: rake angle (machining sign: positive when the leading
    edge leans back against the direction of travel, negative when it leans
    forward).  angularity_deg: interior angle at the vertex.  offset_deg:
    gamma, positive when the centroid lies behind the vertical through the
    vertex, negative when ahead (negative gamma drives forward rotation).
    direction: +1 when the particle travels in +x (also for vx = 0), -1 in -x.
    time_to_contact: y_vertex / (-v_y) [s].
    """

    vertex: int
    point: np.ndarray
    leading_vertex: int
    rake_deg: float
    angularity_deg: float
    offset_deg: float
    direction: int
    time_to_contact: float


@dataclass(frozen=True)
class Placement:
    """A particle placed above the target (surface Y = 0).

    vertices (N, 2) [m] in the same (CCW) order as the source polygon;
    centroid [m]; velocity of the centroid [m/s]; and the inputs.
    """

    vertices: np.ndarray
    centroid: np.ndarray
    velocity: np.ndarray
    orientation_deg: float
    impact_angle_deg: float
    speed: float
    gap: float
    reference_vertex: int

    @property
    def polygon(self):
        """The placed outline as a :class:`Polygon`."""
        return Polygon._trusted(self.vertices)

    def descriptors(self):
        """:func:`impact_descriptors` of this placement."""
        return impact_descriptors(self.vertices, self.velocity)


def reference_angle(polygon, reference_vertex=0):
    """Current orientation [deg] of the line centroid -> reference vertex.

    Measured from the downward vertical (-Y), counter-clockwise positive, in
    (-180, 180]: 0 means the vertex is straight below the centroid, +90
    that it points in +x.
    """
    poly = _as_polygon(polygon)
    r = poly.vertices[reference_vertex] - poly.centroid
    if np.hypot(*r) <= _REL_TOL * max(np.ptp(poly.vertices, axis=0)):
        raise GeometryError(
            f"reference vertex {reference_vertex} coincides with the centroid; "
            "choose another reference vertex"
        )
    return math.degrees(math.atan2(r[0], -r[1]))


def place(
    polygon,
    orientation_deg,
    impact_angle_deg,
    speed,
    gap,
    *,
    reference_vertex=0,
    x_centroid=0.0,
):
    """Place the particle above the target surface Y = 0.

    The polygon is rotated about its centroid so that the reference line
    (centroid -> vertex ``reference_vertex``) makes the angle
    ``orientation_deg`` (theta_i) with the downward vertical -Y,
    counter-clockwise positive; the orientation is absolute, whatever the
    input's rotation.  theta_i = 0: the reference vertex straight below the
    centroid; +90: pointing in +x; sweeping -180..180 turns the particle
    once about its centroid.  Then it is translated so that its lowest point
    is ``gap`` above Y = 0 (exactly) and its centroid is at x = ``x_centroid``.

    The centroid velocity is ``speed * (cos a, -sin a)`` with
    a = ``impact_angle_deg`` in (0, 180): 90 is a normal impact, a < 90
    moves in +x and -y.  Returns a :class:`Placement`.
    """
    poly = _as_polygon(polygon)
    n = poly.n_vertices
    if not (isinstance(reference_vertex, (int, np.integer)) and 0 <= reference_vertex < n):
        raise GeometryError(
            f"reference_vertex must be an integer in [0, {n - 1}], "
            f"got {reference_vertex!r}"
        )
    theta = float(orientation_deg)
    alpha = float(impact_angle_deg)
    if not math.isfinite(theta):
        raise GeometryError(f"orientation must be finite, got {orientation_deg!r}")
    if not (math.isfinite(alpha) and 0.0 < alpha < 180.0):
        raise GeometryError(
            f"impact angle must be in (0, 180) degrees, got {impact_angle_deg!r}"
        )
    v_mag = _check_positive("speed", speed, allow_zero=True)
    g = _check_positive("gap", gap, allow_zero=True)
    c = poly.centroid
    phi0 = reference_angle(poly, reference_vertex)
    v = rotate_points(poly.vertices, theta - phi0, c)
    shift = np.array([float(x_centroid) - c[0], g - v[:, 1].min()])
    v += shift
    # Round-off: make the lowest point exactly ``gap``, not gap +- 1 ulp.
    v[:, 1] = np.maximum(v[:, 1], g)
    v[np.argmin(v[:, 1]), 1] = g
    v.setflags(write=False)
    centroid = c + shift
    a = math.radians(alpha)
    vel = v_mag * np.array([math.cos(a), -math.sin(a)])
    if alpha == 90.0:
        vel[0] = 0.0
    return Placement(
        vertices=v,
        centroid=centroid,
        velocity=vel,
        orientation_deg=theta,
        impact_angle_deg=alpha,
        speed=v_mag,
        gap=g,
        reference_vertex=int(reference_vertex),
    )


def impact_descriptors(vertices, velocity):
    """Rake angle, angularity and offset angle at the impacting vertex.

    ``vertices``: (N, 2) placed vertices (or a :class:`Polygon`) above
    Y = 0; ``velocity``: centroid velocity with v_y < 0.

    * Impacting vertex: the vertex that reaches Y = 0 first under pure
      translation along ``velocity`` (t_k = y_k / -v_y): the lowest vertex
      for any downward velocity; among vertices level within 1e-9 of the
      particle size, the most forward one.
    * Direction of travel: s = sign(v_x) (+1 for a normal impact).  All
      angles are measured in the frame mirrored by s, so that "forward"
      always means along s x.
    * Leading edge: of the two edges at the impacting vertex, the one on
      the forward side (its direction, measured from the upward vertical,
      turned furthest towards +s x).
    * Rake angle (deg): minus the angle from the upward vertical to the
      leading edge, positive towards the direction of travel.  So the rake
      is negative when the leading edge leans forward over the direction of
      travel (blunt, ploughing: a corner-down square has -45), zero when it
      is vertical, positive when it leans back (the vertex leads like the
      tip of a positive-rake cutting tool).  For the lowest vertex of
      interior angle A the rake lies in [-90, 90 - A].
    * Angularity (deg): the interior angle at the impacting vertex.
    * Offset angle gamma (deg): the angle from the upward vertical through
      the vertex to the line vertex -> centroid, positive when the centroid
      lies behind the vertex, negative when ahead (negative gamma: the
      contact force, up and backwards, turns the particle forwards).
    """
    v = np.asarray(vertices, dtype=float)
    poly = _as_polygon(v)  # validates and gives the CCW order
    v = poly.vertices
    vel = np.asarray(velocity, dtype=float).reshape(2)
    speed = float(np.hypot(*vel))
    if not np.all(np.isfinite(vel)) or vel[1] >= -1e-12 * max(speed, 1e-300):
        raise GeometryError(
            f"velocity {_fmt_point(vel)} has no downward component: "
            "the particle never reaches the surface Y = 0"
        )
    s = 1 if vel[0] >= -1e-12 * speed else -1
    size = float(np.max(np.ptp(v, axis=0)))
    y = v[:, 1]
    level = np.flatnonzero(y <= y.min() + 1e-9 * size)
    k = int(level[np.argmax(s * v[level, 0])])
    n = len(v)
    kp, kn = (k - 1) % n, (k + 1) % n
    mirror = np.array([s, 1.0])
    e_prev = (v[kp] - v[k]) * mirror
    e_next = (v[kn] - v[k]) * mirror
    phi_prev = math.degrees(math.atan2(e_prev[0], e_prev[1]))
    phi_next = math.degrees(math.atan2(e_next[0], e_next[1]))
    if phi_next >= phi_prev:
        lead, phi = kn, phi_next
    else:
        lead, phi = kp, phi_prev
    dc = (poly.centroid - v[k]) * mirror
    gamma = math.degrees(math.atan2(-dc[0], dc[1]))
    if poly.was_clockwise:
        # report indices in the caller's (clockwise) order: CCW j <-> input -j
        to_input = lambda j: int((-j) % n)  # noqa: E731
    else:
        to_input = int
    return ImpactDescriptors(
        vertex=to_input(k),
        point=np.array(v[k]),
        leading_vertex=to_input(lead),
        rake_deg=0.0 - phi,  # 0.0 - x: no -0.0
        angularity_deg=float(poly.interior_angles[k]),
        offset_deg=gamma + 0.0,
        direction=s,
        time_to_contact=float(y[k] / -vel[1]),
    )
