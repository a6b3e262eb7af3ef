"""Tests of erosion.geometry.proximity3d: the closest point, distance, sign, feature and
normal of a polyhedron's surface for many points (conventions: the module's docstring,
docs/three-dimensions.md). The comparisons with trimesh skip where trimesh is absent.

Tolerances are about three times the error measured (in the comments); where that error
is 0 or below one machine epsilon, a floor of 1e-15 or 1e-16 absolute (the values are of
order 1), so the tests do not hang on the order of floating-point sums."""

import itertools
import math

import numpy as np
import pytest

from erosion.geometry.polyhedron import Polyhedron, box, regular_tetrahedron
from erosion.geometry.proximity3d import EDGE, FACE, FAR, VERTEX, SurfaceProximity, closest_features
from erosion.geometry.section import GeometryError

CUBE = box(1.0, 1.0, 1.0, centre=(0.5, 0.5, 0.5))  # [0, 1]^3


def rotation(axis, angle):
    """Rodrigues' rotation matrix."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def vertex_index(mesh, x):
    return int(np.flatnonzero(np.all(mesh.vertices == np.asarray(x, float), axis=1))[0])


def l_prism():
    """An L-shaped prism, [0, 2]^2 less [1, 2]^2, z in [0, 1]: volume 3, a reflex edge
    at x = y = 1 (vertices 3 and 9)."""
    outline = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # counter-clockwise
    v = [(x, y, 0.0) for x, y in outline] + [(x, y, 1.0) for x, y in outline]
    fan = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]
    faces = [(a + 6, b + 6, c + 6) for a, b, c in fan] + [(a, c, b) for a, b, c in fan]
    for i in range(6):
        j = (i + 1) % 6
        faces += [(i, j, j + 6), (i, j + 6, i + 6)]
    return Polyhedron(np.array(v, float), np.array(faces))


def sphere_hull(n=400):
    """The convex hull of n points of a Fibonacci lattice on the unit sphere."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (1.0 + math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return Polyhedron.from_corners(np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1))


# ---------------------------------------------------------------- the unit cube


def test_cube_points_inside_and_outside_each_face():
    # for each face x_j = s (s = 0 or 1): a point 0.1 inside and one 0.25 outside, off the
    # faces' diagonals (the hull splits each square along one of them)
    pts, normals, dist = [], [], []
    for j, s in itertools.product(range(3), (0.0, 1.0)):
        out = 1.0 if s == 1.0 else -1.0
        for h in (-0.1, 0.25):
            p = np.array([0.3, 0.6, 0.8])
            p[j] = s + out * h
            pts.append(p)
            normals.append(out * np.eye(3)[j])
            dist.append(h)
    r = closest_features(CUBE, np.array(pts))
    normals, dist = np.array(normals), np.array(dist)
    assert np.all(r.feature == FACE)
    assert np.array_equal(r.indices[:, 0], r.face) and np.all(r.indices[:, 1] == -1)
    np.testing.assert_allclose(r.signed_distance, dist, rtol=0, atol=1e-16)  # measured 2.8e-17
    np.testing.assert_allclose(r.distance, np.abs(dist), rtol=0, atol=1e-16)
    assert np.array_equal(r.inside, dist < 0)
    assert np.array_equal(r.normal, normals)  # the face normals of axis-aligned faces: exact
    assert np.array_equal(CUBE.face_normals[r.face], normals)
    np.testing.assert_allclose(r.point, np.array(pts) - dist[:, None] * normals, rtol=0, atol=1e-16)


