"""The pair correction of the graded lattice (erosion.model.consistency): sum_j V_j g_ij = 0 with full support."""

import numpy as np
import pytest

from erosion.model import consistency, lattice, solid

CFG = solid.SolidConfig.from_material("ofhc-copper")


def _graded(correct=True, d=10e-6, nx=96, ny=48):
    return lattice.graded_block(CFG, nx * d, ny * d, d, (-16 * d, 16 * d), 12 * d, levels=3, band=4,
                                fixed_layers=3, correct=correct)


def test_correction_zeroes_the_kernel_gradient_sum_at_every_node_with_full_support():
    d, nx, ny = 10e-6, 96, 48
    st, sp = _graded()
    vol = st.mass / st.rho
    free = consistency.full_support(st.x, st.h, (-nx * d / 2, nx * d / 2, -ny * d, 0.0))
    before = np.abs(consistency.residual(st.x, st.h, vol) * st.h)
    after = np.abs(consistency.residual(st.x, st.h, vol, st.gcor) * st.h)
    assert before[:, free].max() > 0.05  # the level jumps (0.087 measured)
    assert after[:, free].max() < 1e-12
    # near the sides and the bottom the correction is zero; under the free surface it leaves the sum as it is
    clear = consistency.full_support(st.x, st.h, (-nx * d / 2, nx * d / 2, -ny * d, np.inf))
    assert np.all(st.gcor[:, ~clear] == 0.0)
    top = clear & ~free
    assert top.sum() > 50 and np.any(st.gcor[:, top])
    np.testing.assert_allclose(after[:, top], before[:, top], rtol=0, atol=1e-12)
    assert before[:, top].max() > 0.3  # the surface's own residual, which it keeps
    # without the correction the state carries none
    assert not np.any(_graded(correct=False)[0].gcor)


def test_no_correction_on_a_uniform_lattice():
    d = 10e-6
    st = lattice.target_block(CFG, 60 * d, 30 * d, d)
    free = consistency.full_support(st.x, st.h, (-30 * d, 30 * d, -30 * d, 0.0))
    assert free.sum() > 0.4 * st.n
    assert not np.any(consistency.pair_correction(st.x, st.h, st.mass / st.rho, free))
    assert not np.any(st.gcor)


def test_full_support_is_the_kernel_disc_inside_the_box():
    x = np.array([[-0.5, 0.3, 1.0, 5.0], [-5.0, -5.0, -5.0, -2.5]])  # x - x0 = 1.5, 2.3, 3, 7; -y = 5, 5, 5, 2.5
    h = np.ones(4)
    assert consistency.full_support(x, h, (-2.0, 10.0, -10.0, 0.0)).tolist() == [False, True, True, True]
    assert consistency.full_support(x, h, (-2.0, 10.0, -10.0, 0.0), skf=3).tolist() == [False, False, True, False]


def test_corrected_pair_terms_stay_antisymmetric_and_central():
    """g_ji = -g_ij along x_i - x_j: one pair, both ways, against the kernel gradient plus the term."""
    st, _ = _graded()
    rng = np.random.default_rng(5)
    c = rng.normal(0.0, 1e14, (2, 2))
    x = np.array([[0.0, 3e-6], [0.0, -4e-6]])
    h = np.array([6e-6, 8e-6])
    vol = np.array([1.0, 1.0])
    r = consistency.residual(x, h, vol, c)
    np.testing.assert_allclose(r[:, 0], -r[:, 1], rtol=1e-14)  # V_j g_ij = -V_i g_ji with V = 1
    cross = r[0, 0] * (x[1, 0] - x[1, 1]) - r[1, 0] * (x[0, 0] - x[0, 1])
    assert abs(cross) < 1e-12 * np.hypot(*r[:, 0]) * 5e-6
    plain = consistency.residual(x, h, vol)
    assert not np.allclose(r, plain)  # and the correction does act
    assert st.gcor.shape == (2, st.n)


def test_pair_correction_reports_a_solve_that_does_not_converge():
    st, _ = _graded(correct=False)
    d, nx, ny = 10e-6, 96, 48
    free = consistency.full_support(st.x, st.h, (-nx * d / 2, nx * d / 2, -ny * d, 0.0))
    with pytest.raises(RuntimeError, match="did not converge"):
        consistency.pair_correction(st.x, st.h, st.mass / st.rho, free, maxit=2, direct=False)
