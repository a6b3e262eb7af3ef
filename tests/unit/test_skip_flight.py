"""numerics.skip_flight: the particle's free flight down to the target done exactly, not stepped."""

import numpy as np
import pytest

from erosion import case
from erosion.errors import CaseError
from erosion.impact import driver
from erosion.model import solid

B = solid.BODY
SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * 1e-4


def _state(yc, vy, omega=0.0, theta=0.0):
    s = np.zeros(len(solid.BODY_NAMES))
    s[B.yc], s[B.vx], s[B.vy], s[B.omega], s[B.theta] = yc, 30.0, vy, omega, theta
    return s


def _lowest(t, st):
    from erosion.geometry import polygon as geometry

    v = geometry.pose(SQUARE, st[B.xc] + st[B.vx] * t, st[B.yc] + st[B.vy] * t, st[B.theta] + st[B.omega] * t)
    return v[:, 1].min()


def test_without_spin_the_flight_ends_where_the_straight_line_meets_the_level():
    st = _state(yc=5e-4, vy=-50.0)
    t = driver.flight_to(SQUARE, st, 1e-4, 1.0)
    assert t == pytest.approx((5e-4 - 1e-4 - 1e-4) / 50.0, rel=1e-12)


def test_with_spin_the_flight_stops_at_the_first_crossing_and_never_past_it():
    st = _state(yc=6e-4, vy=-20.0, omega=4.0e5, theta=0.3)
    level = 1e-4
    t = driver.flight_to(SQUARE, st, level, 1.0)
    assert t > 0.0
    ts = np.linspace(0.0, t, 2001)
    assert min(_lowest(u, st) for u in ts) >= level - 1e-12  # never below the level before t
    assert _lowest(t, st) - level <= 1e-6 * (_lowest(0.0, st) - level) + 1e-15


def test_a_particle_moving_away_or_already_there_is_not_moved():
    assert driver.flight_to(SQUARE, _state(yc=5e-4, vy=0.0), 1e-4, 1.0) == 0.0
    assert driver.flight_to(SQUARE, _state(yc=1.5e-4, vy=-50.0), 1e-4, 1.0) == 0.0


def _study(skip):
    c = case.load("study")
    # a 0.1 mm gap: 80 um of flight above the one spacing left, about 1,000 steps at 20 um
    for k, v in {"target.spacing_mm": 0.02, "target.length_mm": 0.8, "target.depth_mm": 0.2, "impact.x_mm": -0.2,
                 "impact.gap_mm": 0.1, "numerics.skip_flight": skip, "output.gif": False}.items():
        c = case.apply_set(c, k, v)
    return c


def test_setup_moves_the_particle_along_its_flight_and_leaves_the_target_as_it_is():
    a, b = driver.setup(_study(False)), driver.setup(_study(True))
    assert a.t_start == 0.0 and a.state.time == 0.0
    assert b.t_start > 0.0 and b.state.time == b.t_start
    for k in ("x", "v", "rho", "e", "tau", "mass", "h", "gcor"):
        assert np.array_equal(getattr(a.state, k), getattr(b.state, k)), k
    moved = b.body.state[[B.xc, B.yc]] - a.body.state[[B.xc, B.yc]]
    assert np.allclose(moved, b.t_start * a.body.state[[B.vx, B.vy]], rtol=1e-12, atol=0)
    # the lowest vertex ends one fine spacing above the contact range
    low = driver.body_vertices(b, b.body.state)[:, 1].min()
    assert low == pytest.approx(b.y_contact + b.d, abs=1e-6 * b.d)


def test_a_deck_refuses_the_skipped_flight(tmp_path):
    with pytest.raises(CaseError, match="numerics.skip_flight"):
        driver.write_deck(_study(True), tmp_path)


def test_the_skipped_flight_takes_fewer_steps_and_starts_where_the_contact_is_near(tmp_path):
    s = driver.run_impact(_study(True), tmp_path / "skip", quiet=True, threads=1)
    full = driver.run_impact(_study(False), tmp_path / "full", quiet=True, threads=1)
    assert s["t_start"] > 0.0 and full["t_start"] == 0.0
    assert s["n_steps"] < full["n_steps"]
    # the contact begins within a few steps of the same time
    dt = full["t_end"] / full["n_steps"]
    assert abs(s["contact_intervals"][0][0] - full["contact_intervals"][0][0]) < 3 * dt