def test_cube_points_beyond_every_edge_and_corner():
    pts, closest, kinds, ends = [], [], [], []
    for corner in itertools.product((0.0, 1.0), repeat=3):
        c = np.array(corner)
        pts.append(c + (2 * c - 1) * [0.5, 0.25, 0.125])
        closest.append(c)
        kinds.append(VERTEX)
        ends.append([vertex_index(CUBE, c), -1])
    for j in range(3):  # the 4 edges along axis j
        for s, t in itertools.product((0.0, 1.0), repeat=2):
            a = np.zeros(3)
            a[[(j + 1) % 3, (j + 2) % 3]] = s, t
            b = a.copy()
            b[j] = 1.0
            c = a + 0.3 * (b - a)
            off = np.zeros(3)
            off[[(j + 1) % 3, (j + 2) % 3]] = (2 * s - 1) * 0.5, (2 * t - 1) * 0.25
            pts.append(c + off)
            closest.append(c)
            kinds.append(EDGE)
            ends.append(sorted([vertex_index(CUBE, a), vertex_index(CUBE, b)]))
    pts, closest = np.array(pts), np.array(closest)
    r = closest_features(CUBE, pts)
    assert np.array_equal(r.feature, kinds)
    assert np.array_equal(r.indices, ends)
    expect = np.linalg.norm(pts - closest, axis=1)
    np.testing.assert_allclose(r.distance, expect, rtol=1e-16)  # measured 0
    np.testing.assert_array_equal(r.signed_distance, r.distance)
    np.testing.assert_allclose(r.point, closest, rtol=0, atol=1e-16)  # measured 0
    np.testing.assert_allclose(r.normal, (pts - closest) / expect[:, None], rtol=0, atol=1e-16)  # measured 0


def test_cube_points_on_edges_and_vertices_get_zero_distance_and_the_pseudo_normal():
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
    mids = []
    for j in range(3):
        for s, t in itertools.product((0.0, 1.0), repeat=2):
            m = np.full(3, 0.5)
            m[[(j + 1) % 3, (j + 2) % 3]] = s, t
            mids.append(m)
    mids = np.array(mids)
    r = closest_features(CUBE, np.vstack([corners, mids]))
    assert np.all(r.distance == 0.0) and np.all(r.signed_distance == 0.0) and not r.inside.any()
    assert np.array_equal(r.feature, [VERTEX] * 8 + [EDGE] * 12)
    # whatever the triangulation of the squares, the angles around a corner add to pi/2 in
    # each of its three squares: (+-1, +-1, +-1)/sqrt(3); an edge: the sum of its two faces
    # measured 0 and 0
    np.testing.assert_allclose(r.normal[:8], (2 * corners - 1) / math.sqrt(3.0), rtol=0, atol=1e-16)
    np.testing.assert_allclose(r.normal[8:], (2 * mids - 1) / math.sqrt(2.0), rtol=0, atol=1e-16)
    np.testing.assert_allclose(np.linalg.norm(r.normal, axis=1), 1.0, rtol=0, atol=3e-16)  # measured 1.1e-16


def test_cube_centre_and_a_square_diagonal():
    tri = CUBE.vertices[CUBE.faces]
    on_top = np.flatnonzero(np.all(tri[:, :, 2] == 1.0, axis=1))
    # the diagonal of the top square: the edge both its triangles share
    a, b = (set(map(tuple, tri[k])) for k in on_top)
    ends = sorted(a & b)
    diagonal_mid = (np.array(ends[0]) + np.array(ends[1])) / 2
    r = closest_features(CUBE, np.array([[0.5, 0.5, 0.5], diagonal_mid + [0, 0, 0.2], diagonal_mid - [0, 0, 0.2]]))
    assert r.signed_distance[0] == -0.5 and r.face[0] >= 0
    # above and below the diagonal: the edge between two coplanar faces; its normal is theirs
    assert np.all(r.feature[1:] == EDGE)
    np.testing.assert_allclose(r.signed_distance[1:], [0.2, -0.2], rtol=0, atol=1.5e-16)  # measured 5.6e-17
    np.testing.assert_allclose(r.normal[1:], [[0, 0, 1]] * 2, rtol=0, atol=1e-16)  # measured 0


# ---------------------------------------------------------------- the regular tetrahedron


