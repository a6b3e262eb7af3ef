"""The stop test's free flight against the target's top, column by column (impact/flight.py)."""

import numpy as np

from erosion.impact import flight

SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * 1e-4  # 0.2 mm, body frame


def _target(pillar_x=None):
    """A flat top at y = 0 from x = -1 to 1 mm, nodes 10 um apart, and optionally a pillar 0.3 mm high."""
    x = np.arange(-1e-3, 1e-3 + 1e-12, 1e-5)
    y = np.zeros_like(x)
    if pillar_x is not None:
        px = np.full(30, pillar_x)
        x, y = np.concatenate([x, px]), np.concatenate([y, np.linspace(1e-5, 3e-4, 30)])
    reach = np.full(x.size, 5e-6)
    x0 = float((x - reach).min())
    nb = int(np.ceil((float((x + reach).max()) - x0) / 1e-5)) + 1
    return float((y + reach).max()), (x0, 1e-5, flight.reach_profile(x, y, reach, x0, 1e-5, nb))


def test_range_maxima_match_a_direct_search():
    rng = np.random.default_rng(3)
    a = rng.normal(size=97)
    i = rng.integers(0, 97, 500)
    j = np.minimum(96, i + rng.integers(0, 40, 500))
    got = flight.RangeMax(a)(i, j)
    assert np.array_equal(got, [a[p:q + 1].max() for p, q in zip(i, j)])


def test_a_node_reaches_the_columns_on_either_side():
    top = flight.reach_profile(np.array([0.05]), np.array([1.0]), np.array([0.1]), 0.0, 0.02, 10)
    assert np.array_equal(np.isfinite(top), [True] * 8 + [False] * 2)
    assert np.all(top[:8] == 1.1)


def test_outline_points_close_the_outline_in_short_pieces():
    pts = flight.outline_points(SQUARE, 3e-5)
    assert np.array_equal(pts[0], pts[-1])
    assert np.hypot(*np.diff(pts, axis=0).T).max() <= 3e-5 + 1e-15
    assert len(pts) == 4 * 7 + 1


def test_a_particle_rising_beside_a_high_pillar_is_clear_of_its_own_patch():
    roof, prof = _target(pillar_x=-8e-4)
    out = flight.outline_points(SQUARE, 2e-5)
    state = dict(xc=3e-4, yc=1.2e-4, theta=0.0, vx=20.0, vy=10.0, omega=0.0)
    assert flight.touches_in_flight(out, **state, roof=roof)  # the roof test alone: the pillar is higher
    assert not flight.touches_in_flight(out, **state, roof=roof, profile=prof)


def test_a_particle_flying_over_the_pillar_can_touch_it():
    roof, prof = _target(pillar_x=6e-4)
    out = flight.outline_points(SQUARE, 2e-5)
    assert flight.touches_in_flight(out, xc=3e-4, yc=1.2e-4, theta=0.0, vx=20.0, vy=10.0, omega=0.0,
                                    roof=roof, profile=prof)


def test_a_spinning_bar_that_sweeps_below_the_top_can_touch_it():
    bar = flight.outline_points(np.array([[-4e-4, -1e-5], [4e-4, -1e-5], [4e-4, 1e-5], [-4e-4, 1e-5]]), 2e-5)
    roof, prof = _target()
    # centre 0.1 mm above the top, lying flat: clear now, but half a turn brings an end 0.4 mm down
    state = dict(xc=0.0, yc=1e-4, theta=0.0, vx=0.0, vy=1.0)
    assert flight.touches_in_flight(bar, **state, omega=1e4, roof=roof, profile=prof)
    assert not flight.touches_in_flight(bar, **state, omega=0.0, roof=roof, profile=prof)


def test_a_particle_moving_down_can_always_touch():
    roof, prof = _target()
    assert flight.touches_in_flight(flight.outline_points(SQUARE, 2e-5), xc=0.0, yc=5e-3, theta=0.0, vx=0.0,
                                    vy=-1.0, omega=0.0, roof=roof, profile=prof)


def test_a_touch_late_in_the_flight_is_found_when_the_times_go_in_blocks():
    roof, prof = _target(pillar_x=6e-4)
    state = dict(xc=3e-4, yc=1.2e-4, theta=0.0, vx=20.0, vy=10.0, omega=2e5, roof=roof, profile=prof)
    fine = flight.outline_points(SQUARE, 1e-7)  # 8,000 points: blocks of 125 of the 325 sampled times
    assert 1_000_000 // len(fine) < 325
    assert flight.touches_in_flight(fine, **state)
    assert flight.touches_in_flight(flight.outline_points(SQUARE, 2e-5), **state)
    far = dict(state, vx=-20.0)  # flying away from the pillar, over the flat top it has cleared
    assert not flight.touches_in_flight(fine, **far)


def test_a_particle_leaving_slightly_downward_is_clear_once_past_the_end_of_the_target():
    # the study's C at theta_i = 0 left its contact at 69 m/s sideways and 0.23 m/s down, and the
    # run went on to 87 us with the particle beyond the target's end, because only a rising particle
    # could be found clear
    roof, prof = _target()  # a flat top from x = -1 to 1 mm, reach 5 um
    out = flight.outline_points(SQUARE, 2e-5)
    state = dict(xc=9e-4, yc=1.2e-4, theta=0.0, omega=0.0, roof=roof, profile=prof)  # 15 um above the reach
    assert not flight.touches_in_flight(out, **state, vx=70.0, vy=-0.2)   # 0.7 um lower at the end: clear
    assert flight.touches_in_flight(out, **state, vx=70.0, vy=-10.0)      # 35 um lower: it can touch
    assert flight.touches_in_flight(out, **state, vx=-70.0, vy=-1.0)      # back over the target: 27 um lower
    assert flight.touches_in_flight(out, **dict(state, profile=None), vx=70.0, vy=-0.2)  # no ends known
    assert not flight.touches_in_flight(out, **dict(state, xc=1.3e-3), vx=70.0, vy=-5.0)  # already past