def test_a_graded_target_at_rest_does_not_change_in_the_flight_it_skips():
    """What the skip rests on: stepping the target while the particle is still above it changes
    nothing (bitwise), except the sound speed, which the first step sets."""
    s = driver.setup(_study(False))
    st = s.state
    before = {k: np.copy(getattr(st, k)) for k in ("x", "v", "rho", "e", "p", "tau", "eps_p", "temp", "h", "gcor")}
    h = solid.advance(s.cfg, st, 200, body=s.body, box=s.box)
    assert h[:, solid.HIST.contacts].max() == 0  # still in flight
    for k, a in before.items():
        assert np.array_equal(getattr(st, k), a), k
    assert np.all(st.dv == 0) and np.all(st.drho == 0) and np.all(st.de == 0) and np.all(st.dtau == 0)


def _reach(s):
    """The driver's free-flight reach of every moving node: (roof, profile)."""
    from erosion.impact import flight

    st = s.state
    m = st.itype > 0
    reach = s.body.range * 0.5 * (st.h[m] + s.h) + 0.5 * s.d
    x0 = float((st.x[0][m] - reach).min())
    nb = int(np.ceil((float((st.x[0][m] + reach).max()) - x0) / s.d)) + 1
    return float((st.x[1][m] + reach).max()), (x0, s.d, flight.reach_profile(st.x[0][m], st.x[1][m], reach, x0, s.d,
                                                                             nb))


def test_a_flight_coming_back_is_skipped_to_just_before_its_touch_and_the_target_waits(tmp_path):
    """numerics.skip_return_flight: a particle in free flight that will come back within reach
    of the target is moved along its straight line, with the clock, to two sampling intervals
    before the first sampled touch; no node moves, and the particle is still clear there."""
    from erosion.impact import flight

    s = driver.setup(case.apply_set(_study(False), "numerics.skip_return_flight", True))
    run = driver.ImpactRun(s, tmp_path, quiet=True)
    b, st = s.body.state, s.state
    st.clock[2] = 1e-9  # the last step's size, as after some steps
    b[B.vx], b[B.vy], b[B.omega] = 10.0, -20.0, 2.0e4  # drifting along and down, spinning
    before = {k: getattr(st, k).copy() for k in ("x", "v", "tau")}
    pose0, t0 = b[[B.xc, B.yc, B.theta]].copy(), st.time
    run._outline = flight.outline_points(s.polygon.vertices, 2.0 * s.d)
    roof, profile = _reach(s)
    touch = flight.first_touch(run._outline, *b[[B.xc, B.yc, B.theta, B.vx, B.vy, B.omega]], roof, profile)
    assert touch is not None and touch[0] > 2 * touch[1] > 0.0
    run._skip_return_flight()
    assert len(run.skipped_flight) == 1
    t_skip = st.time - t0
    assert t_skip == pytest.approx(touch[0] - 2 * touch[1], rel=1e-12)
    assert np.allclose(b[[B.xc, B.yc, B.theta]], pose0 + t_skip * np.array([10.0, -20.0, 2.0e4]), rtol=1e-14, atol=0)
    for k, a in before.items():
        assert np.array_equal(getattr(st, k), a), k
    # still clear where the SPH steps go on, and within reach two sampling intervals later
    after = flight.first_touch(run._outline, *b[[B.xc, B.yc, B.theta, B.vx, B.vy, B.omega]], roof, profile)
    assert after is not None and 0.0 < after[0] <= 2 * touch[1] + 2 * after[1]
    run._skip_return_flight()  # too little left to skip
    assert len(run.skipped_flight) == 1


def test_a_deck_refuses_the_skipped_return_flight(tmp_path):
    c = case.apply_set(_study(False), "numerics.skip_return_flight", True)
    with pytest.raises(CaseError, match="numerics.skip_return_flight"):
        driver.write_deck(c, tmp_path)