def test_regular_tetrahedron():
    s = 2.0e-3
    t = regular_tetrahedron(s)
    v = t.vertices
    inradius, circumradius = s / math.sqrt(24.0), s * math.sqrt(3.0 / 8.0)
    face_centres = v[t.faces].mean(axis=1)
    edges = [(i, j) for i in range(4) for j in range(i + 1, 4)]
    mids = np.array([(v[i] + v[j]) / 2 for i, j in edges])
    out = 0.4e-3
    pts = np.vstack([np.zeros((1, 3)),
                     v * (1 + out / circumradius),  # beyond each vertex, radially
                     mids * (1 + out / np.linalg.norm(mids, axis=1))[:, None],
                     face_centres * (1 + out / inradius),
                     v, mids])
    r = closest_features(t, pts)
    assert r.feature[0] == FACE and np.all(r.feature[1:5] == VERTEX) and np.all(r.feature[5:11] == EDGE)
    assert np.all(r.feature[11:15] == FACE) and np.all(r.feature[15:19] == VERTEX) and np.all(r.feature[19:] == EDGE)
    assert np.array_equal(r.indices[1:5, 0], range(4)) and np.array_equal(r.indices[15:19, 0], range(4))
    assert np.array_equal(r.indices[5:11], edges) and np.array_equal(r.indices[19:], edges)
    assert np.array_equal(r.indices[11:15, 0], range(4))
    # measured: 2.2e-16 relative (the centroid), 4.4e-16 beyond the vertices, 2.2e-16
    # beyond the edges, 1.1e-16 beyond the faces; on the vertices and the edges' midpoints
    # exactly 0
    assert r.signed_distance[0] == pytest.approx(-inradius, rel=1e-15)
    np.testing.assert_allclose(r.signed_distance[1:15], out, rtol=1.5e-15)
    assert np.all(r.distance[15:] == 0.0) and r.inside[0] and not r.inside[1:].any()
    radial = pts[1:15] / np.linalg.norm(pts[1:15], axis=1)[:, None]
    np.testing.assert_allclose(r.normal[1:15], radial, rtol=0, atol=3e-16)  # measured 1.1e-16
    # on the surface: the pseudo-normals, radial by symmetry; measured 0
    on = pts[15:] / np.linalg.norm(pts[15:], axis=1)[:, None]
    np.testing.assert_allclose(r.normal[15:], on, rtol=0, atol=1e-16)


def test_the_sign_at_sharp_edges_and_vertices_where_one_face_normal_fails():
    # the tetrahedron's faces meet at 70.5 degrees (normals cos = -1/3 apart): a point just
    # outside an edge, in the direction 0.9 n1 + 0.1 n2, is on the inner side of face 2's
    # plane, so the normal of face 2 alone calls it inside; the pseudo-normal does not
    t = regular_tetrahedron(1.0)
    n, f = t.face_normals, t.faces
    pts, other = [], []
    for i in range(4):
        for j in range(4):
            shared = sorted(set(f[i]) & set(f[j]))
            if i == j:
                continue
            c = 0.7 * t.vertices[shared[0]] + 0.3 * t.vertices[shared[1]]
            u = 0.9 * n[i] + 0.1 * n[j]
            pts.append(c + 0.05 * u / np.linalg.norm(u))
            other.append((pts[-1] - c) @ n[j])
    # at each vertex, a point just outside it nearly along one face's normal
    for k in range(4):
        around = [i for i in range(4) if k in f[i]]
        u = 0.9 * n[around[0]] + 0.05 * (n[around[1]] + n[around[2]])
        pts.append(t.vertices[k] + 0.05 * u / np.linalg.norm(u))
        other.append((pts[-1] - t.vertices[k]) @ n[around[1]])
    assert np.all(np.array(other) < 0)  # one face's normal alone: inside, wrongly
    r = closest_features(t, np.array(pts))
    assert np.array_equal(r.feature, [EDGE] * 12 + [VERTEX] * 4)
    np.testing.assert_allclose(r.signed_distance, 0.05, rtol=6e-16)  # measured 2.2e-16
    assert not r.inside.any()


