"""The shock tube with the book's defects corrected, against the exact solution."""

import numpy as np
import pytest

from erosion.book import cases as bookcases, fluid
from erosion.book.fluidrun import shock_tube_errors

BOOK = {"rho": 0.016, "v": 0.022, "p": 0.019}


def _errors(book):
    case = bookcases.shock_tube(book=book)
    fluid.advance(case.config, case.state, case.dt, 40)
    s = case.state
    assert s.time == pytest.approx(0.2, rel=1e-12)  # 40 steps of 0.005: measured exact; round-off floor
    return shock_tube_errors(s.x[0], s.rho, s.v[0], s.p, s.time), case


@pytest.mark.xfail(raises=AssertionError, reason=(
    "physics check that fails: with the correct sound speed sqrt(gamma (gamma-1) u) the Monaghan "
    "viscosity (alpha = beta = 1) is stronger and the shock is smeared more than in the book; "
    "measured mean errors rho 0.0164, v 0.0232, p 0.0192 against the book's 0.016, 0.022, 0.019"))
def test_corrected_shocktube_no_worse_than_the_book():
    e, _ = _errors(book=False)
    print("corrected shock tube mean |error|:", e)
    assert e["rho"] <= BOOK["rho"] and e["v"] <= BOOK["v"] and e["p"] <= BOOK["p"]


def test_corrected_shocktube_is_close_to_exact_and_conserves():
    e, case = _errors(book=False)
    # Within 10% of the book's errors and a real shock tube (not a frozen one): measured 0.0164, 0.0232,
    # 0.0192 (docs/verification.md, the corrected shock tube's row), 2 to 5 % above the book's
    for k in BOOK:
        assert e[k] < 1.1 * BOOK[k], (k, e[k])
    s = case.state
    assert s.x[0].max() > 0.6  # the right state has moved
    # Total energy sum m (u + v^2/2) is conserved by the SPH equations (up to the time staggering):
    # measured 2.56e-4 (docs/verification.md, Measured errors): 3x that
    e0 = np.sum(s.mass * np.where(np.arange(s.n) < 320, 2.5, 1.795))
    e1 = np.sum(s.mass * (s.u + 0.5 * s.v[0] ** 2))
    assert e1 == pytest.approx(e0, rel=8e-4)
    # Momentum: the pair forces are antisymmetric and nothing else pushes, so the total stays at its
    # initial 0 to round-off (measured 1.4e-16 of sum m |v|); the bound a round-off floor
    assert abs(np.sum(s.mass * s.v[0])) < 1e-12 * np.sum(s.mass * np.abs(s.v[0]))


def test_corrected_sound_speed_is_the_ideal_gas_one():
    case = bookcases.shock_tube(book=False)
    fluid.advance(case.config, case.state, case.dt, 1)
    s = case.state
    u0 = np.where(np.arange(s.n) < 320, 2.5, 1.795)  # step 1 evaluates the rates at t = 0
    np.testing.assert_allclose(s.c, np.sqrt(1.4 * 0.4 * u0), rtol=1e-12)  # measured 2.2e-16: round-off floor


@pytest.mark.parametrize("nsym", [0, 1, 2])
def test_symmetry_terms_of_a_homologous_expansion(nsym):
    """A cold gas expanding with constant particle speeds v = a r0 (no forces).

    The book's 1D symmetric continuity is drho/dt = sum_j m_j v_ij dW - nsym rho v/x.
    The SPH sum uses the line density m/dx = (1 + a t)^-1, while the symmetry term
    uses rho itself. With s = ln(1 + a t) this gives drho/ds = -e^-s - nsym rho, so
    rho = (1 - s) e^-s for nsym = 1, and (e^-s - nsym e^(-nsym s))/(1 - nsym) otherwise.
    The implementation must follow the book's scheme to its time-discretisation error.
    """
    from erosion.book.fluid import FluidConfig, FluidState

    n, dx, a = 400, 0.0025, 0.5
    r0 = 1.0 + dx * (np.arange(n) + 0.5)
    st = FluidState(x=np.array(r0[None, :], order="F"), v=np.array((a * r0)[None, :], order="F"),
                    mass=np.full(n, dx), rho=np.ones(n), p=np.zeros(n), u=np.zeros(n), h=np.full(n, 2 * dx),
                    itype=np.ones(n))
    cfg = FluidConfig(dim=1, nnps=2, nsym=nsym, summation_density=False, visc_artificial=False)
    dt, steps = 1.0e-3, 200
    fluid.advance(cfg, st, dt, steps)
    # no forces on a cold gas: measured 1.9e-14, the bound a round-off floor
    np.testing.assert_allclose(st.x[0], r0 * (1 + a * st.time), rtol=1e-12)
    s = np.log(1 + a * (st.time - 0.5 * dt))  # the continuity density lives at half steps
    if nsym == 1:
        expected = (1 - s) * np.exp(-s)
    else:
        expected = (np.exp(-s) - nsym * np.exp(-nsym * s)) / (1 - nsym)
    interior = slice(n // 4, 3 * n // 4)
    # measured 2.6e-4, 2.9e-4, 3.1e-4 at nsym 0, 1, 2 (docs/verification.md, Measured errors): about 3x that
    np.testing.assert_allclose(st.rho[interior], expected, rtol=8e-4)
    # and the true continuity solution (1 + a t)^-(1 + nsym) differs for nsym > 0: the check can fail
    if nsym:
        assert abs(st.rho[n // 2] - np.exp(-(1 + nsym) * s)) > 3e-3


def test_symmetry_needs_one_dimension():
    from erosion.book.fluid import FluidConfig

    with pytest.raises(ValueError, match="nsym = 1: the symmetry terms need dim = 1"):
        FluidConfig(dim=2, nsym=1).validate()
