"""Tests of erosion.model.rigid3d: the 3D rigid body's step (implicit midpoint rule on
Euler's equations with the Cayley rotation, half kicks for a force and a torque) and the
analytic period of the torque-free asymmetric top (conventions: the module's docstring,
docs/three-dimensions.md).

Tolerances: about three times the error measured here (in the comments)."""

import math

import numpy as np
import pytest

from erosion.model import rigid3d
from erosion.model.rigid3d import RigidState, rotation_matrix, step, torque_free_period

# a box of sides 3, 2, 1 along the body axes, mass 1: I = (b^2 + c^2, a^2 + c^2, a^2 + b^2) / 12
BOX = np.array([5.0, 10.0, 13.0]) / 12.0
Q0 = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])


def state(omega, inertia=BOX, q=Q0, **kw):
    return RigidState(position=kw.get("position", 0.0), velocity=kw.get("velocity", 0.0), orientation=q,
                      angular_momentum=np.asarray(inertia) * np.asarray(omega, float), inertia=inertia,
                      mass=kw.get("mass", 1.0))


def run(s, dt, n, **kw):
    """n steps; the body-frame L_2 at every step (n + 1 values) and the last state."""
    l2 = np.empty(n + 1)
    l2[0] = s.angular_momentum[1]
    for k in range(n):
        s = step(s, dt, **kw)
        l2[k + 1] = s.angular_momentum[1]
    return l2, s


def measured_period(l2, dt):
    """The mean time between the downward zero crossings of L_2 (one per period),
    each interpolated linearly."""
    i = np.flatnonzero((l2[:-1] > 0) & (l2[1:] <= 0))
    crossings = dt * (i + l2[i] / (l2[i] - l2[i + 1]))
    assert crossings.size >= 4
    return float(np.mean(np.diff(crossings)))


# ---------------------------------------------------------------- the analytic period


def test_the_period_of_the_symmetric_top():
    # I1 = I2 = I: omega's component across the axis turns at (I3 - I) omega_3 / I
    i, i3, w3 = 2.0, 3.0, 0.7
    expect = 2 * math.pi * i / ((i3 - i) * w3)
    assert torque_free_period([i, i, i3], [0.3 * i, 0.1 * i, w3 * i3]) == pytest.approx(expect, rel=1e-15)
    # prolate (I1 < I2 = I3): only the second case exists
    assert torque_free_period([i3, i3, i], [0.3 * i3, 0.1 * i3, w3 * i]) == pytest.approx(
        2 * math.pi * i3 / ((i3 - i) * w3), rel=1e-15)
    assert torque_free_period([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]) == math.inf


@pytest.mark.parametrize("off_axis", [2, 0])  # M^2 > 2 E I2, M^2 < 2 E I2
def test_the_period_grows_as_the_log_of_the_distance_to_the_separatrix(off_axis):
    """Near the separatrix K(k) ~ ln(4 / k') and k' is proportional to the small component
    eps of omega: each factor 1000 in eps adds 4 ln(1000) sqrt(I1 I3 / ((I3 - I2)(I2 - I1)))
    to the period, on either side."""
    i1, i2, i3 = BOX
    step_ = 4 * math.log(1000) * math.sqrt(i1 * i3 / ((i3 - i2) * (i2 - i1)))
    periods = []
    for eps in (1e-3, 1e-6, 1e-9, 1e-12):
        omega = np.array([0.0, 1.0, 0.0])
        omega[off_axis] = eps
        periods.append(torque_free_period(BOX, BOX * omega))
    # measured: 5.2e-7 and 3.5e-7 from 1e-3 to 1e-6 (the O(eps^2) terms), then 1e-12 and below
    np.testing.assert_allclose(np.diff(periods) / step_, 1.0, rtol=1.6e-6)
    np.testing.assert_allclose(np.diff(periods)[1:] / step_, 1.0, rtol=3e-12)
    assert torque_free_period(BOX, BOX * [0.0, 1.0, 0.0]) == math.inf
    # the order of the moments does not matter
    assert torque_free_period(BOX[::-1], (BOX * [0.02, 1.0, 0.01])[::-1]) == torque_free_period(
        BOX, BOX * [0.02, 1.0, 0.01])


# ---------------------------------------------------------------- the flip


