"""Library of particle shapes (polygons in metres, vertex 0 = reference).

Every function returns a :class:`erosion.geometry.polygon.Polygon` (CCW, centroid
at the origin; ``np.asarray(p)`` gives the vertex array).  Vertex 0 is the
reference vertex of the orientation theta_i (see
:func:`erosion.geometry.polygon.place`): theta_i = 0 puts it straight below the
centroid.

* :func:`square`, :func:`rhombus`, :func:`triangle`,
  :func:`regular_polygon`: the symmetric particles of the literature.
* :func:`particle_A`, :func:`particle_B`, :func:`particle_C`: stand-ins for
  the paper's quartz, SiC and alumina particles, whose vertices were never
  published (docs/definitions.md).  They are constructed, not measured:
  they reproduce the published descriptors listed in each docstring and
  nothing else.
* :func:`get` / :func:`names`: look shapes up by name (for case files).

Construction of the stand-ins.  For a convex outline the lowest vertex, and
with it the rake angle of docs/definitions.md, depends only on the turning
(exterior) angles e_k = 180 - A_k and on where the centroid line sits
relative to the edges: while vertex k is the lowest, turning the particle
by d(theta) changes the rake by d(theta), from -90 deg (leading edge
horizontal) to 90 - A_k (trailing edge horizontal).  So the exterior
angles and the orientation interval in which each vertex is the lowest were
chosen by hand to give the published rake values at the paper's sweep
(theta_i = -180, -150, ..., 150 deg, alpha_i = 30 deg); then the edge
lengths were solved (Nelder-Mead on the log-lengths, projected to close the
outline, staying close to a hand-drawn sketch) to give the published shape
factor and to put the centroid where those intervals require.  Finally the
outline was scaled so that its largest vertex-to-vertex distance (max Feret
diameter) is 400 um, the centroid moved to the origin and the vertices
rounded to 1 nm.  The descriptors quoted below are computed by
:mod:`erosion.geometry.polygon` from the stored vertices (and checked in
``tests/unit/test_geometry.py``).
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from .section import GeometryError, Polygon

__all__ = [
    "square",
    "rhombus",
    "triangle",
    "regular_polygon",
    "particle_A",
    "particle_B",
    "particle_C",
    "get",
    "names",
    "STAND_IN_SIZE",
]

#: max Feret diameter of the stand-in particles A, B, C [m]
STAND_IN_SIZE = 400.0e-6


def _positive(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GeometryError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise GeometryError(f"{name} must be finite and positive, got {value!r}")
    return x


def square(side):
    """Square of side ``side`` [m], axis-aligned, centred on the origin.

    Vertex 0 is the lower-left corner, so theta_i = 0 is corner-down (the
    diagonal vertical) and theta_i = 45 is face-down.
    """
    h = 0.5 * _positive("side", side)
    return Polygon([[-h, -h], [h, -h], [h, h], [-h, h]])


def rhombus(side, acute_angle_deg):
    """Rhombus of side ``side`` [m] and acute angle ``acute_angle_deg``.

    Vertex 0 is an acute corner on the long diagonal, which is vertical (along
    Y) with the centroid at the origin: theta_i is the angle of the long
    diagonal from the vertical, and theta_i = 0 puts the acute corner down.
    Vertices: (0, -p), (q, 0), (0, p), (-q, 0) with p = s cos(a/2),
    q = s sin(a/2).
    """
    s = _positive("side", side)
    a = float(acute_angle_deg)
    if not (math.isfinite(a) and 0.0 < a <= 90.0):
        raise GeometryError(
            f"acute angle must be in (0, 90] degrees, got {acute_angle_deg!r}"
        )
    p = s * math.cos(math.radians(a) / 2.0)
    q = s * math.sin(math.radians(a) / 2.0)
    return Polygon([[0.0, -p], [q, 0.0], [0.0, p], [-q, 0.0]])


def triangle(side=None, *, vertices=None):
    """Triangle: equilateral by ``side`` [m], or general by three ``vertices``.

    Equilateral: centred on the origin with vertex 0 straight below the
    centroid.  General: the three (x, y) vertices as given [m] (validated,
    made CCW, not moved).  Passing a (3, 2) array as ``side`` also works.
    """
    if vertices is None and side is not None and np.ndim(side) == 2:
        side, vertices = None, side
    if vertices is not None:
        if side is not None:
            raise GeometryError("give either side or vertices, not both")
        v = np.asarray(vertices, dtype=float)
        if v.shape != (3, 2):
            raise GeometryError(
                f"a triangle needs 3 vertices (3, 2), got shape {v.shape}"
            )
        return Polygon(v)
    if side is None:
        raise GeometryError("triangle needs side or vertices")
    return regular_polygon(3, _positive("side", side) / math.sqrt(3.0))


def regular_polygon(n, circumradius):
    """Regular n-gon of circumradius ``circumradius`` [m], centred on the origin.

    Vertex 0 is straight below the centroid, the others follow CCW.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise GeometryError(f"n must be an integer >= 3, got {n!r}")
    r = _positive("circumradius", circumradius)
    t = -0.5 * math.pi + 2.0 * math.pi * np.arange(n) / n
    return Polygon(np.stack([r * np.cos(t), r * np.sin(t)], axis=1))


