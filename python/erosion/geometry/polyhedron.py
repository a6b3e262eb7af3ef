"""The 3D particle: a closed triangle mesh (:class:`Polyhedron`) and its exact mass
properties (:func:`mass_properties`).

Pure numpy, SI units (metres, kilograms); the first part of a future 3D model, used by
nothing of the 2D plane-strain model yet.

Conventions:

* A mesh is ``vertices`` (V, 3) [m] and ``faces`` (F, 3), each face three vertex indices.
  Faces are ordered counter-clockwise seen from outside, so that the right-hand normal
  ``(b - a) x (c - a)`` of face ``(a, b, c)`` points out and the signed volume is
  positive.
* An inward-oriented mesh (consistently oriented but with a negative volume) is turned
  outward by reversing every face, keeping its first vertex: ``(a, b, c) -> (a, c, b)``;
  :attr:`Polyhedron.was_inward` records it (the rule of the 2D polygon, which reverses a
  clockwise outline, erosion.geometry.polygon).
* The body is one closed, oriented, non-self-intersecting 2-manifold shell: every edge is
  shared by exactly two faces that traverse it in opposite directions, no face has zero
  area, two faces meet only in their shared edge or vertex, and every face is reachable
  from every other across edges. Anything else raises :class:`GeometryError` naming the
  fault with the face and vertex indices of the input.
* Mass properties are about the centre of mass, in the mesh's frame: the inertia tensor
  ``I = rho * integral (|r|^2 E - r r^T) dV`` [kg m^2]; the principal moments ascending,
  the principal axes the columns of a proper rotation (det +1).

Why the self-intersection test is written here: trimesh's own checks
(``is_watertight``, ``is_winding_consistent``, ``is_volume``) are topological and accept
two overlapping cubes merged into one mesh (checked with trimesh 5.2.5: ``is_volume`` is
True and ``volume`` counts the overlap twice); its collision manager needs python-fcl and
its booleans manifold3d or Blender, optional heavy dependencies. For the small meshes of
particles (tens to a few thousand faces) a direct O(F^2) test of face pairs, with a
bounding-box prefilter, is cheap and has no dependency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .section import UNITS, GeometryError, _check_positive

# Relative tolerance on lengths (times the mesh's size) for zero areas, coplanarity and
# touching faces, as the polygon's.
_REL_TOL = 1.0e-10


def _fmt(p):
    return "(" + ", ".join(f"{x:.6g}" for x in p) + ")"


# --------------------------------------------------------------------------
# triangle-triangle intersection (closed triangles, with a length tolerance)


def _inside_2d(pts, a, b, c, tol):
    """Points (K, 2) inside the closed triangles a, b, c (K, 2) (either orientation)."""
    def side(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    s = np.sign(side(a, b, c))[:, None]
    d = np.stack([side(a, b, pts), side(b, c, pts), side(c, a, pts)], axis=1) * s
    lens = np.stack([np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T)], axis=1)
    return np.all(d >= -tol * lens, axis=1)


def _segments_cross_2d(p, q, a, b, tol):
    """Closed 2D segments p-q and a-b (K, 2) meet (touching counts)."""
    def orient(u, v, w):
        return (v[:, 0] - u[:, 0]) * (w[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (w[:, 0] - u[:, 0])

    lpq = np.hypot(*(q - p).T)
    lab = np.hypot(*(b - a).T)
    d1 = orient(p, q, a) / np.maximum(lpq, 1e-300)
    d2 = orient(p, q, b) / np.maximum(lpq, 1e-300)
    d3 = orient(a, b, p) / np.maximum(lab, 1e-300)
    d4 = orient(a, b, q) / np.maximum(lab, 1e-300)
    s = [np.where(np.abs(d) <= tol, 0.0, np.sign(d)) for d in (d1, d2, d3, d4)]
    proper = (s[0] * s[1] <= 0) & (s[2] * s[3] <= 0)
    collinear = (s[0] == 0) & (s[1] == 0)
    # collinear: the projections onto p-q must overlap
    u = (q - p) / np.maximum(lpq, 1e-300)[:, None]
    ta, tb = np.sum((a - p) * u, axis=1), np.sum((b - p) * u, axis=1)
    overlap = (np.maximum(ta, tb) >= -tol) & (np.minimum(ta, tb) <= lpq + tol)
    return np.where(collinear, overlap, proper)


def _segments_meet_triangles(p, q, a, b, c, tol):
    """Closed segments p-q meet closed triangles a, b, c (all (K, 3)); tol is a length."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    unit = n / nn[:, None]
    dp = np.sum((p - a) * unit, axis=1)
    dq = np.sum((q - a) * unit, axis=1)
    sp = np.where(np.abs(dp) <= tol, 0.0, np.sign(dp))
    sq = np.where(np.abs(dq) <= tol, 0.0, np.sign(dq))
    out = np.zeros(len(p), dtype=bool)
    coplanar = (sp == 0) & (sq == 0)
    crossing = ~coplanar & (sp * sq <= 0)
    if crossing.any():
        i = np.flatnonzero(crossing)
        # the point where the segment meets the plane (an endpoint on the plane: that one)
        denom = dp[i] - dq[i]
        t = np.where(sp[i] == 0, 0.0, np.where(sq[i] == 0, 1.0, dp[i] / np.where(denom == 0, 1.0, denom)))
        x = p[i] + t[:, None] * (q[i] - p[i])
        # inside the closed triangle: on the inner side of every edge, within tol
        ok = np.ones(len(i), dtype=bool)
        for u, v in ((a, b), (b, c), (c, a)):
            e = v[i] - u[i]
            w = np.sum(np.cross(e, x - u[i]) * unit[i], axis=1) / np.linalg.norm(e, axis=1)
            ok &= w >= -tol
        out[i] = ok
    if coplanar.any():
        i = np.flatnonzero(coplanar)
        # drop the dominant axis of the normal and test in 2D
        ax = np.argmax(np.abs(n[i]), axis=1)
        keep = np.array([[1, 2], [0, 2], [0, 1]])[ax]
        rows = np.arange(len(i))[:, None]

        def proj(arr):
            return arr[i][rows, keep]

        p2, q2, a2, b2, c2 = proj(p), proj(q), proj(a), proj(b), proj(c)
        hit = _inside_2d(p2, a2, b2, c2, tol) | _inside_2d(q2, a2, b2, c2, tol)
        for u, v in ((a2, b2), (b2, c2), (c2, a2)):
            hit |= _segments_cross_2d(p2, q2, u, v, tol)
        out[i] = hit
    return out


