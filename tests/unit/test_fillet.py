"""Rounded particle corners (particle.corner_radius_mm, erosion.geometry.fillet)."""

import math

import numpy as np
import pytest

from erosion import case
from erosion.geometry import fillet
from erosion.geometry.polygon import GeometryError, Polygon, boundary_points
from erosion.impact import driver

SIDE, R = 2.0e-3, 0.3e-3


def square():
    return Polygon.from_vertices([[0, 0], [SIDE, 0], [SIDE, SIDE], [0, SIDE]])


def test_fillet_points_lie_on_arcs_tangent_to_both_edges():
    out = fillet.fillet(square(), R, 0.05e-3).vertices
    # every point on the outline of the rounded square: on an edge, or at distance R from
    # the centre of its corner's arc (the centres R in from both edges)
    centres = np.array([[R, R], [SIDE - R, R], [SIDE - R, SIDE - R], [R, SIDE - R]])
    on_edge = np.isclose(out, 0, atol=1e-15) | np.isclose(out, SIDE, atol=1e-15)
    arc = ~on_edge.any(axis=1)
    d = np.linalg.norm(out[arc, None, :] - centres[None], axis=2).min(axis=1)
    assert arc.sum() > 4 * 3 and np.allclose(d, R, rtol=1e-12)
    # the tangent points: R from each corner along each edge, and no point beyond them
    for p in ([R, 0], [SIDE - R, 0], [SIDE, R], [SIDE, SIDE - R], [SIDE - R, SIDE], [R, SIDE], [0, SIDE - R], [0, R]):
        assert np.min(np.linalg.norm(out - p, axis=1)) < 1e-15
    assert np.min(np.linalg.norm(out[:, None, :] - square().vertices[None], axis=2)) > 0.4 * R
    assert fillet.tangent_lengths(square(), R) == pytest.approx([R] * 4, rel=1e-12)


@pytest.mark.parametrize("step", [0.2e-3, 0.05e-3, 0.01e-3])
def test_area_of_a_rounded_square(step):
    out = fillet.fillet(square(), R, step)
    m = max(math.ceil(R * math.pi / 2 / step - 1e-9), 4)  # chords per quarter arc
    assert len(out) == 4 * (m + 1)
    # exactly: each corner loses R^2 less the m triangles of its inscribed arc
    exact_discrete = SIDE**2 - 4 * (R**2 - 0.5 * m * R**2 * math.sin(math.pi / 2 / m))
    assert out.area == pytest.approx(exact_discrete, rel=1e-12)
    # and the true arcs' s^2 - (4 - pi) r^2 to the chords' sag: 2 r^2 (x - sin x) per corner, x = pi/2/m
    x = math.pi / 2 / m
    assert abs(out.area - (SIDE**2 - (4 - math.pi) * R**2)) <= 4 * 0.5 * m * R**2 * (x - math.sin(x)) * (1 + 1e-9)
    assert np.allclose(out.centroid, [SIDE / 2, SIDE / 2], rtol=0, atol=1e-15)
    # chord sag below the step and below 0.02 r
    assert R * (1 - math.cos(x / 2)) <= min(step**2 / (8 * R) * 1.01, 0.02 * R)


def test_zero_radius_is_the_polygon_itself():
    p = square()
    assert fillet.fillet(p, 0.0, 1e-4) is p


def test_reflex_corner_is_filled():
    # an L shape: the reflex corner at (1, 1) gets material (the fillet's centre lies outside)
    el = Polygon.from_vertices(np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]) * 1e-3)
    r = 0.2e-3
    out = fillet.fillet(el, r, 0.01e-3)
    # 5 convex corners lose (1 - pi/4) r^2 each, the reflex one gains as much; the chords
    # (m per arc, x = pi/2/m) cut r^2 m (x - sin x) / 2 off each convex arc and add it to the
    # reflex one (its centre lies outside: the chords bulge into the empty side)
    m = math.ceil(r * math.pi / 2 / 0.01e-3 - 1e-9)
    x = math.pi / 2 / m
    chords = (5 - 1) * 0.5 * m * r**2 * (x - math.sin(x))
    assert out.area == pytest.approx(el.area - 4 * (1 - math.pi / 4) * r**2 - chords, rel=1e-10)


