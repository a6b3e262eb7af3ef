"""Tests of erosion.geometry.polygon and erosion.geometry.shapes (conventions: docs/geometry.md)."""

import math

import numpy as np
import pytest

from erosion.geometry import polygon as geometry, shapes
from erosion.geometry.polygon import GeometryError, Polygon

SWEEP = np.arange(-180, 180, 30)  # the paper's orientation sweep


def descriptors(poly, theta, alpha=90.0):
    return geometry.place(poly, theta, alpha, 100.0, 0.0).descriptors()


def lowest_edges(placed_vertices, k):
    """Edges from vertex k to its two neighbours."""
    v = np.asarray(placed_vertices)
    n = len(v)
    return v[(k - 1) % n] - v[k], v[(k + 1) % n] - v[k]


# ---------------------------------------------------------------- section


def test_square_closed_forms():
    a = 2.5e-3
    p = Polygon.from_vertices([[1, 2], [1 + a, 2], [1 + a, 2 + a], [1, 2 + a]])
    assert p.area == pytest.approx(a * a, rel=1e-12)
    np.testing.assert_allclose(p.centroid, [1 + a / 2, 2 + a / 2], rtol=1e-12)
    assert p.perimeter == pytest.approx(4 * a, rel=1e-12)
    ixx, iyy, ixy = p.second_moments
    assert ixx == pytest.approx(a**4 / 12, rel=1e-9)
    assert iyy == pytest.approx(a**4 / 12, rel=1e-9)
    assert ixy == pytest.approx(0.0, abs=1e-9 * a**4)
    assert p.polar_moment == pytest.approx(a**4 / 6, rel=1e-9)
    np.testing.assert_allclose(p.interior_angles, 90.0)
    assert p.shape_factor == pytest.approx(math.pi / 4, rel=1e-12)


@pytest.mark.parametrize("acute", [30.0, 60.0, 75.0])
def test_rhombus_closed_forms(acute):
    s = 5.46e-3
    p = shapes.rhombus(s, acute)
    a = math.radians(acute)
    area = s * s * math.sin(a)
    assert p.area == pytest.approx(area, rel=1e-12)
    np.testing.assert_allclose(p.centroid, 0.0, atol=1e-15)
    d1, d2 = 2 * s * math.cos(a / 2), 2 * s * math.sin(a / 2)
    ixx, iyy, _ = p.second_moments
    assert ixx == pytest.approx(d2 * d1**3 / 48, rel=1e-9)  # long diagonal along y
    assert iyy == pytest.approx(d1 * d2**3 / 48, rel=1e-9)
    assert p.polar_moment == pytest.approx(area * s * s / 6, rel=1e-9)
    np.testing.assert_allclose(
        p.interior_angles, [acute, 180 - acute, acute, 180 - acute], atol=1e-9
    )
    assert p.shape_factor == pytest.approx(math.pi * math.sin(a) / 4, rel=1e-12)


def test_triangle_closed_forms():
    tri = np.array([[0.0, 0.0], [4e-3, 0.0], [1e-3, 3e-3]])
    p = shapes.triangle(vertices=tri)
    a2 = sum(np.sum((tri[i] - tri[(i + 1) % 3]) ** 2) for i in range(3))
    assert p.area == pytest.approx(6e-6, rel=1e-12)
    np.testing.assert_allclose(p.centroid, tri.mean(axis=0), rtol=1e-12)
    # polar moment of a triangle about its centroid: A (a^2 + b^2 + c^2) / 36
    assert p.polar_moment == pytest.approx(p.area * a2 / 36, rel=1e-9)
    assert p.interior_angles.sum() == pytest.approx(180.0)

    s = 1e-3
    eq = shapes.triangle(s)
    assert eq.area == pytest.approx(math.sqrt(3) / 4 * s * s, rel=1e-12)
    assert eq.polar_moment == pytest.approx(math.sqrt(3) * s**4 / 48, rel=1e-9)
    np.testing.assert_allclose(eq.interior_angles, 60.0)
    np.testing.assert_allclose(eq.edge_lengths, s, rtol=1e-12)