def _box_pairs(tri, tol, block=256):
    """The pairs (i, j), i < j, of triangles (F, 3, 3) whose bounding boxes, grown by
    tol, overlap; in blocks of rows, so that the memory stays O(block F)."""
    lo, hi = tri.min(axis=1) - tol, tri.max(axis=1) + tol
    out_i, out_j = [], []
    for start in range(0, len(tri), block):
        rows = np.arange(start, min(start + block, len(tri)))
        near = np.all((lo[rows, None] <= hi[None]) & (lo[None] <= hi[rows, None]), axis=2)
        near &= rows[:, None] < np.arange(len(tri))[None]
        r, c = np.nonzero(near)
        out_i.append(rows[r])
        out_j.append(c)
    return np.concatenate(out_i), np.concatenate(out_j)


def _first_self_intersection(v, faces, tol):
    """The first pair of faces (i, j), i < j, that meet other than in their shared
    edge or vertex, and how ("intersect" or "fold onto each other"), or None."""
    tri = v[faces]  # (F, 3, 3)
    i, j = _box_pairs(tri, tol)
    if i.size == 0:
        return None
    same = faces[i][:, :, None] == faces[j][:, None, :]  # (K, 3, 3): vertex k of i is vertex l of j
    shared = same.sum(axis=(1, 2))
    hits = []

    # no shared vertex: an edge of one meets the other triangle
    k0 = shared == 0
    if k0.any():
        a, b = i[k0], j[k0]
        hit = np.zeros(a.size, dtype=bool)
        for s, t in ((a, b), (b, a)):
            for e in range(3):
                hit |= _segments_meet_triangles(tri[s, e], tri[s, (e + 1) % 3],
                                                tri[t, 0], tri[t, 1], tri[t, 2], tol)
        hits.append((a[hit], b[hit], "intersect"))

    # one shared vertex: the edge opposite to it, of either face, meets the other face
    k1 = shared == 1
    if k1.any():
        a, b = i[k1], j[k1]
        pos_a = np.argmax(same[k1].any(axis=2), axis=1)  # the shared vertex's place in face a
        pos_b = np.argmax(same[k1].any(axis=1), axis=1)
        hit = np.zeros(a.size, dtype=bool)
        for s, t, pos in ((a, b, pos_a), (b, a, pos_b)):
            p = tri[s, (pos + 1) % 3]
            q = tri[s, (pos + 2) % 3]
            hit |= _segments_meet_triangles(p, q, tri[t, 0], tri[t, 1], tri[t, 2], tol)
        hits.append((a[hit], b[hit], "intersect"))

    # a shared edge: they overlap only when folded flat onto each other (the third vertex
    # of one in the plane of the other and on the same side of the shared edge)
    k2 = shared == 2
    if k2.any():
        a, b = i[k2], j[k2]
        own_a = np.argmin(same[k2].any(axis=2), axis=1)  # the vertex of a not in b
        own_b = np.argmin(same[k2].any(axis=1), axis=1)
        ca, cb = tri[a, own_a], tri[b, own_b]
        e0 = tri[a, (own_a + 1) % 3]
        e1 = tri[a, (own_a + 2) % 3]
        n = np.cross(e1 - e0, ca - e0)
        off = np.sum((cb - e0) * n, axis=1) / np.linalg.norm(n, axis=1)
        u = e1 - e0
        side_a = np.cross(u, ca - e0)
        side_b = np.cross(u, cb - e0)
        folded = (np.abs(off) <= tol) & (np.sum(side_a * side_b, axis=1) > 0)
        hits.append((a[folded], b[folded], "fold onto each other"))

    found = [(int(x), int(y), how) for xs, ys, how in hits for x, y in zip(xs, ys)]
    return min(found) if found else None