# omega, the case, the error measured at 100 steps a period
FLIPS = [([0.01, 1.0, 0.01], "M^2 > 2 E I2", 2.59e-3), ([0.02, 1.0, 0.005], "M^2 < 2 E I2", 1.54e-3)]


@pytest.mark.parametrize("omega, case, measured", FLIPS)
def test_the_intermediate_axis_flip_has_the_analytic_period(omega, case, measured):
    s = state(omega)
    L = s.angular_momentum
    d = float(L @ L) - 2 * s.rotational_energy * BOX[1]
    assert (d > 0) == (case == "M^2 > 2 E I2")
    period = torque_free_period(BOX, L)
    errors = []
    for per_period in (100, 200):
        dt = period / per_period
        l2, _ = run(s, dt, 5 * per_period)  # five periods: ten flips
        errors.append(abs(measured_period(l2, dt) / period - 1.0))
    # measured: 2.59e-3 and 6.43e-4 (first case), 1.54e-3 and 3.84e-4 (second case)
    assert errors[0] < min(1e-2, 3 * measured)
    # second order: halving dt divides the error by 4.03 (first case), 4.02 (second)
    assert 3.9 < errors[0] / errors[1] < 4.1


def test_the_invariants_over_a_hundred_flips():
    s0 = state([0.01, 1.0, 0.01])
    period = torque_free_period(BOX, s0.angular_momentum)
    dt = period / 100
    e0, m0, w0 = s0.rotational_energy, np.linalg.norm(s0.angular_momentum), s0.angular_momentum_world
    worst = np.zeros(4)
    s, flips, sign = s0, 0, 1.0
    for _ in range(100 * 100):
        s = step(s, dt)
        if np.sign(s.angular_momentum[1]) != sign:
            sign, flips = -sign, flips + 1
        worst = np.maximum(worst, [abs(s.rotational_energy / e0 - 1), abs(np.linalg.norm(s.angular_momentum) / m0 - 1),
                                   np.linalg.norm(s.angular_momentum_world - w0) / m0,
                                   abs(np.linalg.norm(s.orientation) - 1)])
    assert flips >= 199  # 100 periods, two flips each
    # measured, the largest over the run: energy 1.3e-14, |L| 5.4e-15, world L 2.7e-14
    # (relative), |q| - 1 6.2e-15 (never renormalised)
    assert worst[0] < 4e-14 and worst[1] < 1.6e-14
    assert worst[2] < 8e-14
    assert worst[3] < 1.9e-14


# ---------------------------------------------------------------- exact motions


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_spin_about_a_principal_axis_stays_there(axis):
    w, dt, n = 3.0, 0.01, 500
    omega = np.zeros(3)
    omega[axis] = w
    s0 = state(omega)
    _, s = run(s0, dt, n)
    np.testing.assert_array_equal(s.angular_momentum, s0.angular_momentum)  # measured: exact
    r0 = rotation_matrix(Q0)
    np.testing.assert_allclose(s.rotation[:, axis], r0[:, axis], rtol=0, atol=3e-13)  # measured 9.7e-14
    # turned about that axis by the Cayley angle 2 atan(dt w / 2) a step
    angle = n * 2 * math.atan(dt * w / 2)
    turned = r0.T @ s.rotation
    j, k = (axis + 1) % 3, (axis + 2) % 3
    got = math.atan2(turned[k, j], turned[j, j])
    # measured 5.4e-14, 1.6e-13, 2.3e-14 rad (axes 0, 1, 2) after 500 steps, 15 rad
    assert got == pytest.approx(math.remainder(angle, 2 * math.pi), abs=5e-13)
    # which lags w t by (dt w)^2 / 12 of it, less (dt w)^4 / 80 (measured: -1.35e-4 of it)
    assert (w * n * dt - angle) / (w * n * dt) == pytest.approx((dt * w) ** 2 / 12, rel=4e-4)


