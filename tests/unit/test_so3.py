"""Tests of erosion.geometry.so3: rotations sampled uniformly over SO(3), at random and as a
low-discrepancy set (conventions: the module's docstring, docs/three-dimensions.md).

The statistics are at fixed seeds, so each test gives the same numbers on every run (the
comments give them). For the random set a bound is a fixed number of its standard
deviations; for the stratified set, about three times what is measured."""

import math

import numpy as np
import pytest
from scipy import stats

from erosion.geometry.so3 import haar_angle_cdf, rotation_angles, stratified_rotations, uniform_rotations
from erosion.model.rigid3d import rotation_matrix

N = 16384


def rotated_ez(q):
    """R(q) e_z for each quaternion, by erosion.model.rigid3d's matrix."""
    return np.array([rotation_matrix(x)[:, 2] for x in q])


def ks_distance(q):
    return stats.kstest(rotation_angles(q), haar_angle_cdf)


@pytest.fixture(scope="module")
def random_set():
    return uniform_rotations(N, 2024)


@pytest.fixture(scope="module")
def stratified_set():
    return stratified_rotations(N, 7)


@pytest.mark.parametrize("name", ["random_set", "stratified_set"])
def test_unit_quaternions_with_w_at_least_0(request, name):
    q = request.getfixturevalue(name)
    assert q.shape == (N, 4)
    assert np.max(np.abs(np.linalg.norm(q, axis=1) - 1.0)) <= 1e-15  # measured 2.2e-16
    assert np.all(q[:, 0] >= 0.0)