def test_regular_polygon_and_shape_factor():
    r = 1e-3
    for n in (3, 5, 8, 64):
        p = shapes.regular_polygon(n, r)
        assert p.area == pytest.approx(0.5 * n * r * r * math.sin(2 * math.pi / n))
        np.testing.assert_allclose(p.centroid, 0.0, atol=1e-15)
        np.testing.assert_allclose(p.vertices[0], [0.0, -r], atol=1e-15)
    assert shapes.regular_polygon(256, r).shape_factor == pytest.approx(1.0, abs=1e-4)  # 1 - 5.0e-5 (polygon)
    assert shapes.square(1.0).shape_factor == pytest.approx(math.pi / 4)


def test_units():
    p_mm = Polygon.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]], units="mm")
    assert p_mm.area == pytest.approx(1e-6)
    p_um = Polygon.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]], units="um")
    assert p_um.area == pytest.approx(1e-12)
    with pytest.raises(GeometryError, match="unknown units 'inch'"):
        Polygon.from_vertices([[0, 0], [1, 0], [1, 1]], units="inch")


def test_clockwise_is_normalised_to_ccw():
    cw = [[0, 0], [0, 1], [1, 1], [1, 0]]
    p = Polygon.from_vertices(cw)
    assert p.was_clockwise
    assert p.area > 0
    np.testing.assert_array_equal(p.vertices, np.array(cw, float)[[0, 3, 2, 1]])
    ccw = Polygon.from_vertices(p.vertices)
    assert not ccw.was_clockwise
    np.testing.assert_array_equal(ccw.vertices, p.vertices)


def test_reflex_vertex_angle():
    # arrowhead (non-convex): vertex 2 is reflex
    p = Polygon.from_vertices([[0, 0], [2, 1], [0, 0.5], [-2, 1]])
    ang = p.interior_angles
    assert ang.sum() == pytest.approx(360.0)
    assert ang[2] > 180.0
    assert np.sum(ang > 180.0) == 1


def test_mass_properties():
    a, rho, b = 2e-3, 7850.0, 1e-3
    m = geometry.mass_properties(shapes.square(a), rho, b)
    assert m.mass == pytest.approx(rho * a * a * b)
    assert m.moment_of_inertia == pytest.approx(rho * b * a**4 / 6)
    assert m.moment_of_inertia == pytest.approx(m.mass * a * a / 6)
    assert m.volume == pytest.approx(a * a * b)
    with pytest.raises(GeometryError, match="density"):
        geometry.mass_properties(shapes.square(a), -1.0, b)
    with pytest.raises(GeometryError, match="thickness"):
        geometry.mass_properties(shapes.square(a), rho, 0.0)


# ------------------------------------------------------------- boundary


OUTLINES = {
    "square": shapes.square(1e-3),
    "rhombus": shapes.rhombus(5.46e-3, 60.0),
    "L-shape": Polygon.from_vertices(
        [[0, 0], [3, 0], [3, 1], [1, 1], [1, 2.5], [0, 2.5]], units="mm"
    ),
    "particle_A": shapes.particle_A(),
    "particle_B": shapes.particle_B(),
    "particle_C": shapes.particle_C(),
}


