"""The cell linked list gives exactly the pairs of the direct search."""

import numpy as np
import pytest

from erosion import core


def _brute(x, h, kappa):
    d = x[:, :, None] - x[:, None, :]
    r2 = (d**2).sum(axis=0)
    rc = kappa * 0.5 * (h[:, None] + h[None, :])
    i, j = np.nonzero(np.triu(r2 < rc**2, k=1))
    return np.stack([i, j], axis=1)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cells_equal_direct_with_varying_h(dim, seed):
    rng = np.random.default_rng(seed)
    n = {1: 400, 2: 900, 3: 700}[dim]
    x = np.asfortranarray(rng.random((dim, n)) * np.array([1.0, 0.6, 0.3][:dim])[:, None])
    h = rng.uniform(0.01, 0.06, n) if dim < 3 else rng.uniform(0.02, 0.08, n)
    direct = core.neighbour_pairs(x, h, 2.0, method="direct")
    cells = core.neighbour_pairs(x, h, 2.0, method="cells")
    assert direct.shape[0] > n  # a real test: many pairs
    np.testing.assert_array_equal(direct, cells)
    np.testing.assert_array_equal(direct, _brute(x, h, 2.0))


def test_sparse_domain_with_a_far_particle():
    """A particle far away must not blow up the cell grid, nor lose pairs."""
    rng = np.random.default_rng(5)
    x = rng.random((2, 500))
    x[:, 0] = [1.0e6, -3.0e5]
    x = np.asfortranarray(x)
    h = np.full(500, 0.02)
    np.testing.assert_array_equal(core.neighbour_pairs(x, h, 2.0, "cells"), _brute(x, h, 2.0))


def test_thread_count_does_not_change_the_list():
    rng = np.random.default_rng(9)
    x = np.asfortranarray(rng.random((2, 3000)))
    h = rng.uniform(0.005, 0.02, 3000)
    n0 = core.threads()
    try:
        core.set_threads(1)
        a = core.neighbour_pairs(x, h, 2.0, "cells")
        core.set_threads(2)
        b = core.neighbour_pairs(x, h, 2.0, "cells")
    finally:
        core.set_threads(n0)
    np.testing.assert_array_equal(a, b)


def test_nonfinite_positions_are_refused():
    x = np.zeros((2, 10), order="F")
    x[1, 3] = np.nan
    with pytest.raises(core.CoreNonFiniteError):
        core.neighbour_pairs(x, np.ones(10), 2.0)


@pytest.mark.parametrize("case", ["cavity", "cavity-wide-wall", "shocktube"])
def test_verlet_skin_does_not_change_the_fluid(case):
    """The fluid's cell list with a skin gives the states of a list built every step,
    bit for bit: the extra pairs add zeros to every kernel sum, and the wall force
    (which does not use the kernel) skips them; "cavity-wide-wall" has a wall-force
    range beyond the kernel support, where the extra pairs would otherwise count."""
    from erosion.book import cases as bookcases, fluid

    def run(skin):
        core.neighbour_skin(skin)
        if case == "shocktube":
            c, steps = bookcases.shock_tube(book=False), 40
        else:
            c, steps = bookcases.shear_cavity(book=False), 150
            if case == "cavity-wide-wall":  # weak, so that the cavity stays a cavity
                c.config.wall_r0 = 2.2 * float(c.state.h.max())
                c.config.wall_d = 1e-10
        c.config.nnps = 2
        fluid.advance(c.config, c.state, c.dt, steps)
        return c.state.x.copy(), c.state.v.copy(), c.state.rho.copy(), c.state.u.copy()

    old = core.neighbour_skin()
    try:
        ref = run(0.0)
        for skin in (0.1, 1.0):
            for a, b in zip(ref, run(skin)):
                np.testing.assert_array_equal(a, b)
    finally:
        core.neighbour_skin(old)


def test_cells_on_an_exploded_domain():
    """Particles 1e20 apart (a run that blew up): the cell grid stays within its cap
    (an integer floor of extent/cell used to overflow and index out of bounds)."""
    rng = np.random.default_rng(3)
    x = rng.random((2, 650)) * 1e-3
    x[0, 300:600] += 1e20  # far along x only: one dimension's cell count overflowed
    x[0, 600:] -= 3e19
    x = np.asfortranarray(x)
    h = np.full(x.shape[1], 5e-5)
    direct = core.neighbour_pairs(x, h, 2.0, method="direct")
    cells = core.neighbour_pairs(x, h, 2.0, method="cells")
    assert direct.shape[0] > 100
    np.testing.assert_array_equal(direct, cells)
