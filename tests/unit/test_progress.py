"""The progress line of an impact run estimates the run's end from what the driver
knows (contact, turn, free flight), not from numerics.t_end (a bound the default case
stops at an eighth of)."""

import numpy as np
import pytest

import erosion
from erosion.io import progress
from erosion.impact.end import ImpactEnd

SQUARE = np.array([[-1e-3, -1e-3], [1e-3, -1e-3], [1e-3, 1e-3], [-1e-3, 1e-3]])


def _state(yc=0.0, vx=0.0, vy=0.0, theta=0.0, omega=0.0, fy=0.0):
    return np.array([0.0, yc, vx, vy, theta, omega, 0.0, fy, 0.0, 0.0])


def test_phases_of_the_estimate():
    e = ImpactEnd(t_end=1e-3, quiet_time=5e-6, y_contact=0.0, vertices_body=SQUARE, mass=1.0)
    # free flight down: 1 mm to close at 100 m/s (10 us), then one size (2.83 mm) at 100 m/s, then quiet
    est = e.update(0.0, _state(yc=2e-3, vy=-100.0), False)
    assert est == pytest.approx(10e-6 + 2 * np.sqrt(2) * 1e-3 / 100 + 5e-6)
    # first contact at 10 us (vy = -100); at 12 us vy = -50: a mean deceleration of 2.5e7 m/s^2,
    # so the turn in 2 us more (at 14 us), and unloading as long as loading
    e.update(10e-6, _state(yc=1e-3, vy=-100.0, fy=1e7), True)
    est = e.update(12e-6, _state(yc=1e-3, vy=-50.0, fy=1e7), True)
    assert est == pytest.approx(10e-6 + 2 * 4e-6 + 5e-6)
    # the turn seen at 15 us
    est = e.update(15e-6, _state(yc=1e-3, vy=1.0, fy=1e7), True)
    assert est == pytest.approx(10e-6 + 2 * 5e-6 + 5e-6)
    # out of contact at 17 us (last seen in contact at 15), moving up fast and clear of the
    # surface: the quiet time after the last contact decides
    est = e.update(17e-6, _state(yc=5e-3, vy=100.0), False)
    assert est == pytest.approx(15e-6 + 5e-6)
    # never past the bound, never before now
    assert e.update(2e-3, _state(yc=5e-3, vy=100.0), False) == 1e-3


def test_a_spinning_particle_that_can_come_back_keeps_the_run_going():
    e = ImpactEnd(t_end=1e-3, quiet_time=1e-6, y_contact=0.0, vertices_body=SQUARE, mass=1.0)
    e.update(0.0, _state(yc=1e-3, vy=-10.0, fy=1e7), True)
    e.update(1e-6, _state(yc=1e-3, vy=1.0, fy=1e7), True)
    slow = e.update(1.5e-6, _state(yc=1.2e-3, vy=1.0), False)             # no spin: the corners stay above
    spin = e.update(1.5e-6, _state(yc=1.2e-3, vy=1.0, omega=2e4), False)  # a corner swings down later
    assert slow == pytest.approx(2e-6)
    assert spin > slow + 10e-6


def test_the_estimate_on_the_default_case(tmp_path, monkeypatch):
    rec = []
    orig = progress.Progress.update

    def spy(self, step, sim_time, force=False, fraction=None):
        rec.append((sim_time, fraction))
        return orig(self, step, sim_time, force, fraction)

    monkeypatch.setattr(progress.Progress, "update", spy)
    case = erosion.load_case("default", target={"spacing_mm": 0.4})
    res = erosion.run(case, out=tmp_path / "run", threads=1, progress=True, figures=False)
    t_run = res.summary["t_end"]
    assert t_run < 0.2 * case["numerics"]["t_end"]  # the bound is far off: the estimate matters
    est = np.array([t / f for t, f in rec if f and t > 0.1 * t_run])
    err = np.abs(est - t_run) / t_run
    # measured: within 25 % from a tenth of the run on (0.4 mm); t_end would be 14x off
    print(f"largest error of the estimated end: {err.max():.3f}")
    assert err.max() < 0.35, err.max()
