"""Kernels: normalisation, partition of unity, moments, support, gradient."""

import itertools

import numpy as np
import pytest

from erosion import core

KERNELS = {1: ("cubic", 2.0), 2: ("gauss", 3.0), 3: ("quintic", 3.0)}
CASES = list(itertools.product(KERNELS, (1, 2, 3)))


def _radial_integral(skf, dim, h=1.0):
    kappa = KERNELS[skf][1]
    r = np.linspace(0.0, kappa * h, 200001)
    w, _ = core.kernel(skf, dim, r, h)
    shell = {1: 2.0, 2: 2.0 * np.pi * r, 3: 4.0 * np.pi * r**2}[dim]
    return np.trapezoid(w * shell, r)


@pytest.mark.parametrize("skf,dim", CASES)
def test_normalisation(skf, dim):
    # The Gaussian is truncated at 3h as in the book: it misses the tail.
    tail = {1: 2.2e-5, 2: 1.3e-4, 3: 4.4e-4}[dim] if skf == 2 else 0.0
    assert _radial_integral(skf, dim) == pytest.approx(1.0 - tail, abs=2e-5)  # measured 6.6e-6 at most


@pytest.mark.parametrize("skf,dim", CASES)
def test_partition_of_unity_and_first_moment_on_lattice(skf, dim):
    h = 1.0
    dx = h / 1.5
    kappa = KERNELS[skf][1]
    m = int(np.ceil(kappa * h / dx)) + 2
    axis = np.arange(-m, m + 1) * dx
    grid = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    xi = np.full(dim, 0.3 * dx)  # off-lattice point
    d = xi - grid
    r = np.sqrt((d**2).sum(axis=1))
    w, _ = core.kernel(skf, dim, r, h)
    vol = dx**dim
    # measured at most 1.2e-3 (sum) and 1.6e-3 h (first moment) over the kernels and dimensions
    assert np.sum(w) * vol == pytest.approx(1.0, abs=2e-3)
    first = (d * w[:, None]).sum(axis=0) * vol
    assert np.all(np.abs(first) < 2e-3 * h)


@pytest.mark.parametrize("skf,dim", CASES)
def test_compact_support(skf, dim):
    kappa = KERNELS[skf][1]
    h = 0.7
    r = np.array([kappa * h, kappa * h * 1.0001, 5 * kappa * h])
    w, dw = core.kernel(skf, dim, r, h)
    assert np.all(w[1:] == 0.0) and np.all(dw[1:] == 0.0)
    assert abs(w[0]) < 1e-12 or skf == 2  # splines vanish continuously; the Gaussian is cut
    w_in, _ = core.kernel(skf, dim, np.array([0.99 * kappa * h]), h)
    assert w_in[0] > 0.0


@pytest.mark.parametrize("skf,dim", CASES)
def test_gradient_matches_finite_differences(skf, dim):
    h = 1.3
    kappa = KERNELS[skf][1]
    r = np.linspace(0.01, kappa * h - 0.01, 397)
    eps = 1e-6
    _, dw = core.kernel(skf, dim, r, h)
    wp, _ = core.kernel(skf, dim, r + eps, h)
    wm, _ = core.kernel(skf, dim, r - eps, h)
    fd = (wp - wm) / (2 * eps)
    scale = np.abs(dw).max()
    assert np.abs(dw - fd).max() < 1e-6 * scale


def test_quintic_gradient_is_not_the_books():
    """The book's quintic gradient for q < 1 is wrong; ours must differ from it."""
    h = 1.0
    q = np.array([0.5])
    fac = 7.0 / (478.0 * np.pi * h * h)
    book = fac * (-120 + 120 * q - 50 * q**2) * q / h  # dW/dr the book's bracket implies
    _, dw = core.kernel(3, 2, q * h, h)
    exact = fac * q * (-120 + 120 * q**2 - 50 * q**3) / h
    assert dw[0] == pytest.approx(exact[0], rel=1e-12)
    assert abs(dw[0] - book[0]) > 1e-3 * abs(exact[0])


def test_bad_kernel_is_refused():
    with pytest.raises(core.CoreInputError, match="skf must be"):
        core.kernel(9, 2, np.array([0.1]), 1.0)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_fluid_pair_kernel_equals_the_kernel_module(dim):
    """The fluid core's inline cubic spline (cubic_pair) gives the W and grad W of
    sph_kernels: the summation density and the continuity rate of one step of
    scattered particles with varying h, against sums over core.neighbour_pairs
    with core.kernel (including pairs near q = 1 and q = 2)."""
    from erosion.book import fluid

    rng = np.random.default_rng(dim)
    n = {1: 200, 2: 300, 3: 300}[dim]
    x = np.asfortranarray(rng.random((dim, n)))
    h = rng.uniform(0.08, 0.16, n) if dim > 1 else rng.uniform(0.01, 0.02, n)
    v = np.asfortranarray(rng.normal(size=(dim, n)))
    mass = rng.uniform(0.5, 1.5, n)
    pairs = core.neighbour_pairs(x, h, 2.0, "direct")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[:, i] - x[:, j]
    r = np.sqrt((dx**2).sum(axis=0))
    hm = 0.5 * (h[i] + h[j])
    w = np.empty(len(r))
    g = np.empty(len(r))
    for k in range(len(r)):  # per pair: core.kernel takes one h
        wk, dk = core.kernel(1, dim, r[k:k + 1], hm[k])
        w[k], g[k] = wk[0], dk[0] / r[k]
    w0 = np.array([core.kernel(1, dim, np.zeros(1), hh)[0][0] for hh in h])
    rho_sum = mass * w0 + np.bincount(i, mass[j] * w, n) + np.bincount(j, mass[i] * w, n)
    vcc = ((v[:, i] - v[:, j]) * dx).sum(axis=0) * g
    drho = np.bincount(i, mass[j] * vcc, n) + np.bincount(j, mass[i] * vcc, n)

    def one_step(summation):
        cfg = fluid.FluidConfig(dim=dim, nnps=2, summation_density=summation, visc_artificial=False)
        st = fluid.FluidState(x=x.copy(order="F"), v=v.copy(order="F"), mass=mass, rho=np.ones(n),
                              p=np.zeros(n), u=np.ones(n), h=h, itype=np.ones(n))
        fluid.advance(cfg, st, 1e-9, 1)
        return st

    np.testing.assert_allclose(one_step(True).rho, rho_sum, rtol=1e-12)
    np.testing.assert_allclose(one_step(False).drho, drho, rtol=1e-10, atol=1e-10 * np.abs(drho).max())
