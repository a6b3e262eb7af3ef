"""Tests for the exact Riemann solver ``erosion.book.riemann``.

Reference values: Liu & Liu SPH shock tube, and Toro, "Riemann Solvers and
Numerical Methods for Fluid Dynamics", Tables 4.2 and 4.3.
"""

import numpy as np
import pytest

from erosion.book import riemann

GAMMA = 1.4
LIU = (1.0, 0.0, 1.0, 0.25, 0.0, 0.1795)
SOD = (1.0, 0.0, 1.0, 0.125, 0.0, 0.1)
TORO2 = (1.0, -2.0, 0.4, 1.0, 2.0, 0.4)
TORO3 = (1.0, 0.0, 1000.0, 1.0, 0.0, 0.01)
TORO4 = (1.0, 0.0, 0.01, 1.0, 0.0, 100.0)
TORO5 = (5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950)


def _midpoints(a, b, n):
    edges = np.linspace(a, b, n + 1)
    return 0.5 * (edges[1:] + edges[:-1]), (b - a) / n


# ---------------------------------------------------------------- star states

def test_liu_liu_star_state_and_wave_positions():
    s = riemann.star_state(*LIU, gamma=GAMMA)
    assert s["left_wave"] == "rarefaction"
    assert s["right_wave"] == "shock"
    tol = 5e-5
    assert s["p"] == pytest.approx(0.42935, abs=tol)
    assert s["u"] == pytest.approx(0.67310, abs=tol)
    assert s["rho_l"] == pytest.approx(0.54666, abs=tol)
    assert s["rho_r"] == pytest.approx(0.45733, abs=tol)
    t = 0.2
    assert s["head_l"] * t == pytest.approx(-0.23664, abs=tol)
    assert s["tail_l"] * t == pytest.approx(-0.07510, abs=tol)
    assert s["contact"] * t == pytest.approx(0.13462, abs=tol)
    assert s["s_r"] * t == pytest.approx(0.29695, abs=tol)
    assert s["shock_r"] == s["s_r"]


def test_liu_liu_sampled_profile_at_t02():
    t = 0.2
    x = np.array([-0.4, -0.2366, -0.15, -0.0751 + 1e-3, 0.0, 0.1346 - 1e-3,
                  0.1346 + 1e-3, 0.2969 - 1e-3, 0.2969 + 1e-3, 0.4])
    rho, u, p, e = riemann.sample(x, t, *LIU, gamma=GAMMA)
    # undisturbed left / right
    assert (rho[0], u[0], p[0]) == (1.0, 0.0, 1.0)
    assert (rho[-1], u[-1], p[-1]) == (0.25, 0.0, 0.1795)
    # inside the fan: monotone, between the two states
    assert 0.54666 < rho[2] < 1.0 and 0.0 < u[2] < 0.6731
    # star regions
    np.testing.assert_allclose(p[3:8], 0.42935, atol=5e-5)
    np.testing.assert_allclose(u[3:8], 0.67310, atol=5e-5)
    np.testing.assert_allclose(rho[3:6], 0.54666, atol=5e-5)
    np.testing.assert_allclose(rho[6:8], 0.45733, atol=5e-5)
    np.testing.assert_allclose(e, p / ((GAMMA - 1.0) * rho), rtol=1e-14)


def test_sod_toro_test1():
    s = riemann.star_state(*SOD, gamma=GAMMA)
    assert s["left_wave"] == "rarefaction" and s["right_wave"] == "shock"
    assert s["p"] == pytest.approx(0.30313, abs=1e-5)
    assert s["u"] == pytest.approx(0.92745, abs=1e-5)
    assert s["rho_l"] == pytest.approx(0.42632, abs=1e-5)
    assert s["rho_r"] == pytest.approx(0.26557, abs=1e-5)