# --------------------------------------------------------------------------
# the mesh


class Polyhedron:
    """A closed, outward-oriented triangle mesh, metres.

    Build from vertices and faces (the constructor), from corner points
    (:meth:`from_corners`, their convex hull) or from a mesh file (:meth:`from_mesh`).
    Every way validates the mesh and raises :class:`GeometryError` naming the fault (see
    the module's conventions). The object is immutable; :meth:`translated` and
    :meth:`rotated` return new polyhedra.
    """

    def __init__(self, vertices, faces, *, units="m"):
        v, f, inward = self._validate(vertices, faces, units)
        v.setflags(write=False)
        f.setflags(write=False)
        self._v, self._f = v, f
        #: True when the input faces were oriented inward and have been reversed
        self.was_inward = inward

    # -- construction ------------------------------------------------------
    @classmethod
    def from_corners(cls, points, *, units="m"):
        """The convex hull of corner points (N, 3) (``scipy.spatial.ConvexHull``).

        Points inside the hull or on its faces are dropped; the hull's vertices keep the
        order of the input. Raises :class:`GeometryError` for fewer than 4 points,
        non-finite coordinates and points that span no volume (all on one plane).
        """
        from scipy.spatial import ConvexHull, QhullError

        p = _as_points(points, units)
        if len(p) < 4:
            raise GeometryError(f"a polyhedron needs at least 4 corners, got {len(p)}")
        try:
            hull = ConvexHull(p)
        except QhullError:
            raise GeometryError("the corners span no volume: they lie on one plane or line") from None
        keep = np.sort(hull.vertices)
        index = np.full(len(p), -1)
        index[keep] = np.arange(keep.size)
        faces = index[hull.simplices]
        tri = p[keep][faces]
        # Qhull's simplices are not ordered; its facet equations give the outward normals
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        flip = np.sum(normal * hull.equations[:, :3], axis=1) < 0.0
        faces[flip] = faces[flip][:, [0, 2, 1]]
        return cls(p[keep], faces, units="m")

    @classmethod
    def from_mesh(cls, path, *, units="m"):
        """Read a mesh file (STL, OBJ, PLY, ...: whatever ``trimesh.load_mesh`` reads).

        The file is read without trimesh's processing; vertices with bit-identical
        coordinates are merged (an STL file stores each face's corners apart), keeping
        the order in which they first appear. ``units``: the file's length unit ("m",
        "mm", "um"). Needs trimesh (the ``three-d`` extra).
        """
        path = Path(path)
        if not path.is_file():
            raise GeometryError(f"no mesh file {path}")
        try:
            import trimesh
        except ImportError:  # pragma: no cover - depends on the environment
            raise GeometryError("reading a mesh file needs trimesh: pip install 'erosion[three-d]'") from None
        mesh = trimesh.load_mesh(str(path), process=False)
        v = np.asarray(mesh.vertices, dtype=float)
        f = np.asarray(mesh.faces, dtype=np.int64)
        if len(f) == 0:
            raise GeometryError(f"{path} holds no triangle faces")
        _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
        order = np.argsort(first)  # the unique vertices in the order of first appearance
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        return cls(v[first[order]], rank[inverse.reshape(-1)][f], units=units)

    @classmethod
    def _trusted(cls, v, f, inward=False):
        """Build from an already valid mesh (internal, no checks)."""
        obj = cls.__new__(cls)
        obj._v = np.array(v, dtype=float)
        obj._f = np.array(f, dtype=np.int64)
        obj._v.setflags(write=False)
        obj._f.setflags(write=False)
        obj.was_inward = inward
        return obj

    @staticmethod
    def _validate(vertices, faces, units):
        v = _as_points(vertices, units)
        try:
            f = np.array(faces)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"faces are not an index array: {exc}") from None
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 4:
            raise GeometryError(f"faces must be an (F, 3) index array with F >= 4, got shape {f.shape}")
        if not np.issubdtype(f.dtype, np.integer):
            raise GeometryError(f"faces must hold integer vertex indices, got {f.dtype}")
        f = f.astype(np.int64)
        bad = np.flatnonzero(((f < 0) | (f >= len(v))).any(axis=1))
        if bad.size:
            k = int(bad[0])
            raise GeometryError(f"face {k} {f[k].tolist()} names a vertex outside 0..{len(v) - 1}")
        unused = np.setdiff1d(np.arange(len(v)), f)
        if unused.size:
            raise GeometryError(f"vertex {int(unused[0])} belongs to no face")
        size = float(np.max(np.ptp(v, axis=0)))
        tol = _REL_TOL * size

        # degenerate faces: a repeated vertex, or zero area
        rep = np.flatnonzero((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0]))
        if rep.size:
            k = int(rep[0])
            raise GeometryError(f"face {k} {f[k].tolist()} is degenerate: it repeats a vertex")
        tri = v[f]
        twice_area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        longest = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
        flat = np.flatnonzero(twice_area <= tol * longest)  # height below tol
        if flat.size:
            k = int(flat[0])
            raise GeometryError(f"face {k} {f[k].tolist()} is degenerate: zero area "
                                f"(its vertices are collinear or coincide)")

        # closed: every undirected edge in exactly two faces; oriented: in opposite ways
        a, b = f.reshape(-1), f[:, [1, 2, 0]].reshape(-1)  # half-edge a -> b of face index // 3
        owner = np.repeat(np.arange(len(f)), 3)
        key = np.minimum(a, b) * len(v) + np.maximum(a, b)
        uniq, inv, count = np.unique(key, return_inverse=True, return_counts=True)
        if np.any(count != 2):
            e = int(np.flatnonzero(count != 2)[0])
            on = owner[inv == e]
            lo, hi = divmod(int(uniq[e]), len(v))
            n_on = int(count[e])
            what = "1 face" if n_on == 1 else f"{n_on} faces"
            raise GeometryError(f"mesh is not closed: edge {lo}-{hi} is shared by {what} "
                                f"({', '.join(map(str, on.tolist()))}), not by exactly 2")
        directed = a * len(v) + b
        d_uniq, d_count = np.unique(directed, return_counts=True)
        if np.any(d_count > 1):
            d = int(d_uniq[np.flatnonzero(d_count > 1)[0]])
            s, t = divmod(d, len(v))
            both = owner[directed == d]
            raise GeometryError(f"mesh is not consistently oriented: faces {both[0]} and {both[1]} "
                                f"both traverse edge {s}->{t} in the same direction")

        hit = _first_self_intersection(v, f, tol)
        if hit is not None:
            i, j, how = hit
            raise GeometryError(f"mesh is self-intersecting: faces {i} {f[i].tolist()} and "
                                f"{j} {f[j].tolist()} {how}")

        # one shell: every face reachable across edges (faces of an edge: consecutive in key order)
        order = np.argsort(inv, kind="stable")
        pairs = owner[order].reshape(-1, 2)
        parts = _components(len(f), pairs)
        if parts > 1:
            raise GeometryError(f"mesh has {parts} separate shells, not one closed surface")

        volume = _signed_volume(v, f)
        if abs(volume) <= tol * size * size:
            raise GeometryError("mesh has zero volume")
        inward = volume < 0.0
        if inward:
            f = f[:, [0, 2, 1]]
        return np.ascontiguousarray(v), np.ascontiguousarray(f), bool(inward)

    # -- basic access ------------------------------------------------------
    @property
    def vertices(self):
        """(V, 3) read-only array of the vertices [m]."""
        return self._v

    @property
    def faces(self):
        """(F, 3) read-only array of the faces, outward (counter-clockwise from outside)."""
        return self._f

    @property
    def n_vertices(self):
        return len(self._v)

    @property
    def n_faces(self):
        return len(self._f)

    def __repr__(self):
        return f"Polyhedron(n_vertices={self.n_vertices}, n_faces={self.n_faces}, volume={self.volume:.6g} m^3)"

    # -- geometry ----------------------------------------------------------
    @cached_property
    def face_normals(self):
        """(F, 3) outward unit normals."""
        t = self._v[self._f]
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        return n / np.linalg.norm(n, axis=1)[:, None]

    @cached_property
    def surface_area(self):
        """Surface area [m^2]."""
        t = self._v[self._f]
        return 0.5 * float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())

    @cached_property
    def _moments(self):
        return _volume_moments(self._v, self._f)

    @property
    def volume(self):
        """Volume [m^3] (positive: the faces are outward)."""
        return self._moments[0]

    @property
    def centroid(self):
        """Centre of volume [m] (the centre of mass at uniform density)."""
        return self._moments[1].copy()

    @property
    def second_moment(self):
        """(3, 3) ``integral r r^T dV`` about the centroid [m^5]."""
        return self._moments[2].copy()

    # -- transforms --------------------------------------------------------
    def translated(self, offset):
        """New polyhedron translated by ``offset`` (3,) [m]."""
        return Polyhedron._trusted(self._v + np.asarray(offset, dtype=float), self._f)

    def rotated(self, rotation, about=None):
        """New polyhedron rotated by the proper rotation matrix ``rotation`` (3, 3) about
        ``about`` (default: the centroid)."""
        r = np.asarray(rotation, dtype=float)
        if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-12) or np.linalg.det(r) < 0:
            raise GeometryError("rotation must be a proper orthogonal 3 x 3 matrix")
        c = self.centroid if about is None else np.asarray(about, dtype=float)
        return Polyhedron._trusted((self._v - c) @ r.T + c, self._f)

    def mass_properties(self, density):
        """Mass properties at ``density`` [kg/m^3]: :func:`mass_properties`."""
        return mass_properties(self, density)