def test_the_angle_distribution_of_random_rotations():
    # the rotation angle of a uniform rotation has the CDF (omega - sin omega) / pi; the
    # KS test at this seed: D = 0.0098, sqrt(N) D = 1.25 (its mean over random samples is
    # about 0.87), p = 0.085: not rejected at the 1 % level
    ks = ks_distance(uniform_rotations(N, 2024))
    assert ks.pvalue > 0.01
    # a set biased towards small angles fails it (p = 3e-101): the angles halved for a
    # tenth of the set
    q = uniform_rotations(N, 2024)
    omega = rotation_angles(q)
    omega[: N // 10] *= 0.5
    assert stats.kstest(omega, haar_angle_cdf).pvalue < 1e-6


def test_the_stratified_set_is_far_more_even_than_a_random_one():
    # random: D ~ 0.87 / sqrt(n); the stratified set: D ~ n^(-2/3), the order of the best
    # that any n points can do for the caps of S^3 about one centre (the angle's CDF
    # counts the points in the cap about the identity). Measured at N = 16384:
    # random 0.0098 (seed 2024); stratified 0.0027 (seed 7, n^(2/3) D = 1.75), ratio 3.6;
    # n^(2/3) D = 1.05 .. 1.41 over the seeds 0 .. 4, 0.83 for the spiral itself
    random_d = ks_distance(uniform_rotations(N, 2024)).statistic
    strat_d = ks_distance(stratified_rotations(N, 7)).statistic
    assert strat_d < random_d / 2.5
    for seed in (0, 1, 2, 3, 4, None):
        assert ks_distance(stratified_rotations(N, seed)).statistic * N ** (2 / 3) < 2.5


def test_rotated_axes_are_uniform_on_the_sphere(random_set, stratified_set):
    # a fixed axis turned by uniform rotations is uniform on S^2: mean 0 (each component's
    # standard deviation over n points is sqrt(1/(3n))), second moments I/3 (standard
    # deviations sqrt(4/(45 n)) on the diagonal, sqrt(1/(15 n)) off it)
    sigma_mean = math.sqrt(1.0 / (3 * N))
    sigma_diag, sigma_off = math.sqrt(4.0 / (45 * N)), math.sqrt(1.0 / (15 * N))
    out = {}
    for name, q in (("random", random_set), ("stratified", stratified_set)):
        v = rotated_ez(q)
        m = v.T @ v / N
        out[name] = (np.max(np.abs(v.mean(axis=0))) / sigma_mean,
                     np.max(np.abs(np.diag(m) - 1.0 / 3.0)) / sigma_diag,
                     np.max(np.abs(m - np.diag(np.diag(m)))) / sigma_off)
    # measured, in standard deviations: random 0.90, 1.91, 2.89; stratified 0.0011,
    # 0.00093, 0.0015
    assert max(out["random"]) < 4.0
    assert out["stratified"][0] < 0.0035 and max(out["stratified"][1:]) < 0.0045


def test_same_seed_same_bits_and_other_seeds_other_sets():
    assert np.array_equal(stratified_rotations(500, 3), stratified_rotations(500, 3))
    assert np.array_equal(uniform_rotations(500, 3), uniform_rotations(500, np.random.default_rng(3)))
    assert not np.array_equal(stratified_rotations(500, 3), stratified_rotations(500, 4))
    assert not np.array_equal(uniform_rotations(500, 3), uniform_rotations(500, 4))
    rng = np.random.default_rng(9)
    assert not np.array_equal(uniform_rotations(10, rng), uniform_rotations(10, rng))


def test_the_spiral_is_alexas_and_a_seed_turns_it_as_a_whole():
    n = 300
    q = stratified_rotations(n, None)
    # Alexa's (r sin a, r cos a, R sin b, R cos b) read as (x, y, z, w), up to the sign
    s = np.arange(n) + 0.5
    r, big_r = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a, b = 2 * math.pi * s / math.sqrt(2.0), 2 * math.pi * s / 1.533751168755204288118041
    expect = np.stack([big_r * np.cos(b), r * np.sin(a), r * np.cos(a), big_r * np.sin(b)], axis=1)
    expect *= np.where(expect[:, :1] < 0, -1.0, 1.0)
    # measured 2.3e-13: the angles here are not reduced mod 2 pi before the sine
    assert np.max(np.abs(q - expect)) < 7e-13
    # turned by one rotation: every angle between two of the rotations is kept
    turned = stratified_rotations(n, 11)
    gram = np.abs(q @ q.T)
    assert np.max(np.abs(np.abs(turned @ turned.T) - gram)) < 2.4e-15  # measured 7.8e-16
    assert np.max(np.abs(turned - q)) > 0.1


def test_the_angle_cdf_and_angles():
    w = np.linspace(0.0, math.pi, 2001)
    cdf = haar_angle_cdf(w)
    assert cdf[0] == 0.0 and cdf[-1] == 1.0
    # its derivative is the density (1 - cos w) / pi; central differences, measured 1.3e-7
    density = np.gradient(cdf, w)[1:-1]
    np.testing.assert_allclose(density, (1 - np.cos(w[1:-1])) / math.pi, rtol=0, atol=4e-7)
    # a turn by 0.3 rad about any axis, and by pi - 1e-9 (w = cos(omega / 2) tiny)
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for omega in (0.3, math.pi - 1e-9):
        q = np.r_[math.cos(omega / 2), math.sin(omega / 2) * axis]
        assert rotation_angles(q) == pytest.approx(omega, rel=1e-15)  # measured 0 and 0


@pytest.mark.parametrize("n", [0, -3])
def test_no_rotations_is_an_error(n):
    with pytest.raises(ValueError, match="positive number of rotations"):
        uniform_rotations(n, 0)
    with pytest.raises(ValueError, match="positive number of rotations"):
        stratified_rotations(n, 0)


@pytest.mark.parametrize("n", [2.5, "8", True])
def test_a_count_that_is_not_a_whole_number_is_an_error(n):
    with pytest.raises(ValueError, match="number of rotations"):
        uniform_rotations(n, 0)
    with pytest.raises(ValueError, match="number of rotations"):
        stratified_rotations(n, 0)