@pytest.mark.parametrize("name", list(OUTLINES))
def test_boundary_points(name):
    poly = OUTLINES[name]
    spacing = poly.perimeter / 97.3
    bp = geometry.boundary_points(poly, spacing)
    k = len(bp.points)
    # corners kept, in order, as points
    np.testing.assert_array_equal(bp.points[bp.corner_index], poly.vertices)
    assert bp.corner_index[0] == 0
    assert np.all(np.diff(bp.corner_index) > 0)
    assert bp.is_corner.sum() == poly.n_vertices
    # spacing: every gap (wrapping round) at most the spacing, equal per edge
    gaps = np.hypot(*(np.roll(bp.points, -1, axis=0) - bp.points).T)
    assert gaps.max() <= spacing * (1 + 1e-12)
    counts = np.ceil(poly.edge_lengths / spacing)
    assert k == counts.sum()
    # Surface_List neighbours with wrap-around
    np.testing.assert_array_equal(bp.neighbours[0], [k - 1, 1])
    np.testing.assert_array_equal(bp.neighbours[-1], [k - 2, 0])
    # unit normals, Eq. 7
    np.testing.assert_allclose(np.hypot(*bp.normals.T), 1.0, rtol=1e-12)
    d = bp.points[bp.neighbours[:, 1]] - bp.points[bp.neighbours[:, 0]]
    np.testing.assert_allclose(np.sum(bp.normals * d, axis=1), 0.0, atol=1e-12 * spacing)
    # outward: +eps n outside, -eps n inside
    eps = 1e-3 * spacing
    assert not poly.contains(bp.points + eps * bp.normals).any()
    assert poly.contains(bp.points - eps * bp.normals).all()


def test_boundary_normals_on_edges_and_corners():
    bp = geometry.boundary_points(shapes.square(1.0), 0.25)
    edge = ~bp.is_corner
    # on the bottom edge of the square the normal is exactly -y
    bottom = edge & np.isclose(bp.points[:, 1], -0.5)
    assert bottom.sum() == 3
    np.testing.assert_allclose(bp.normals[bottom], [[0.0, -1.0]] * 3, atol=1e-15)
    # at a corner with equal spacing on both edges: the bisector
    np.testing.assert_allclose(bp.normals[0], [-math.sqrt(0.5), -math.sqrt(0.5)])


def test_boundary_spacing_errors():
    with pytest.raises(GeometryError, match="spacing"):
        geometry.boundary_points(shapes.square(1.0), 0.0)
    bp = geometry.boundary_points(shapes.square(1.0), 10.0)  # coarser than an edge
    assert len(bp.points) == 4


# --------------------------------------------------------------- invalid


@pytest.mark.parametrize(
    "vertices, message",
    [
        ([[0, 0], [1, 0]], "at least 3 vertices, got 2"),
        ([[0, 0], [1, np.nan], [0, 1]], "vertex 1 is not finite"),
        ([[0, 0], [1, np.inf], [0, 1]], "vertex 1 is not finite"),
        ([[0, 0], [1, 0], [2, 0]], "zero area: all vertices are collinear"),
        ([[0, 0], [1, 0], [3, 0], [2, 0]], "zero area"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting: edges 0-1 and 2-3 intersect"),
        ([[0, 0], [2, 0], [2, 1], [1, -1], [0, 1]], "edges 0-1 and 2-3 intersect"),
        ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], "edges 0-1 and 2-3 intersect"),
        ([[0, 0], [2, 0], [1, 0], [1, 1]], "edges 0-1 and 1-2 overlap"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "vertices 1 and 2 coincide"),
        ([[0, 0], [1, 0], [0, 1], [0, 0]], "vertices 3 and 0 coincide.*do not repeat vertex 0"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"\(N, 2\) array"),
        ([["a", 0], [1, 0], [0, 1]], "not numeric"),
    ],
)
def test_bad_polygons(vertices, message):
    with pytest.raises(GeometryError, match=message):
        Polygon.from_vertices(vertices)


def test_geometry_error_is_value_error():
    assert issubclass(GeometryError, ValueError)


# ------------------------------------------------------------- placement