# ---------------------------------------------------------------- a faceted sphere


def test_hull_of_sphere_points_is_within_the_analytic_bounds():
    mesh = sphere_hull(400)
    h = float(np.min(np.sum(mesh.face_normals * mesh.vertices[mesh.faces[:, 0]], axis=1)))
    assert 0.99 < h < 0.992  # the inradius: measured 0.9907
    rng = np.random.default_rng(7)
    d = rng.normal(size=(1500, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    radius = rng.uniform(0.5, 1.5, size=1500)
    q = d * radius[:, None]
    r = SurfaceProximity(mesh).closest(q)
    # the ball of radius h lies inside the hull, which lies inside the unit ball, so the
    # signed distance is between those of the two spheres: |q| - 1 <= sd <= |q| - h
    # (the least slack measured: 4.0e-6 and 9.6e-5)
    assert np.all(r.signed_distance >= radius - 1.0)
    assert np.all(r.signed_distance <= radius - h)
    assert np.all(r.inside[radius < h]) and not r.inside[radius > 1.0].any()
    # the closest point is in the shell between the spheres (measured: |c| >= h + 1.3e-4,
    # |c| <= 1 to the bit)
    rc = np.linalg.norm(r.point, axis=1)
    assert np.all(rc >= h) and np.all(rc <= 1.0 + 1e-16)
    # the normal is nearly radial, within the facets' angular size: measured 0.124 rad at most
    angle = np.arccos(np.clip(np.sum(r.normal * d, axis=1), -1, 1))
    assert angle.max() < 0.25
    assert np.all(np.isin(r.feature, [FACE, EDGE, VERTEX]))
    assert {FACE, EDGE, VERTEX} <= set(r.feature.tolist())


# ---------------------------------------------------------------- the non-convex L prism


def test_l_prism_notch_and_reflex_edge():
    mesh = l_prism()
    assert mesh.volume == pytest.approx(3.0, rel=1e-15) and not mesh.was_inward
    pts = np.array([
        [1.4, 1.3, 0.3],  # in the notch, outside, nearest the face y = 1 (off its diagonal)
        [0.9, 0.8, 0.5],  # inside, nearest the reflex edge x = y = 1
        [1.0, 1.0, 0.5],  # on the reflex edge
        [1.2, 1.2, 0.5],  # in the notch, as far from both faces of the notch
        [1.0, 1.0, 1.0],  # the reflex edge's top vertex
    ])
    r = closest_features(mesh, pts)
    assert r.signed_distance[0] == pytest.approx(0.3, rel=1e-15) and r.feature[0] == FACE
    np.testing.assert_array_equal(r.normal[0], [0.0, 1.0, 0.0])
    # inside, nearest the reflex edge: the outward normal points from the point to the
    # edge, away from the body; measured: distance 2.2e-16 relative, normal 0
    assert r.feature[1] == EDGE and np.array_equal(r.indices[1], [3, 9])
    assert r.signed_distance[1] == pytest.approx(-math.sqrt(0.05), rel=1e-15)
    np.testing.assert_allclose(r.normal[1], np.array([0.1, 0.2, 0.0]) / math.sqrt(0.05), rtol=0, atol=1e-16)
    assert r.distance[2] == 0.0 and r.feature[2] == EDGE and np.array_equal(r.indices[2], [3, 9])
    np.testing.assert_allclose(r.normal[2], [1 / math.sqrt(2), 1 / math.sqrt(2), 0], rtol=0, atol=1e-16)
    assert r.signed_distance[3] == pytest.approx(0.2, rel=1e-15) and not r.inside[3]
    # the vertex (1, 1, 1): faces x = 1 and y = 1 (angles pi/2 each) and the top (3 pi/2)
    assert r.distance[4] == 0.0 and r.feature[4] == VERTEX and r.indices[4, 0] == 9
    expect = np.array([math.pi / 2, math.pi / 2, 3 * math.pi / 2])
    np.testing.assert_allclose(r.normal[4], expect / np.linalg.norm(expect), rtol=0, atol=1e-16)  # measured 0


# ---------------------------------------------------------------- motion and cut-off


def test_a_moved_box_is_the_box_at_rest_seen_from_moved_points():
    rest = box(3e-3, 2e-3, 1e-3)
    rot = rotation([1.0, -2.0, 0.5], 0.9)
    shift = np.array([5e-3, -1e-3, 2e-3])
    moved = rest.rotated(rot, about=np.zeros(3)).translated(shift)
    rng = np.random.default_rng(3)
    world = rng.uniform(-2.5e-3, 2.5e-3, size=(600, 3)) + shift
    query = SurfaceProximity(rest)
    posed = query.closest(world, rotation=rot, translation=shift)
    at_rest = query.closest((world - shift) @ rot)  # the inverse motion on the points
    mesh_moved = closest_features(moved, world)  # the mesh's vertices moved instead
    # the same arithmetic: the same bits (the query moves the points to the mesh's frame)
    assert np.array_equal(posed.signed_distance, at_rest.signed_distance)
    assert np.array_equal(posed.point, at_rest.point @ rot.T + shift)
    assert np.array_equal(posed.normal, at_rest.normal @ rot.T)
    assert np.array_equal(posed.feature, at_rest.feature) and np.array_equal(posed.indices, at_rest.indices)
    # the mesh moved instead: measured 8.7e-19 m in the signed distance, 1.1e-18 m in the
    # points (of about 5e-3 m: 2e-16 of it)
    assert np.max(np.abs(posed.signed_distance - mesh_moved.signed_distance)) < 3e-18
    assert np.max(np.abs(posed.point - mesh_moved.point)) < 3e-18
    assert np.array_equal(posed.feature, mesh_moved.feature)
    assert 10 < posed.inside.sum() < 100  # measured 26 of 600 inside


def test_the_cutoff_returns_inf_beyond_it_and_the_full_answer_within():
    mesh = sphere_hull(200)
    query = SurfaceProximity(mesh)
    rng = np.random.default_rng(11)
    q = rng.uniform(-1.5, 1.5, size=(3000, 3))
    full = query.closest(q)
    cut = 0.15
    part = query.closest(q, cutoff=cut)
    within = full.distance <= cut
    assert 300 < within.sum() < 3000 - 300  # measured 432 of 3000
    assert np.array_equal(part.near, within)
    for name in ("point", "distance", "signed_distance", "normal", "feature", "indices", "face"):
        a, b = getattr(part, name), getattr(full, name)
        assert np.array_equal(a[within], b[within]), name  # the same pairs, the same arithmetic
    assert np.all(part.distance[~within] == np.inf) and np.all(part.signed_distance[~within] == np.inf)
    assert np.all(np.isnan(part.point[~within])) and np.all(np.isnan(part.normal[~within]))
    assert np.all(part.feature[~within] == FAR) and np.all(part.indices[~within] == -1)
    assert np.all(part.face[~within] == -1)
    # a small block gives the same answers, to the bit
    small = query.closest(q, cutoff=cut, block=50)
    assert np.array_equal(small.signed_distance, part.signed_distance)
    assert np.array_equal(query.closest(q[:200], block=1).distance, full.distance[:200])


def test_wrong_arguments_name_the_fault():
    query = SurfaceProximity(CUBE)
    with pytest.raises(GeometryError, match=r"\(N, 3\)"):
        query.closest(np.zeros((4, 2)))
    with pytest.raises(GeometryError, match="point 1 is not finite"):
        query.closest([[0, 0, 0], [0, np.nan, 0]])
    with pytest.raises(GeometryError, match="proper orthogonal"):
        query.closest(np.zeros((1, 3)), rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(GeometryError, match="cutoff must be a distance"):
        query.closest(np.zeros((1, 3)), cutoff=-1.0)
    with pytest.raises(GeometryError, match="translation"):
        query.closest(np.zeros((1, 3)), translation=[1.0, 2.0])
    with pytest.raises(GeometryError, match="expected a Polyhedron"):
        SurfaceProximity(np.zeros((4, 3)))
    empty = query.closest(np.zeros((0, 3)))
    assert empty.distance.shape == (0,) and empty.point.shape == (0, 3)


# ---------------------------------------------------------------- against trimesh


@pytest.fixture
def trimesh():
    return pytest.importorskip("trimesh")


def _random_query(mesh, n, seed):
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    grow = 0.15 * (hi - lo)
    return np.random.default_rng(seed).uniform(lo - grow, hi + grow, size=(n, 3))


# measured, (l_prism, hull): the distance 1.4e-16, 5.8e-15 relative at most (the largest
# where a point is near the surface: 9.3e-18 and 6.2e-17 of the mesh's size), the closest
# points 1.1e-16, 7.9e-16 of the size; the signed distance 0, 1.2e-14 relative (0, 8.4e-17
# of the size). Tolerances three times these, a floor of 1e-16.
CLOSE_TOL = {"l_prism": (4.5e-16, 3.5e-16), "hull": (1.8e-14, 2.4e-15)}
SIGNED_TOL = {"l_prism": 1e-16, "hull": 3.5e-14}


def _mesh(shape, seed):
    return l_prism() if shape == "l_prism" else Polyhedron.from_corners(np.random.default_rng(seed).normal(size=(60, 3)))


@pytest.mark.parametrize("shape", ["l_prism", "hull"])
def test_closest_points_against_trimesh(trimesh, shape):
    # trimesh's closest point on each triangle of the mesh for each point
    # (trimesh.proximity.closest_point_naive: no spatial index needed)
    mesh = _mesh(shape, 5)
    q = _random_query(mesh, 300, 13)
    r = closest_features(mesh, q)
    assert 30 < r.inside.sum() < 270  # measured 105 and 51 of 300
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    point, dist, _ = trimesh.proximity.closest_point_naive(tm, q)
    size = np.linalg.norm(mesh.vertices.max(axis=0) - mesh.vertices.min(axis=0))
    tol_d, tol_p = CLOSE_TOL[shape]
    assert np.max(np.abs(r.distance - dist) / dist) < tol_d
    assert np.max(np.abs(r.point - point)) < tol_p * size


class _EveryFace:
    """A stand-in for trimesh's r-tree of triangle boxes (the rtree package) that returns
    every triangle as a candidate: trimesh's own closest-point and ray tests then run
    over all faces, as without a spatial index."""

    def __init__(self, mesh):
        self.bounds = np.asarray(mesh.bounds).reshape(-1)
        self._all = list(range(len(mesh.faces)))

    def intersection(self, bounds):
        return self._all


@pytest.mark.parametrize("shape", ["l_prism", "hull"])
def test_signed_distance_against_trimesh(trimesh, monkeypatch, shape):
    # trimesh's sign convention is the opposite: positive inside; compared with its sign flipped
    monkeypatch.setattr(trimesh.Trimesh, "triangles_tree", property(lambda self: _EveryFace(self)))
    mesh = _mesh(shape, 6)
    q = _random_query(mesh, 200, 17)
    r = closest_features(mesh, q)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    sd = -trimesh.proximity.signed_distance(tm, q)
    assert np.array_equal(np.sign(r.signed_distance), np.sign(sd))
    assert 20 < r.inside.sum() < 180  # measured 68 and 41 of 200 inside
    assert np.max(np.abs(r.signed_distance - sd) / np.abs(sd)) < SIGNED_TOL[shape]