# --------------------------------------------------------------------------
# helpers of the mesh


def _as_points(points, units):
    if units not in UNITS:
        raise GeometryError(f"unknown units {units!r}; allowed: {', '.join(UNITS)}")
    try:
        p = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"vertices are not numeric: {exc}") from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise GeometryError(f"vertices must be an (N, 3) array, got shape {p.shape}")
    bad = np.flatnonzero(~np.isfinite(p).all(axis=1))
    if bad.size:
        raise GeometryError(f"vertex {int(bad[0])} is not finite: {_fmt(p[bad[0]])}")
    return p * UNITS[units]


def _components(n, pairs):
    """Number of connected components of n nodes joined by the pairs (union-find)."""
    parent = list(range(n))

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for x, y in pairs.tolist():
        rx, ry = root(x), root(y)
        if rx != ry:
            parent[rx] = ry
    return len({root(x) for x in range(n)})


def _signed_volume(v, f):
    o = v.mean(axis=0)
    t = v[f] - o
    return float(np.sum(t[:, 0] * np.cross(t[:, 1], t[:, 2]))) / 6.0


def _volume_moments(v, f):
    """Volume, centroid and second moment ``integral r r^T dV`` about the centroid.

    Divergence theorem over signed tetrahedra: each face (a, b, c), taken from a
    reference point o (the vertex mean, to keep the sums small), spans the tetrahedron
    (o, a, b, c) of signed volume ``a . (b x c) / 6`` (a, b, c relative to o); the signed
    tetrahedra of a closed outward surface add up to the body. For a tetrahedron with
    one vertex at o: ``integral r dV = V (a + b + c) / 4`` and ``integral r r^T dV =
    V / 20 (a a^T + b b^T + c c^T + s s^T)`` with ``s = a + b + c`` (exact: the integrals
    of the linear and quadratic monomials over a simplex).
    """
    o = v.mean(axis=0)
    t = v[f] - o
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    vol = np.sum(a * np.cross(b, c), axis=1) / 6.0
    s = a + b + c
    volume = float(vol.sum())
    first = (vol[:, None] * s).sum(axis=0) / 4.0
    outer = (np.einsum("ki,kj->kij", a, a) + np.einsum("ki,kj->kij", b, b)
             + np.einsum("ki,kj->kij", c, c) + np.einsum("ki,kj->kij", s, s))
    second = np.einsum("k,kij->ij", vol, outer) / 20.0
    centre = first / volume
    about_centre = second - volume * np.outer(centre, centre)
    return volume, o + centre, 0.5 * (about_centre + about_centre.T)