@pytest.mark.parametrize("theta", [-180.0, -123.4, -30.0, 0.0, 17.0, 90.0, 150.0])
@pytest.mark.parametrize("alpha", [30.0, 90.0, 135.0])
def test_place(theta, alpha):
    poly = shapes.particle_B()
    gap = 3.7e-6
    pl = geometry.place(poly, theta, alpha, 85.0, gap, x_centroid=1e-3)
    assert pl.vertices[:, 1].min() == gap  # exactly
    assert pl.centroid[0] == pytest.approx(1e-3)
    np.testing.assert_allclose(pl.polygon.centroid, pl.centroid, atol=1e-15)
    assert pl.polygon.area == pytest.approx(poly.area, rel=1e-12)
    a = math.radians(alpha)
    np.testing.assert_allclose(pl.velocity, 85.0 * np.array([math.cos(a), -math.sin(a)]), atol=1e-12)
    # orientation: reference line centroid -> vertex 0 at theta from -Y, CCW
    r = pl.vertices[0] - pl.centroid
    np.testing.assert_allclose(
        r / np.hypot(*r), [math.sin(math.radians(theta)), -math.cos(math.radians(theta))], atol=1e-12
    )


def test_place_orientation_is_absolute():
    sq = shapes.square(1e-3)
    a = geometry.place(sq, 20.0, 30.0, 1.0, 0.0)
    b = geometry.place(sq.rotated(33.0), 20.0, 30.0, 1.0, 0.0)
    c = geometry.place(sq, 20.0 + 360.0, 30.0, 1.0, 0.0)
    np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-15)
    np.testing.assert_allclose(a.vertices, c.vertices, atol=1e-15)
    # theta = 0: the reference vertex straight below the centroid, lowest
    z = geometry.place(sq, 0.0, 90.0, 1.0, 0.0)
    assert z.vertices[0, 0] == pytest.approx(z.centroid[0], abs=1e-15)
    assert np.argmin(z.vertices[:, 1]) == 0
    # theta = +90: the reference vertex points in +x (CCW rotation)
    n = geometry.place(sq, 90.0, 90.0, 1.0, 0.0)
    assert np.argmax(n.vertices[:, 0]) == 0


def test_place_errors():
    sq = shapes.square(1e-3)
    with pytest.raises(GeometryError, match="impact angle"):
        geometry.place(sq, 0.0, 0.0, 1.0, 0.0)
    with pytest.raises(GeometryError, match="gap"):
        geometry.place(sq, 0.0, 30.0, 1.0, -1.0)
    with pytest.raises(GeometryError, match="speed"):
        geometry.place(sq, 0.0, 30.0, -1.0, 0.0)
    with pytest.raises(GeometryError, match="reference_vertex"):
        geometry.place(sq, 0.0, 30.0, 1.0, 0.0, reference_vertex=4)


# ----------------------------------------------------------- descriptors


def test_square_corner_down_normal_impact():
    # vertex 0 of shapes.square is a corner: theta = 0 is corner-down
    d = descriptors(shapes.square(1e-3), 0.0, alpha=90.0)
    assert d.vertex == 0
    assert d.angularity_deg == pytest.approx(90.0)
    assert d.offset_deg == pytest.approx(0.0, abs=1e-9)
    assert d.rake_deg == pytest.approx(-45.0)
    # symmetric: the trailing edge makes the same angle with the vertical
    pl = geometry.place(shapes.square(1e-3), 0.0, 90.0, 1.0, 0.0)
    e_prev, e_next = lowest_edges(pl.vertices, 0)
    tilt = [math.degrees(math.atan2(abs(e[0]), e[1])) for e in (e_prev, e_next)]
    assert tilt == pytest.approx([45.0, 45.0])
    # and travelling in -x gives the same descriptors by mirror symmetry
    m = geometry.impact_descriptors(pl.vertices, [-1.0, -1.0])
    assert m.rake_deg == pytest.approx(-45.0)
    assert m.direction == -1


def test_square_face_down_picks_front_corner():
    # theta = 45: a face is flat on the surface; the front corner impacts
    pl = geometry.place(shapes.square(1e-3), 45.0, 30.0, 1.0, 0.0)
    d = pl.descriptors()
    level = np.flatnonzero(np.isclose(pl.vertices[:, 1], 0.0, atol=1e-15))
    assert len(level) == 2
    assert d.vertex == level[np.argmax(pl.vertices[level, 0])]
    assert d.rake_deg == pytest.approx(0.0, abs=1e-9)
    assert d.offset_deg == pytest.approx(45.0)  # centroid behind the front corner