def test_a_constant_force_gives_the_exact_parabola():
    x0, v0, f, m = np.array([1e-3, 2e-3, -1e-3]), np.array([3.0, -1.0, 0.5]), np.array([0.2, -9.81, 1.5]), 0.3
    s = state([0.3, 1.0, -0.4], position=x0, velocity=v0, mass=m)  # spinning, which must not matter
    dt, n = 1e-3, 2000
    worst_x = worst_v = 0.0
    for k in range(1, n + 1):
        s = step(s, dt, force=f)
        t = k * dt
        worst_x = max(worst_x, np.max(np.abs(s.position - (x0 + v0 * t + 0.5 * f / m * t * t))))
        worst_v = max(worst_v, np.max(np.abs(s.velocity - (v0 + f / m * t))))
    assert s.time == pytest.approx(n * dt, rel=1e-14)
    # measured: 1.4e-12 m in x (of 67 m) and 4.6e-12 m/s in v (of 66 m/s): round-off of the
    # 2000 additions
    assert worst_x < 4.5e-12 and worst_v < 1.4e-11


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_constant_torque_about_a_principal_axis_gives_omega_t_over_i(axis):
    tau, dt, n = 0.05, 1e-2, 1000
    s = state(np.zeros(3))
    torque = tau * rotation_matrix(Q0)[:, axis]  # about the body's axis, in the world frame
    worst = 0.0
    for k in range(1, n + 1):
        s = step(s, dt, torque_world=torque)
        expect = np.zeros(3)
        expect[axis] = tau * k * dt / BOX[axis]
        worst = max(worst, np.max(np.abs(s.omega_body - expect)) / expect[axis])
    # measured: 3.9e-14, 5.5e-14, 4.4e-14 relative (the three axes) over 1000 steps, the
    # round-off of the kicks' sum
    assert worst < 1.6e-13


def test_a_constant_torque_changes_the_world_angular_momentum_by_torque_t():
    s = state([0.4, 1.3, -0.7])
    l0 = s.angular_momentum_world
    torque, dt, n = np.array([0.02, -0.05, 0.03]), 1e-2, 2000
    worst = 0.0
    for k in range(1, n + 1):
        s = step(s, dt, torque_world=torque)
        worst = max(worst, np.linalg.norm(s.angular_momentum_world - (l0 + torque * k * dt)))
    # measured 1.3e-14 kg m^2/s (|L| = 0.54 at the end)
    assert worst < 4e-14


# ---------------------------------------------------------------- the parts


def test_quaternions_and_matrices():
    rng = np.random.default_rng(11)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        r = rotation_matrix(q)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
        back = rigid3d.quaternion_from_matrix(r)
        np.testing.assert_allclose(back, q * np.sign(q[0]), atol=3e-15)
        p = rng.normal(size=4)
        p /= np.linalg.norm(p)
        np.testing.assert_allclose(rotation_matrix(rigid3d.quaternion_multiply(q, p)), r @ rotation_matrix(p),
                                   atol=2e-15)


def test_the_state_of_a_polyhedron():
    from erosion.geometry.polyhedron import box

    props = box(3e-3, 2e-3, 1e-3, centre=(1e-3, 0.0, 0.0)).rotated(rotation_matrix(Q0)).mass_properties(2500.0)
    omega = np.array([10.0, -4.0, 2.0])
    s = rigid3d.from_mass_properties(props, omega_world=omega)
    np.testing.assert_allclose(s.rotation @ np.diag(s.inertia) @ s.rotation.T, props.inertia,
                               atol=1e-15 * props.principal_moments.max())
    np.testing.assert_allclose(s.omega_world, omega, rtol=1e-14)
    np.testing.assert_allclose(s.angular_momentum_world, props.inertia @ omega, rtol=1e-14)
    np.testing.assert_allclose(s.position, props.centre_of_mass, rtol=1e-15)
    assert s.mass == pytest.approx(2500.0 * 6e-9, rel=1e-15)


def test_the_inputs_errors():
    with pytest.raises(ValueError, match="dt must be finite and positive"):
        step(state([1.0, 0.0, 0.0]), 0.0)
    with pytest.raises(ValueError, match="unit quaternion"):
        state([1.0, 0.0, 0.0], q=[1.0, 1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="exceeds the sum of the other two"):
        state([1.0, 0.0, 0.0], inertia=[1.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="mass must be finite and positive"):
        state([1.0, 0.0, 0.0], mass=0.0)
    with pytest.raises(ValueError, match="did not converge.*too large"):
        step(state([3.0, 5.0, 4.0]), 2.0)
