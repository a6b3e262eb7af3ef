"""Tests of erosion.geometry.polyhedron: the closed triangle mesh of a 3D particle, its
validation and its exact mass properties (conventions: the module's docstring,
docs/three-dimensions.md). The comparisons with trimesh skip where trimesh is absent."""

import math

import numpy as np
import pytest

from erosion.geometry.polyhedron import Polyhedron, box, mass_properties, principal_frame, regular_tetrahedron
from erosion.geometry.section import GeometryError

RHO = 7850.0  # kg/m^3
# Tolerances: about three times the error measured here (in the comments); where that error
# is below one machine epsilon (or 0), a floor of 1e-15 (4.5 epsilons) keeps the test from
# depending on the order of floating-point sums. The errors are round-off, far below the
# 1e-12 (analytic) and 1e-10 (trimesh) a mass-property check would usually allow.


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def rotation(axis, angle):
    """Rodrigues' rotation matrix."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


@pytest.fixture
def trimesh():
    return pytest.importorskip("trimesh")


# ---------------------------------------------------------------- mass properties


def test_unit_cube():
    c = box(1.0, 1.0, 1.0)
    mp = c.mass_properties(1.0)
    assert c.n_faces == 12 and c.n_vertices == 8 and not c.was_inward
    assert abs(mp.volume - 1.0) < 1e-15  # measured: exact
    np.testing.assert_allclose(mp.centre_of_mass, 0.0, atol=1e-16)
    # I = m (1 + 1) / 12 = 1/6 on the diagonal, no products of inertia; measured 1.7e-16
    assert rel(mp.inertia, np.eye(3) / 6.0) < 5e-16
    assert c.surface_area == pytest.approx(6.0, rel=1e-15)


def test_box_against_the_closed_form():
    a, b, c = 3.0e-3, 2.0e-3, 0.5e-3
    centre = np.array([1e-3, -2e-3, 4e-3])
    mp = box(a, b, c, centre=centre).mass_properties(RHO)
    m = RHO * a * b * c
    assert abs(mp.mass / m - 1.0) < 2e-15  # measured 6.7e-16
    assert rel(mp.centre_of_mass, centre) < 1e-15  # measured 0
    expect = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    assert rel(mp.inertia, expect) < 3e-15  # measured 8.9e-16
    np.testing.assert_allclose(mp.principal_moments, np.diag(expect), rtol=3e-15)  # measured 1.1e-15
    assert np.all(np.diff(mp.principal_moments) > 0)
    # a > b > c: the x axis has the smallest moment; measured 0
    np.testing.assert_allclose(np.abs(mp.principal_axes), np.eye(3), atol=1e-15)
    assert np.linalg.det(mp.principal_axes) == pytest.approx(1.0, abs=1e-15)


def test_regular_tetrahedron():
    s = 2.0e-3
    t = regular_tetrahedron(s)
    mp = t.mass_properties(RHO)
    np.testing.assert_allclose(np.linalg.norm(t.vertices[t.faces] - np.roll(t.vertices[t.faces], 1, axis=1), axis=2),
                               s, rtol=1e-15)
    volume = s**3 / (6.0 * math.sqrt(2.0))
    assert abs(mp.volume / volume - 1.0) < 1e-15  # measured 2.2e-16
    # about any axis through the centroid: m s^2 / 20 (isotropic); measured 0
    assert rel(mp.inertia, np.eye(3) * mp.mass * s * s / 20.0) < 1e-15
    np.testing.assert_allclose(mp.centre_of_mass, 0.0, atol=1e-18)


def test_a_moved_and_turned_box_keeps_its_moments_and_turns_its_axes():
    a, b, c = 3.0e-3, 2.0e-3, 0.5e-3
    base = box(a, b, c).mass_properties(RHO)
    r = rotation([1.0, 2.0, -0.5], 0.7)
    offset = np.array([5e-3, -1e-3, 2e-3])
    moved = box(a, b, c).rotated(r).translated(offset)
    mp = moved.mass_properties(RHO)
    assert rel(mp.principal_moments, base.principal_moments) < 1.2e-15  # measured 3.8e-16
    np.testing.assert_allclose(mp.centre_of_mass, offset, rtol=0, atol=1e-18)
    # the same axes turned by r, each up to its sign; measured 2.2e-16
    dots = np.abs(np.sum(mp.principal_axes * (r @ base.principal_axes), axis=0))
    np.testing.assert_allclose(dots, 1.0, rtol=0, atol=1e-15)
    assert rel(mp.inertia, r @ base.inertia @ r.T) < 1e-15  # measured 3.4e-16
    assert np.linalg.det(mp.principal_axes) == pytest.approx(1.0, abs=1e-15)  # measured 2.2e-16


def test_the_principal_frame_is_right_handed_and_sorted():
    rng = np.random.default_rng(5)
    for _ in range(20):
        a = rng.normal(size=(3, 3))
        moments, axes = principal_frame(a @ a.T)
        assert np.all(np.diff(moments) >= 0)
        assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(axes @ np.diag(moments) @ axes.T, a @ a.T, atol=1e-13 * np.abs(a @ a.T).max())


def test_the_hull_of_random_points_against_trimesh(trimesh):
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(60, 3)) * [2e-3, 1e-3, 0.5e-3] + [1e-3, 0.0, -3e-3]
    hull = Polyhedron.from_corners(pts)
    mp = hull.mass_properties(RHO)
    ref = trimesh.Trimesh(vertices=hull.vertices, faces=hull.faces, process=False)
    ref.density = RHO
    props = ref.mass_properties
    assert ref.is_volume
    assert hull.n_faces == 36
    assert abs(mp.volume / props["volume"] - 1.0) < 1e-15  # measured 2.2e-16
    assert abs(mp.mass / props["mass"] - 1.0) < 1e-15  # measured 2.2e-16
    assert rel(mp.centre_of_mass, props["center_mass"]) < 1e-15  # measured 5.9e-17
    assert rel(mp.inertia, props["inertia"]) < 1e-15  # measured 8.2e-18
    # every input point lies in the hull: none outside a face's plane
    depth = np.einsum("fk,pfk->pf", hull.face_normals, pts[:, None, :] - hull.vertices[hull.faces[:, 0]][None])
    assert depth.max() < 1e-18  # measured 1.1e-19 m; the round-off of 5 mm is 1.1e-18 m


def test_the_convex_hull_of_corners_and_interior_points():
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    inner = np.array([[0.5, 0.5, 0.5], [0.2, 0.3, 0.4], [0.5, 0.5, 1.0]])  # inside, and on a face
    cube = Polyhedron.from_corners(np.vstack([corners, inner]))
    assert cube.n_vertices == 8 and cube.volume == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(cube.centroid, 0.5, rtol=1e-15)
    with pytest.raises(GeometryError, match="span no volume"):
        Polyhedron.from_corners(corners[[0, 2, 4, 6]])  # x = 0: one plane
    with pytest.raises(GeometryError, match="at least 4 corners"):
        Polyhedron.from_corners(corners[:3])
    mm = Polyhedron.from_corners(corners, units="mm")
    assert mm.volume == pytest.approx(1e-9, rel=1e-15)


# ---------------------------------------------------------------- validation


@pytest.fixture
def cube():
    c = box(1.0, 1.0, 1.0)
    return np.array(c.vertices), np.array(c.faces)


def test_a_cube_with_a_face_removed_is_not_closed(cube):
    v, f = cube
    with pytest.raises(GeometryError, match=r"not closed: edge \d+-\d+ is shared by 1 face"):
        Polyhedron(v, f[1:])


def test_a_cube_with_a_face_flipped_is_not_consistently_oriented(cube):
    v, f = cube
    f[3] = f[3][[0, 2, 1]]
    with pytest.raises(GeometryError, match=r"not consistently oriented: faces \d+ and \d+ both traverse "
                                            r"edge \d+->\d+ in the same direction"):
        Polyhedron(v, f)


def test_two_overlapping_cubes_in_one_mesh_self_intersect(cube):
    v, f = cube
    with pytest.raises(GeometryError, match=r"self-intersecting: faces \d+ .* and \d+ .* intersect"):
        Polyhedron(np.vstack([v, v + 0.5]), np.vstack([f, f + 8]))
    # touching along a face counts too
    with pytest.raises(GeometryError, match="self-intersecting"):
        Polyhedron(np.vstack([v, v + [1.0, 0.0, 0.0]]), np.vstack([f, f + 8]))
    # apart, they are two shells
    with pytest.raises(GeometryError, match="2 separate shells"):
        Polyhedron(np.vstack([v, v + 2.0]), np.vstack([f, f + 8]))


def _split_edge(v, f, lift):
    """The cube with the midpoint m of the first edge a-b of face 0 = (a, b, c) as a new
    vertex: face 0 becomes (a, m, c), (m, b, c), and the face (a, b, m) closes the gap. The
    mesh is closed and consistently oriented; (a, b, m) has zero area unless m is lifted
    off the edge by ``lift`` (outward from the cube's centre)."""
    a, b, c = f[0]
    m = len(v)
    mid = 0.5 * (v[a] + v[b])
    out = mid - v.mean(axis=0)
    vm = np.vstack([v, mid + lift * out / np.linalg.norm(out)])
    return vm, np.vstack([f[1:], [[a, m, c], [m, b, c], [a, b, m]]])


def test_a_zero_area_face_is_degenerate(cube):
    v, f = cube
    with pytest.raises(GeometryError, match=r"face 13 \[\d+, \d+, 8\] is degenerate: zero area"):
        Polyhedron(*_split_edge(v, f, 0.0))
    # the same mesh with the new vertex lifted off the edge is valid: the zero area was the only fault
    bump = Polyhedron(*_split_edge(v, f, 1e-3))
    assert bump.volume > 1.0
    g = f.copy()
    g[0, 1] = g[0, 0]
    with pytest.raises(GeometryError, match="face 0 .* is degenerate: it repeats a vertex"):
        Polyhedron(v, g)


def test_an_inward_mesh_is_turned_outward(cube):
    v, f = cube
    inward = Polyhedron(v, f[:, [0, 2, 1]])
    assert inward.was_inward
    np.testing.assert_array_equal(inward.faces, f)  # (a, c, b) reversed is (a, b, c) again
    assert inward.volume == pytest.approx(1.0, rel=1e-15)


def test_the_inputs_errors(cube):
    v, f = cube
    with pytest.raises(GeometryError, match="outside 0..7"):
        Polyhedron(v, np.vstack([f[:-1], [[0, 1, 9]]]))
    with pytest.raises(GeometryError, match="vertex 8 belongs to no face"):
        Polyhedron(np.vstack([v, [5.0, 5.0, 5.0]]), f)
    with pytest.raises(GeometryError, match=r"\(N, 3\) array"):
        Polyhedron(v[:, :2], f)
    w = v.copy()
    w[2, 1] = np.nan
    with pytest.raises(GeometryError, match="vertex 2 is not finite"):
        Polyhedron(w, f)
    with pytest.raises(GeometryError, match="density must be finite and positive"):
        mass_properties(Polyhedron(v, f), -1.0)


# ---------------------------------------------------------------- files


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply"])
def test_a_mesh_file_gives_the_same_properties(trimesh, tmp_path, suffix):
    # corners on a grid of 1/256 mm, exact in the float32 of STL and in the digits of OBJ
    rng = np.random.default_rng(3)
    pts = rng.integers(-512, 512, size=(40, 3)) / 256.0
    mem = Polyhedron.from_corners(pts, units="mm")
    path = tmp_path / f"particle.{suffix}"
    trimesh.Trimesh(vertices=mem.vertices / 1e-3, faces=mem.faces, process=False).export(path)
    read = Polyhedron.from_mesh(path, units="mm")
    assert read.n_faces == mem.n_faces and read.n_vertices == mem.n_vertices
    a, b = mem.mass_properties(RHO), read.mass_properties(RHO)
    # measured: 0 for OBJ and PLY (the same vertices); STL (merged vertices in another order)
    # 1.1e-16 (volume), 1.9e-16 (centre), 2.3e-17 (inertia)
    assert abs(a.volume / b.volume - 1.0) < 1e-15
    assert rel(a.centre_of_mass, b.centre_of_mass) < 1e-15
    assert rel(a.inertia, b.inertia) < 1e-15


def test_a_missing_mesh_file(tmp_path):
    with pytest.raises(GeometryError, match="no mesh file"):
        Polyhedron.from_mesh(tmp_path / "none.stl")