def test_toro_test2_two_rarefactions():
    s = riemann.star_state(*TORO2, gamma=GAMMA)
    assert s["left_wave"] == "rarefaction" and s["right_wave"] == "rarefaction"
    assert s["p"] == pytest.approx(0.00189, abs=1e-5)
    assert s["u"] == pytest.approx(0.0, abs=1e-12)
    assert s["rho_l"] == pytest.approx(0.02185, abs=1e-5)
    assert s["rho_r"] == pytest.approx(0.02185, abs=1e-5)


def test_toro_test3_strong_rarefaction_shock():
    s = riemann.star_state(*TORO3, gamma=GAMMA)
    assert s["left_wave"] == "rarefaction" and s["right_wave"] == "shock"
    assert s["p"] == pytest.approx(460.894, rel=2e-6)
    assert s["u"] == pytest.approx(19.5975, rel=5e-6)  # Toro: 19.59745
    assert s["rho_l"] == pytest.approx(0.57506, abs=1e-5)
    assert s["rho_r"] == pytest.approx(5.99924, abs=1e-5)


def test_toro_test4_shock_left_rarefaction_right():
    s = riemann.star_state(*TORO4, gamma=GAMMA)
    assert s["left_wave"] == "shock" and s["right_wave"] == "rarefaction"
    assert s["p"] == pytest.approx(46.0950, rel=2e-6)
    assert s["u"] == pytest.approx(-6.19633, rel=2e-6)
    assert s["rho_l"] == pytest.approx(5.99242, abs=1e-5)
    assert s["rho_r"] == pytest.approx(0.57511, abs=1e-5)


def test_toro_test5_two_shocks():
    s = riemann.star_state(*TORO5, gamma=GAMMA)
    assert s["left_wave"] == "shock" and s["right_wave"] == "shock"
    assert s["p"] == pytest.approx(1691.64, rel=1e-5)
    assert s["u"] == pytest.approx(8.68975, rel=1e-5)
    assert s["rho_l"] == pytest.approx(14.2823, rel=1e-5)
    assert s["rho_r"] == pytest.approx(31.0426, rel=1e-5)
    assert s["s_l"] < s["u"] < s["s_r"]


# ------------------------------------------------------ physical consistency

def test_rankine_hugoniot_across_right_shock():
    t = 0.2
    s = riemann.star_state(*LIU, gamma=GAMMA)
    x_shock = s["s_r"] * t
    eps = 1e-9
    rho, u, p, e = riemann.sample(np.array([x_shock - eps, x_shock + eps]), t,
                                  *LIU, gamma=GAMMA)
    assert rho[0] > rho[1] and p[0] > p[1]  # compressive jump
    S = s["s_r"]
    w = u - S  # velocities in the shock frame
    mass = rho * w
    momentum = rho * w ** 2 + p
    energy = w * (rho * (e + 0.5 * w ** 2) + p)
    assert mass[0] == pytest.approx(mass[1], rel=1e-10)
    assert momentum[0] == pytest.approx(momentum[1], rel=1e-10)
    assert energy[0] == pytest.approx(energy[1], rel=1e-10)


def test_conservation_over_fixed_interval():
    # With u = 0 at both ends of [-0.5, 0.5] and all waves inside, mass and
    # total energy are conserved and momentum grows by (p_l - p_r) t.
    t = 0.2
    a, b = -0.5, 0.5
    x, dx = _midpoints(a, b, 200_000)
    rho, u, p, e = riemann.sample(x, t, *LIU, gamma=GAMMA)
    mass0 = 1.0 * 0.5 + 0.25 * 0.5
    mass = np.sum(rho) * dx
    assert mass == pytest.approx(mass0, rel=1e-4)
    energy0 = (1.0 * 0.5 + 0.1795 * 0.5) / (GAMMA - 1.0)
    energy = np.sum(rho * (e + 0.5 * u ** 2)) * dx
    assert energy == pytest.approx(energy0, rel=1e-4)
    momentum = np.sum(rho * u) * dx
    assert momentum == pytest.approx((1.0 - 0.1795) * t, rel=1e-4)