def test_radius_that_does_not_fit_is_refused():
    r_max, i = fillet.max_radius(square())
    assert r_max == pytest.approx(SIDE / 2, rel=1e-12)
    fillet.fillet(square(), r_max, 1e-4)  # the largest: a disc of chords
    with pytest.raises(GeometryError, match="at most"):
        fillet.fillet(square(), 1.01 * r_max, 1e-4)


def study_b(**sets):
    c = case.load("study")
    # the placement at t = 0: with the flight skipped each outline would be moved on by its own flight time
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "impact.orientation_deg": 30,
                 "numerics.skip_flight": False, **sets}.items():
        c = case.apply_set(c, k, v)
    return driver.setup(case.resolve(c))


def test_rounded_particle_in_the_impact_setup():
    s0 = study_b(**{"particle.corner_radius_mm": 0.0})  # the sharp polygon (the study case rounds to 5 um)
    r = 0.005
    s = study_b(**{"particle.corner_radius_mm": r})
    # the descriptors and the placement come from the sharp corners
    for k in ("vertex", "rake_deg", "angularity_deg", "offset_deg"):
        assert getattr(s.descriptors, k) == getattr(s0.descriptors, k)
    assert np.array_equal(s.placement.vertices, s0.placement.vertices)
    # mass, inertia and the body frame follow the rounded outline
    rounded = Polygon.from_vertices(s.polygon.vertices)
    assert s.mass == pytest.approx(rounded.area * s0.mass / Polygon.from_vertices(s0.polygon.vertices).area,
                                   rel=1e-12)
    assert s.mass < s0.mass and s.inertia < s0.inertia
    assert np.allclose(rounded.centroid, 0.0, atol=1e-12 * 4e-4)
    # the rounded outline stays r (1/sin(A/2) - 1) off the sharp tip (A its interior angle), in the world
    tip = driver.body_vertices(s0, s0.body.state)[s0.descriptors.vertex]
    outline = driver.body_vertices(s, s.body.state)
    half = math.radians(s0.descriptors.angularity_deg) / 2
    assert np.min(np.linalg.norm(outline - tip, axis=1)) >= r * 1e-3 * (1 / math.sin(half) - 1) * (1 - 1e-9)
    assert np.allclose(np.linalg.norm(s.body.points, axis=0).max(), np.linalg.norm(s.polygon.vertices, axis=1).max())
    # every corner still tags its boundary points (the arc and h beyond it)
    tags = np.bincount(s.body.corners, minlength=7)
    assert np.all(tags[1:] >= np.bincount(s0.body.corners, minlength=7)[1:])


def _study_b_without_the_key():
    """The study case B 30 with particle.corner_radius_mm left out (its schema default), where the
    study file sets 5 um."""
    c = case.load("study")
    c["particle"].pop("corner_radius_mm", None)
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "impact.orientation_deg": 30,
                 "numerics.skip_flight": False}.items():
        c = case.apply_set(c, k, v)
    return driver.setup(case.resolve(c))


def test_zero_radius_is_the_sharp_setup_bitwise():
    s0, s = _study_b_without_the_key(), study_b(**{"particle.corner_radius_mm": 0.0})
    assert s0.case["particle"]["corner_radius_mm"] == 0.0  # the option is off unless a case sets it
    assert np.array_equal(s.body.points, s0.body.points) and np.array_equal(s.body.corners, s0.body.corners)
    assert s.mass == s0.mass and s.inertia == s0.inertia
    assert np.array_equal(s.body.state, s0.body.state)
    # the body frame as before the option: the placed sharp vertices less the centroid
    shift = np.array([s.case["impact"]["x_mm"] * 1e-3 - s.descriptors.point[0], 0.0])
    assert np.array_equal(s.polygon.vertices, (s.placement.vertices + shift) - (s.placement.centroid + shift))


def test_corner_radius_too_large_is_a_case_error():
    with pytest.raises(case.CaseError, match=r"particle.corner_radius_mm = 1.0: .*at most 0.0115\d* mm"):
        study_b(**{"particle.corner_radius_mm": 1.0})


def test_rigid_plastic_model_refuses_the_key():
    from erosion.rigidplastic import model as rp

    with pytest.raises(case.CaseError, match="--set particle.corner_radius_mm: the rigid-plastic model does not"):
        rp.check_keys(case.load("study"), "rigid-plastic", ["particle.corner_radius_mm"])