# --------------------------------------------------------------------------
# mass


@dataclass(frozen=True)
class RigidMassProperties:
    """Mass properties of a solid particle of uniform density.

    mass [kg], volume [m^3], centre_of_mass (3,) [m], inertia (3, 3) [kg m^2] about the
    centre of mass in the mesh's frame, principal_moments (3,) ascending [kg m^2],
    principal_axes (3, 3) whose column k is the axis of principal_moments[k] (a proper
    rotation: det +1; the principal frame to the mesh's frame), density [kg/m^3].
    """

    mass: float
    volume: float
    centre_of_mass: np.ndarray
    inertia: np.ndarray
    principal_moments: np.ndarray
    principal_axes: np.ndarray
    density: float


def principal_frame(inertia):
    """Principal moments (ascending) and axes (columns, a proper rotation) of a symmetric
    3 x 3 inertia tensor. Each of the first two axes has its largest component positive
    (the first such component where two are equal), the third is their cross product."""
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    axes = axes.copy()
    for k in (0, 1):
        j = int(np.argmax(np.abs(axes[:, k]) - 1e-12 * np.arange(3)))
        if axes[j, k] < 0:
            axes[:, k] = -axes[:, k]
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])
    return moments, axes


def mass_properties(polyhedron, density):
    """Exact mass properties of a :class:`Polyhedron` of uniform ``density`` [kg/m^3].

    m = rho V; the inertia tensor about the centre of mass
    ``I = rho (tr(S) E - S)`` with ``S = integral r r^T dV`` about the centroid (signed
    tetrahedra, see ``_volume_moments``); exact up to round-off for any closed mesh.
    """
    if not isinstance(polyhedron, Polyhedron):
        raise GeometryError(f"expected a Polyhedron, got {type(polyhedron).__name__}")
    rho = _check_positive("density", density)
    s = polyhedron.second_moment
    inertia = rho * (np.trace(s) * np.eye(3) - s)
    moments, axes = principal_frame(inertia)
    return RigidMassProperties(
        mass=rho * polyhedron.volume,
        volume=polyhedron.volume,
        centre_of_mass=polyhedron.centroid,
        inertia=inertia,
        principal_moments=moments,
        principal_axes=axes,
        density=rho,
    )


def box(a, b, c, *, centre=(0.0, 0.0, 0.0)):
    """A box of sides a, b, c [m] along x, y, z, centred at ``centre`` (12 faces)."""
    for name, x in (("a", a), ("b", b), ("c", c)):
        _check_positive(name, x)
    corners = np.array([[i, j, k] for i in (-0.5, 0.5) for j in (-0.5, 0.5) for k in (-0.5, 0.5)])
    return Polyhedron.from_corners(corners * [a, b, c] + np.asarray(centre, dtype=float))


def regular_tetrahedron(edge):
    """A regular tetrahedron of edge length ``edge`` [m], centred at the origin."""
    _check_positive("edge", edge)
    p = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    return Polyhedron.from_corners(p * edge / (2.0 * math.sqrt(2.0)))