def test_diaphragm_position_and_scalar_input():
    rho0, u0, p0, e0 = riemann.sample(np.array([0.1]), 0.2, *LIU)
    rho1, u1, p1, e1 = riemann.sample(0.6, 0.2, *LIU, x0=0.5)
    assert np.shape(rho1) == () and np.shape(e1) == ()
    assert float(rho1) == pytest.approx(rho0[0], rel=1e-12)
    assert float(p1) == pytest.approx(p0[0], rel=1e-12)


def test_self_similarity():
    x = np.linspace(-0.5, 0.5, 101)
    a = riemann.sample(x, 0.1, *SOD)
    b = riemann.sample(2.0 * x, 0.2, *SOD)
    for qa, qb in zip(a, b):
        np.testing.assert_allclose(qa, qb, rtol=1e-12)


@pytest.mark.parametrize("case", [LIU, SOD, TORO3, TORO4, TORO5])
def test_mirrored_states_give_mirrored_solution(case):
    rho_l, u_l, p_l, rho_r, u_r, p_r = case
    mirrored = (rho_r, -u_r, p_r, rho_l, -u_l, p_l)
    s = riemann.star_state(*case)
    m = riemann.star_state(*mirrored)
    assert m["p"] == pytest.approx(s["p"], rel=1e-12)
    assert m["u"] == pytest.approx(-s["u"], rel=1e-12, abs=1e-12)
    assert m["rho_l"] == pytest.approx(s["rho_r"], rel=1e-12)
    assert m["rho_r"] == pytest.approx(s["rho_l"], rel=1e-12)
    assert m["left_wave"] == s["right_wave"]
    assert m["right_wave"] == s["left_wave"]
    x = np.linspace(-1.0, 1.0, 401) + 1.234e-3  # avoid points on waves
    t = 0.01
    rho, u, p, e = riemann.sample(x, t, *case)
    rho_m, u_m, p_m, e_m = riemann.sample(-x, t, *mirrored)
    np.testing.assert_allclose(rho_m, rho, rtol=1e-10)
    np.testing.assert_allclose(u_m, -u, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(p_m, p, rtol=1e-10)
    np.testing.assert_allclose(e_m, e, rtol=1e-10)


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("bad", [
    (0.0, 0.0, 1.0, 0.125, 0.0, 0.1),
    (1.0, 0.0, -1.0, 0.125, 0.0, 0.1),
    (1.0, 0.0, 1.0, -0.125, 0.0, 0.1),
    (1.0, 0.0, 1.0, 0.125, 0.0, 0.0),
    (1.0, np.nan, 1.0, 0.125, 0.0, 0.1),
])
def test_non_positive_or_non_finite_states_raise(bad):
    with pytest.raises(ValueError):
        riemann.star_state(*bad)
    with pytest.raises(ValueError):
        riemann.sample(np.zeros(3), 0.1, *bad)


@pytest.mark.parametrize("gamma", [1.0, 0.5, -1.4])
def test_bad_gamma_raises(gamma):
    with pytest.raises(ValueError, match="gamma"):
        riemann.star_state(*SOD, gamma=gamma)


@pytest.mark.parametrize("t", [0.0, -0.1])
def test_non_positive_time_raises(t):
    with pytest.raises(ValueError, match="t must be > 0"):
        riemann.sample(np.zeros(3), t, *SOD)


def test_vacuum_generation_raises():
    # 2 (a_l + a_r) / (gamma - 1) = 7.48 < u_r - u_l = 8
    with pytest.raises(ValueError, match="vacuum"):
        riemann.star_state(1.0, -4.0, 0.4, 1.0, 4.0, 0.4)
    with pytest.raises(ValueError, match="vacuum"):
        riemann.sample(np.zeros(3), 0.1, 1.0, -4.0, 0.4, 1.0, 4.0, 0.4)