def test_square_leading_face_leaning_forward_10deg():
    # theta = 35: the leading face leans forward (over +x) by 10 deg -> rake -10
    pl = geometry.place(shapes.square(1e-3), 35.0, 30.0, 100.0, 0.0)
    d = pl.descriptors()
    lead = pl.vertices[d.leading_vertex] - pl.vertices[d.vertex]
    assert lead[0] > 0 and lead[1] > 0  # goes up and forward
    assert math.degrees(math.atan2(lead[0], lead[1])) == pytest.approx(10.0)
    assert d.rake_deg == pytest.approx(-10.0)
    assert d.angularity_deg == pytest.approx(90.0)
    assert d.offset_deg == pytest.approx(35.0)
    # rotating the other way leans it further forward: theta = 0..45 gives -45..0
    for theta in (0.0, 10.0, 20.0, 44.0):
        assert descriptors(shapes.square(1e-3), theta, 30.0).rake_deg == pytest.approx(theta - 45.0)


def test_positive_rake_rhombus():
    # acute rhombus (60 deg), acute corner down, turned CCW by 40 deg: the
    # leading edge leans back against the travel by 10 deg -> rake +10
    pl = geometry.place(shapes.rhombus(1e-3, 60.0), 40.0, 30.0, 100.0, 0.0)
    d = pl.descriptors()
    assert d.vertex == 0
    lead = pl.vertices[d.leading_vertex] - pl.vertices[d.vertex]
    assert lead[0] < 0 and lead[1] > 0  # up and backwards
    assert d.rake_deg == pytest.approx(10.0)
    assert d.offset_deg == pytest.approx(40.0)


@pytest.mark.parametrize("acute", [30.0, 45.0, 60.0, 80.0])
def test_rhombus_acute_corner_down(acute):
    d = descriptors(shapes.rhombus(5.46e-3, acute), 0.0, alpha=50.0)
    assert d.vertex == 0
    assert d.angularity_deg == pytest.approx(acute)
    assert d.rake_deg == pytest.approx(-acute / 2)
    assert d.offset_deg == pytest.approx(0.0, abs=1e-9)


def test_offset_angle_sign():
    sq = shapes.square(1e-3)
    for theta in (-30.0, -10.0, 10.0, 30.0):
        pl = geometry.place(sq, theta, 30.0, 1.0, 0.0)
        d = pl.descriptors()
        assert d.offset_deg == pytest.approx(theta)
        # negative gamma <=> centroid ahead of the vertex (in +x)
        assert (d.offset_deg < 0) == (pl.centroid[0] > d.point[0])


def test_descriptors_invariants_over_sweep():
    for poly in (shapes.particle_A(), shapes.particle_B(), shapes.particle_C()):
        for theta in np.arange(-180, 180, 7.5):
            pl = geometry.place(poly, theta, 30.0, 1.0, 0.0)
            d = pl.descriptors()
            assert pl.vertices[d.vertex, 1] == 0.0  # the lowest vertex
            assert -90.0 - 1e-9 <= d.rake_deg <= 90.0 - d.angularity_deg + 1e-9
            assert d.angularity_deg == pytest.approx(poly.interior_angles[d.vertex])
            # mirrored particle travelling in -x has the same descriptors
            mv = pl.vertices * [-1.0, 1.0]
            m = geometry.impact_descriptors(mv, pl.velocity * [-1.0, 1.0])
            assert m.rake_deg == pytest.approx(d.rake_deg, abs=1e-9)
            assert m.offset_deg == pytest.approx(d.offset_deg, abs=1e-9)
            assert m.angularity_deg == pytest.approx(d.angularity_deg)


def test_descriptors_need_downward_velocity():
    pl = geometry.place(shapes.square(1e-3), 0.0, 30.0, 1.0, 0.0)
    with pytest.raises(GeometryError, match="no downward component"):
        geometry.impact_descriptors(pl.vertices, [1.0, 0.0])


