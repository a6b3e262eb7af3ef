"""The closest feature of a 3D particle's surface to many points: closest point, distance,
inside/outside sign, the feature it lies on and the outward normal
(:class:`SurfaceProximity`, :func:`closest_features`).

Pure numpy, SI units (metres); the query that a 3D contact needs for each target node
near the particle, as the 2D contact does from the particle's outline. Used by nothing of
the 2D plane-strain model yet.

Conventions:

* The mesh is an erosion.geometry.polyhedron :class:`Polyhedron` (closed, outward faces).
  It may be placed in the world by a proper rotation and a translation,
  ``x_world = rotation @ x_mesh + translation``; the points are given, and every answer is
  returned, in the world frame. The query turns the points into the mesh's frame and the
  answers back, so the mesh's own tables are built once.
* A feature is a face ``k`` (:data:`FACE`), an edge ``(a, b)`` with ``a < b``
  (:data:`EDGE`) or a vertex ``a`` (:data:`VERTEX`), by the mesh's vertex and face
  indices; the code is the feature's dimension. A point beyond the cut-off is
  :data:`FAR`. ``indices[i]`` is ``(k, -1)``, ``(a, b)``, ``(a, -1)`` or ``(-1, -1)``;
  ``face[i]`` is the triangle the closest point was found on (one of those that share an
  edge or vertex; the lowest index among exact ties).
* The sign is negative inside. It is the sign of ``(p - c) . N``, with ``c`` the closest
  point and ``N`` the angle-weighted pseudo-normal of the closest feature: the face normal
  on a face, the sum of the two faces' normals on an edge, the sum of the normals of the
  faces around a vertex weighted by their angles there. Baerentzen & Aanaes (IEEE Trans.
  Vis. Comput. Graph. 11 (2005) 243) prove this test right for every point of a closed
  mesh, at edges and vertices too, where the normal of one face of the feature can give
  the wrong sign (a point inside near a reflex edge, for one).
* The normal is the outward unit normal that a contact pushes along, the gradient of the
  signed distance: the face normal on a face; on an edge or a vertex, the direction from
  the closest point to the point (outside) or from the point to it (inside). A point
  closer than ``1e-10`` times the mesh's size (its bounding box's diagonal) to an edge or
  vertex, where that direction is lost in round-off, gets the pseudo-normal instead.
* A cut-off distance ``cutoff`` [m] limits the work to the points near the surface: a
  point farther than it from the surface gets ``inf`` distances, ``nan`` point and normal,
  :data:`FAR` and index ``-1``, inside or outside (the sign is not computed there). The
  prefilter is by bounding boxes: of the whole mesh, then of each face, grown by the
  cut-off; a face whose box is farther from a point than the cut-off is not tested.

The closest point on one triangle ``(a, b, c)`` is found by the Voronoi regions of its
vertices, edges and interior (Ericson, Real-Time Collision Detection, 2005, section
5.1.5): six dot products of the edges ``ab``, ``ac`` with ``p - a``, ``p - b``, ``p - c``
decide the region; on an edge the parameter is the projection divided by the edge's
squared length, inside the face the point is the projection on its plane, whose distance
``|(p - a) . n|`` is then the distance. It is written here for arrays of (point, face)
pairs, taken in blocks of at most ``block`` pairs to bound the memory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .polyhedron import Polyhedron
from .section import GeometryError

#: feature codes (the feature's dimension; FAR: beyond the cut-off)
FAR, VERTEX, EDGE, FACE = -1, 0, 1, 2

# a point this close to an edge or vertex, times the mesh's size, takes the pseudo-normal
_ON_SURFACE = 1.0e-10
_BLOCK = 1 << 16

# regions of a triangle (a, b, c): its vertices, its edges ab, bc, ca, its interior
_A, _B, _C, _AB, _BC, _CA, _IN = range(7)


@dataclass(frozen=True)
class ClosestFeatures:
    """The answers for N points (the module's conventions), world frame.

    point (N, 3) [m]: the closest point on the surface; distance (N,) [m]: unsigned;
    signed_distance (N,) [m]: negative inside; normal (N, 3): outward unit normal;
    feature (N,) int8: :data:`FACE`, :data:`EDGE`, :data:`VERTEX` or :data:`FAR`;
    indices (N, 2) int64: the feature's face, edge or vertex indices, -1 padded;
    face (N,) int64: the triangle the closest point lies on, -1 when far.
    """

    point: np.ndarray
    distance: np.ndarray
    signed_distance: np.ndarray
    normal: np.ndarray
    feature: np.ndarray
    indices: np.ndarray
    face: np.ndarray

    @property
    def inside(self):
        """(N,) bool: strictly inside the surface."""
        return self.signed_distance < 0.0

    @property
    def near(self):
        """(N,) bool: within the cut-off (all True without one)."""
        return self.feature != FAR


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


class SurfaceProximity:
    """The closest-feature query of one :class:`Polyhedron` (module docstring).

    Builds the mesh's tables once (face normals, the pseudo-normals of edges and
    vertices, the faces' bounding boxes); :meth:`closest` answers for any points and any
    placement of the mesh.
    """

    def __init__(self, polyhedron):
        if not isinstance(polyhedron, Polyhedron):
            raise GeometryError(f"expected a Polyhedron, got {type(polyhedron).__name__}")
        self.polyhedron = polyhedron
        v, f = polyhedron.vertices, polyhedron.faces
        tri = v[f]  # (F, 3, 3)
        self._a, self._b, self._c = tri[:, 0], tri[:, 1], tri[:, 2]
        self._ab = tri[:, 1] - tri[:, 0]
        self._ac = tri[:, 2] - tri[:, 0]
        self._bc = tri[:, 2] - tri[:, 1]
        self._ab2 = _dot(self._ab, self._ab)
        self._ac2 = _dot(self._ac, self._ac)
        self._bc2 = _dot(self._bc, self._bc)
        self._n = polyhedron.face_normals
        self._lo, self._hi = tri.min(axis=1), tri.max(axis=1)
        self._box = (v.min(axis=0), v.max(axis=0))
        self._size = float(np.linalg.norm(self._box[1] - self._box[0]))
        self.edge_normals = self._edge_pseudo_normals(f, self._n, len(v))
        self.vertex_normals = self._vertex_pseudo_normals(tri, f, self._n, len(v))

    @staticmethod
    def _edge_pseudo_normals(f, n, nv):
        """(F, 3, 3): the unit sum of the normals of the two faces of edge e of face k,
        e = 0, 1, 2 for the edges ab, bc, ca (the angle weights are pi each)."""
        a, b = f.reshape(-1), f[:, [1, 2, 0]].reshape(-1)  # half-edge a -> b, face index // 3
        key, twin = a * nv + b, b * nv + a
        order = np.argsort(key)
        other = order[np.searchsorted(key, twin, sorter=order)] // 3  # the face across
        return _unit(np.repeat(n, 3, axis=0) + n[other]).reshape(-1, 3, 3)

    @staticmethod
    def _vertex_pseudo_normals(tri, f, n, nv):
        """(V, 3): the unit sum over the faces around a vertex of their normals times
        their angles at it."""
        out = np.zeros((nv, 3))
        for i in range(3):
            u = tri[:, (i + 1) % 3] - tri[:, i]
            w = tri[:, (i + 2) % 3] - tri[:, i]
            angle = np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), _dot(u, w))
            np.add.at(out, f[:, i], angle[:, None] * n)
        return _unit(out)

    # -- one block of (point, face) pairs --------------------------------------
    def _pairs(self, p, k):
        """Closest points (K, 3), squared distances (K,) and regions (K,) of the points
        p (K, 3) on the faces k (K,) (module docstring: Ericson's regions)."""
        a, b, c = self._a[k], self._b[k], self._c[k]
        ab, ac = self._ab[k], self._ac[k]
        ap, bp, cp = p - a, p - b, p - c
        d1, d2 = _dot(ab, ap), _dot(ac, ap)
        d3, d4 = _dot(ab, bp), _dot(ac, bp)
        d5, d6 = _dot(ab, cp), _dot(ac, cp)
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        region = np.select(
            [(d1 <= 0) & (d2 <= 0), (d3 >= 0) & (d4 <= d3), (vc <= 0) & (d1 >= 0) & (d3 <= 0),
             (d6 >= 0) & (d5 <= d6), (vb <= 0) & (d2 >= 0) & (d6 <= 0),
             (va <= 0) & (d4 >= d3) & (d5 >= d6)],
            [_A, _B, _AB, _C, _CA, _BC], _IN).astype(np.int8)
        out = np.where((region == _A)[:, None], a, np.where((region == _B)[:, None], b, c))
        for r, start, edge, along, length2 in ((_AB, a, ab, d1, self._ab2), (_CA, a, ac, d2, self._ac2),
                                               (_BC, b, self._bc[k], None, self._bc2)):
            s = region == r
            t = _dot(edge[s], bp[s]) if along is None else along[s]
            out[s] = start[s] + (t / length2[k[s]])[:, None] * edge[s]
        e = p - out
        d2out = _dot(e, e)
        s = region == _IN
        n = self._n[k[s]]
        h = _dot(ap[s], n)  # the height above the face's plane
        out[s] = p[s] - h[:, None] * n
        d2out[s] = h * h
        return out, d2out, region

    def _nearest(self, p, cutoff, block):
        """For points p (N, 3) in the mesh's frame: the closest point, squared distance,
        region and face of the nearest pair (face -1 where no face is a candidate)."""
        nf = len(self._n)
        best_c = np.full((len(p), 3), np.nan)
        best_d2 = np.full(len(p), np.inf)
        best_r = np.full(len(p), _IN, dtype=np.int8)
        best_k = np.full(len(p), -1, dtype=np.int64)
        rows = max(1, block // nf)
        for start in range(0, len(p), rows):
            q = p[start:start + rows]
            if cutoff is None:
                pi, k = np.divmod(np.arange(len(q) * nf), nf)
            else:  # faces whose box, grown by the cut-off, holds the point
                gap = np.maximum(self._lo[None] - q[:, None], q[:, None] - self._hi[None])
                near = np.einsum("ijk,ijk->ij", np.maximum(gap, 0.0), np.maximum(gap, 0.0)) <= cutoff * cutoff
                pi, k = np.nonzero(near)
            if pi.size == 0:
                continue
            c, d2, region = self._pairs(q[pi], k)
            order = np.lexsort((d2, pi))  # stable: among equal distances the lowest face
            first = order[np.r_[True, pi[order][1:] != pi[order][:-1]]]
            at = start + pi[first]
            best_c[at], best_d2[at], best_r[at], best_k[at] = c[first], d2[first], region[first], k[first]
        return best_c, best_d2, best_r, best_k

    # -- the query -------------------------------------------------------------
    def closest(self, points, *, rotation=None, translation=None, cutoff=None, block=_BLOCK):
        """The closest features of ``points`` (N, 3) [m] (:class:`ClosestFeatures`).

        ``rotation`` (3, 3) and ``translation`` (3,) [m] place the mesh in the world
        (``x_world = rotation @ x_mesh + translation``; default: where it is);
        ``cutoff`` [m]: answers only within this distance of the surface (default: all);
        ``block``: the most (point, face) pairs handled at once.
        """
        p = np.array(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise GeometryError(f"points must be an (N, 3) array, got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise GeometryError(f"point {int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])} is not finite")
        rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-12) or np.linalg.det(rot) < 0:
            raise GeometryError("rotation must be a proper orthogonal 3 x 3 matrix")
        t = np.zeros(3) if translation is None else np.asarray(translation, dtype=float)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise GeometryError(f"translation must be 3 finite numbers, got {translation!r}")
        if cutoff is not None:
            cutoff = float(cutoff)
            if not cutoff >= 0.0:
                raise GeometryError(f"cutoff must be a distance >= 0, got {cutoff!r}")
            if cutoff == np.inf:
                cutoff = None
        if int(block) < 1:
            raise GeometryError(f"block must be at least 1, got {block!r}")
        local = (p - t) @ rot  # rows of rot^T (p - t)

        todo = np.arange(len(p))
        if cutoff is not None:  # the whole mesh's box, grown by the cut-off
            lo, hi = self._box
            gap = np.maximum(np.maximum(lo - local, local - hi), 0.0)
            todo = np.flatnonzero(np.einsum("ij,ij->i", gap, gap) <= cutoff * cutoff)
        c, d2, region, k = self._nearest(local[todo], cutoff, int(block))
        dist = np.sqrt(d2)
        if cutoff is not None:
            far = dist > cutoff
            dist[far], k[far], c[far] = np.inf, -1, np.nan
        found = k >= 0

        # the feature, its indices and its pseudo-normal
        f = self.polyhedron.faces
        kk = np.where(found, k, 0)
        feature = np.where(region == _IN, FACE, np.where(region >= _AB, EDGE, VERTEX)).astype(np.int8)
        corner = np.where(region <= _C, region, 0)
        edge = np.where(region >= _AB, region - _AB, 0) % 3
        ends = np.sort(np.stack([f[kk, edge], f[kk, (edge + 1) % 3]], axis=1), axis=1)
        idx = np.where((feature == FACE)[:, None], np.stack([kk, np.full_like(kk, -1)], axis=1),
                       np.where((feature == EDGE)[:, None], ends,
                                np.stack([f[kk, corner], np.full_like(kk, -1)], axis=1)))
        pseudo = np.where((feature == FACE)[:, None], self._n[kk],
                          np.where((feature == EDGE)[:, None], self.edge_normals[kk, edge],
                                   self.vertex_normals[f[kk, corner]]))
        offset = local[todo] - c
        inside = _dot(np.where(found[:, None], offset, 0.0), pseudo) < 0.0
        sign = np.where(inside, -1.0, 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = sign[:, None] * offset / dist[:, None]
        tiny = dist <= _ON_SURFACE * self._size
        normal = np.where((feature == FACE)[:, None] | tiny[:, None], pseudo, direction)
        feature[~found], idx[~found], normal[~found] = FAR, -1, np.nan

        n = len(p)
        out_c = np.full((n, 3), np.nan)
        out_d = np.full(n, np.inf)
        out_n = np.full((n, 3), np.nan)
        out_feature = np.full(n, FAR, dtype=np.int8)
        out_idx = np.full((n, 2), -1, dtype=np.int64)
        out_k = np.full(n, -1, dtype=np.int64)
        out_c[todo] = c @ rot.T + t
        out_d[todo] = dist
        out_n[todo] = normal @ rot.T
        out_feature[todo], out_idx[todo], out_k[todo] = feature, idx, k
        signed = np.where(out_feature == FAR, np.inf, out_d)
        signed[todo] *= np.where(found, sign, 1.0)
        return ClosestFeatures(point=out_c, distance=out_d, signed_distance=signed, normal=out_n,
                               feature=out_feature, indices=out_idx, face=out_k)


def closest_features(polyhedron, points, *, rotation=None, translation=None, cutoff=None):
    """The closest features of ``points`` (N, 3) [m] on ``polyhedron`` placed by
    ``rotation`` and ``translation``: :meth:`SurfaceProximity.closest` (build a
    :class:`SurfaceProximity` once to query the same mesh many times)."""
    return SurfaceProximity(polyhedron).closest(points, rotation=rotation, translation=translation, cutoff=cutoff)