# Stand-in particles: vertices in micrometres, max Feret diameter 400 um,
# centroid at the origin, CCW, vertex 0 first (see the module docstring).
_PARTICLE_A_UM = [
    [-91.944, -159.767],
    [3.831, -159.767],
    [62.989, -106.352],
    [113.005, 179.636],
    [103.229, 189.385],
    [12.207, 152.462],
    [-110.961, 15.285],
]
_PARTICLE_B_UM = [
    [-176.277, -44.932],
    [222.999, -44.932],
    [222.964, -20.313],
    [219.037, -13.797],
    [-83.522, 78.545],
    [-124.701, 65.673],
]
_PARTICLE_C_UM = [
    [-174.414, -108.986],
    [-129.971, -108.986],
    [175.795, 67.548],
    [180.868, 74.793],
    [121.735, 90.638],
    [-41.213, 31.33],
]


def _stand_in(vertices_um, size):
    p = Polygon(vertices_um, units="um")
    if size is None:
        return p
    scale = _positive("size", size) / p.feret_diameters[1]
    return Polygon._trusted(p.vertices * scale)


def particle_A(size=None):
    """Stand-in for the paper's particle A (quartz, Desale et al. 2006).

    Blocky convex heptagon, 400 um across (max Feret; ``size`` rescales it,
    the descriptors do not change).  Interior angles 96.20, 137.92, 142.00,
    125.00, 113.00, 154.00, 131.88 deg; elongation (max/min Feret) 2.08.

    Matches: shape factor 0.7195 (the quartz powder average); the rake angle
    over the paper's sweep (theta_i = -180..150 deg in 30 deg steps,
    alpha_i = 30 deg) spans -83.88 deg (theta_i = 60) to -30.08 deg
    (theta_i = 30), all negative, as published.  Made by choosing the
    exterior angles and the orientation intervals of the lowest vertex to
    give those two extremes, then solving the edge lengths for the shape
    factor and the centroid (module docstring).  Not the paper's particle.
    """
    return _stand_in(_PARTICLE_A_UM, size)


def particle_B(size=None):
    """Stand-in for the paper's particle B (silicon carbide).

    Angular convex hexagon, 400 um across (max Feret; ``size`` rescales it).
    Interior angles 65.00, 89.92, 149.0, 138.0, 145.7, 132.4 deg; elongation
    3.24.

    Matches: shape factor 0.4699 (the SiC powder average); rake angle
    +15.70 deg at theta_i = 30 deg (impacting vertex 0, the 65 deg corner;
    the paper: machining) and -14.22 deg at theta_i = -90 deg (vertex 1, the
    89.92 deg corner; the paper: Type I cutting), at alpha_i = 30 deg; the
    sweep's rakes span -86.9 to +15.7 deg, wider than A's and with positive
    values, as the paper describes.  Made as A (module docstring) with the
    four remaining exterior angles left free in the fit.  Not the paper's
    particle.
    """
    return _stand_in(_PARTICLE_B_UM, size)


def particle_C(size=None):
    """Stand-in for the paper's particle C (alumina).

    Slender convex hexagon, 400 um across (max Feret; ``size`` rescales it).
    Interior angles 46.49, 150.00, 155.00, 70.00, 145.00, 153.51 deg;
    elongation 5.19, the largest of the three.

    Matches: shape factor 0.3695 (the alumina powder average); minimum
    interior angle A_min = 46.49 deg (vertex 0); the same impacting vertex
    (vertex 0, A = 46.49 deg) at theta_i = 0, 30 and 60 deg (alpha_i = 30),
    with the rake rising -32, -2, +28 deg, as in the paper's Fig. 12
    (ploughing to Type I cutting with increasing rake).  Made as A (module
    docstring).  Not the paper's particle.
    """
    return _stand_in(_PARTICLE_C_UM, size)


_REGISTRY = {
    "square": square,
    "rhombus": rhombus,
    "triangle": triangle,
    "regular_polygon": regular_polygon,
    "particle_A": particle_A,
    "particle_B": particle_B,
    "particle_C": particle_C,
}


def names():
    """Names accepted by :func:`get`, sorted."""
    return sorted(_REGISTRY)


def get(name, **params):
    """Build the shape ``name`` with keyword ``params`` (e.g. side=5.46e-3).

    Names are matched case-insensitively; an unknown name or a bad or
    missing parameter raises :class:`GeometryError` naming what is allowed.
    """
    lookup = {k.lower(): k for k in _REGISTRY}
    key = lookup.get(str(name).lower())
    if key is None:
        raise GeometryError(
            f"unknown shape {name!r}; known shapes: {', '.join(names())}"
        )
    fn = _REGISTRY[key]
    sig = inspect.signature(fn)
    try:
        sig.bind(**params)
    except TypeError as exc:
        raise GeometryError(
            f"bad parameters for shape {key!r} ({exc}); expected {key}{sig}"
        ) from None
    return fn(**params)