def test_descriptors_report_input_order_for_clockwise_vertices():
    pl = geometry.place(shapes.particle_A(), 30.0, 30.0, 1.0, 0.0)
    d = pl.descriptors()
    cw = pl.vertices[::-1]
    dcw = geometry.impact_descriptors(cw, pl.velocity)
    np.testing.assert_array_equal(cw[dcw.vertex], pl.vertices[d.vertex])
    np.testing.assert_array_equal(cw[dcw.leading_vertex], pl.vertices[d.leading_vertex])
    assert dcw.rake_deg == pytest.approx(d.rake_deg)


# ------------------------------------------------------------ stand-ins


@pytest.mark.parametrize(
    "name, sf", [("particle_A", 0.7195), ("particle_B", 0.4699), ("particle_C", 0.3695)]
)
def test_stand_in_shape_factors_and_size(name, sf):
    p = shapes.get(name)
    # the shape factors are given to 4 decimals: half the last digit (measured 2.1e-6 at most)
    assert p.shape_factor == pytest.approx(sf, abs=5e-5)
    assert 5 <= p.n_vertices <= 8
    assert p.feret_diameters[1] == pytest.approx(shapes.STAND_IN_SIZE, rel=5e-6)  # measured 1.7e-6
    np.testing.assert_allclose(p.centroid, 0.0, atol=1e-9)
    q = shapes.get(name, size=1e-3)
    assert q.feret_diameters[1] == pytest.approx(1e-3)
    assert q.shape_factor == pytest.approx(p.shape_factor, rel=1e-12)


def test_particle_A_rake_range():
    a = shapes.particle_A()
    rakes = [descriptors(a, t, 30.0).rake_deg for t in SWEEP]
    assert min(rakes) == pytest.approx(-83.88, abs=0.01)
    assert max(rakes) == pytest.approx(-30.08, abs=0.01)


def test_particle_B_rakes():
    b = shapes.particle_B()
    assert descriptors(b, 30.0, 30.0).rake_deg == pytest.approx(15.70, abs=0.01)
    assert descriptors(b, -90.0, 30.0).rake_deg == pytest.approx(-14.22, abs=0.01)
    rakes = [descriptors(b, t, 30.0).rake_deg for t in SWEEP]
    a_rakes = [descriptors(shapes.particle_A(), t, 30.0).rake_deg for t in SWEEP]
    assert max(rakes) > 0 and max(rakes) - min(rakes) > max(a_rakes) - min(a_rakes)


def test_particle_C_angularity_and_slenderness():
    a, b, c = shapes.particle_A(), shapes.particle_B(), shapes.particle_C()
    assert c.interior_angles.min() == pytest.approx(46.49, abs=0.01)
    assert int(np.argmin(c.interior_angles)) == 0
    assert a.interior_angles.min() > b.interior_angles.min() > c.interior_angles.min()
    assert c.elongation > b.elongation > a.elongation
    d = [descriptors(c, t, 30.0) for t in (0.0, 30.0, 60.0)]
    assert [x.vertex for x in d] == [0, 0, 0]
    assert all(x.angularity_deg == pytest.approx(46.49, abs=0.01) for x in d)
    assert d[0].rake_deg < d[1].rake_deg < d[2].rake_deg


def test_registry():
    assert set(shapes.names()) >= {
        "square", "rhombus", "triangle", "regular_polygon",
        "particle_A", "particle_B", "particle_C",
    }
    assert shapes.get("SQUARE", side=1.0).area == pytest.approx(1.0)
    assert shapes.get("rhombus", side=1.0, acute_angle_deg=60).n_vertices == 4
    with pytest.raises(GeometryError, match="unknown shape 'hexagon'"):
        shapes.get("hexagon")
    with pytest.raises(GeometryError, match="bad parameters for shape 'square'"):
        shapes.get("square", length=1.0)
    with pytest.raises(GeometryError, match="acute angle"):
        shapes.rhombus(1.0, 120.0)
