"""Options of the solid scheme that are off by default (docs/damage.md, the tensile bar):
the corrected velocity gradient (grad_corr), the delta-SPH density diffusion (delta) and
driven nodes (itype < 0, a grip moving at its given velocity)."""

import numpy as np
import pytest

from erosion.model import solid

D = 0.1e-3


def block(cfg, nx=10, ny=8, v=None, rho=None):
    x = solid.lattice(0.0, nx * D, 0.0, ny * D, D)
    n = x.shape[1]
    return solid.SolidState(x=x, v=np.zeros((2, n)) if v is None else v(x), mass=np.full(n, cfg.rho0 * D * D),
                            rho=np.full(n, cfg.rho0) if rho is None else rho(x), h=np.full(n, 1.2 * D),
                            itype=np.ones(n, dtype=int), t_ref=cfg.t_ref)


G = np.array([[3.0e3, 1.0e3], [-2.0e3, 1.0e3]])  # a linear velocity field v = G x (1/s)


def rates(**kw):
    cfg = solid.SolidConfig.from_material("ofhc-copper", strength=solid.STRENGTH["elastic"], **kw)
    st = block(cfg, v=lambda x: G @ x)
    solid.advance(cfg, st, 1, dt_fixed=1e-12)
    return cfg, st


def test_the_corrected_gradient_is_exact_for_a_linear_field_up_to_the_free_edges():
    cfg, st = rates(grad_corr=True)
    exact = -cfg.rho0 * np.trace(G)  # the rates of the step, at the initial density
    # measured 6.7e-16 (drho), 1.1e-15 and 2.7e-15 (dtau): round-off, the bounds a round-off floor
    np.testing.assert_allclose(st.drho, exact, rtol=1e-12)
    # the deviatoric rate 2G (eps - tr/3) of the exact field at every node (tau = 0: no rotation terms)
    eps = 0.5 * (G + G.T)
    tr = np.trace(G) / 3.0
    np.testing.assert_allclose(st.dtau[0], 2 * cfg.shear_modulus * (eps[0, 0] - tr), rtol=1e-12)
    np.testing.assert_allclose(st.dtau[2], 2 * cfg.shear_modulus * eps[0, 1], rtol=1e-12)
    # without it the nodes of a free edge see a cut kernel: their divergence is off
    _, st0 = rates()
    assert np.abs(st0.drho / exact - 1).max() > 0.1


def test_the_corrected_gradient_needs_2d():
    cfg = solid.SolidConfig.from_material("ofhc-copper", grad_corr=True, dim=1)
    x = (np.arange(10) + 0.5)[None, :] * D
    st = solid.SolidState(x=x, v=np.zeros((1, 10)), mass=np.full(10, cfg.rho0 * D), rho=np.full(10, cfg.rho0),
                          h=np.full(10, 1.2 * D), itype=np.ones(10, dtype=int))
    with pytest.raises(Exception, match="grad_corr needs dim = 2"):
        solid.advance(cfg, st, 1)


def test_the_density_diffusion_leaves_a_uniform_density_and_spreads_a_bump():
    _, st0 = rates()
    _, st1 = rates(delta=0.1)
    np.testing.assert_array_equal(st1.drho, st0.drho)  # uniform density: rho_j - rho_i = 0 in every pair
    cfg = solid.SolidConfig.from_material("ofhc-copper", delta=0.1)
    bump = lambda x: cfg.rho0 * (1 + 1e-3 * np.exp(-((x[0] - 0.5e-3) ** 2 + (x[1] - 0.4e-3) ** 2) / (0.15e-3) ** 2))
    a = block(cfg, rho=bump)
    b = block(solid.SolidConfig.from_material("ofhc-copper"), rho=bump)
    solid.advance(cfg, a, 1, dt_fixed=1e-12)
    solid.advance(solid.SolidConfig.from_material("ofhc-copper"), b, 1, dt_fixed=1e-12)
    diff = a.drho - b.drho
    rho0 = bump(a.x)  # (the positions moved by nothing: v = 0)
    assert diff[np.argmax(rho0)] < 0 and diff[np.argmin(rho0)] > 0  # from the peak towards the low density
    # sum_i V_i (diffusion)_i = 0 with the volumes of the step: pairwise antisymmetric
    vol = a.mass / rho0
    assert abs(np.sum(vol * diff)) < 1e-12 * np.sum(vol * np.abs(diff))  # measured 7.3e-17: a round-off floor


def test_driven_nodes_keep_their_velocity_and_move_with_it():
    cfg = solid.SolidConfig.from_material("ofhc-copper")
    st = block(cfg)
    top = st.x[1] > 0.6e-3
    st.itype[top] = -1
    st.itype[st.x[1] < 0.2e-3] = 0
    st.v[1, top] = 5.0
    x0 = st.x.copy()
    solid.advance(cfg, st, 50)
    assert np.all(st.v[1, top] == 5.0) and np.all(st.v[0, top] == 0.0)
    np.testing.assert_allclose(st.x[1, top] - x0[1, top], 5.0 * st.time, rtol=1e-12)  # measured 7.5e-15: round-off
    assert np.all(st.x[:, st.itype == 0] == x0[:, st.itype == 0])
    inner = st.itype == 1
    assert st.v[1, inner].max() > 0.0  # the grip pulls the free nodes along


def _heating(switch, g):
    """de of the first step in the linear velocity field v = g x, elastic copper, tau = 0 and p = 0:
    the only energy rate is the viscosity's. Returns (de, interior mask)."""
    cfg = solid.SolidConfig.from_material("ofhc-copper", strength=solid.STRENGTH["elastic"],
                                          visc_switch=solid.VISC_SWITCH[switch])
    st = block(cfg, nx=14, ny=14, v=lambda x: g @ x)
    solid.advance(cfg, st, 1, dt_fixed=1e-13)
    inner = (st.x[0] > 4 * D) & (st.x[0] < 10 * D) & (st.x[1] > 4 * D) & (st.x[1] < 10 * D)
    return st.de, inner


def test_the_balsara_switch_turns_the_viscosity_off_in_shear_and_keeps_it_in_compression():
    """Balsara (1995): f = |div v| / (|div v| + |curl v| + 1e-4 c/h) per node, the pair's viscosity times
    the mean f. In simple shear (div v = 0) the viscosity's heating vanishes; in a uniform compression
    (curl v = 0, |div v| = 2e6 /s against 1e-4 c/h = 4e3 /s) it is the unswitched one within 0.5 %."""
    shear = np.array([[0.0, 1.0e6], [0.0, 0.0]])
    de0, inner = _heating("none", shear)
    de1, _ = _heating("balsara", shear)
    assert de0[inner].min() > 0.0  # the plain viscosity heats a shear flow
    assert np.abs(de1[inner]).max() < 1e-12 * de0[inner].min()  # measured 5.6e-17: a round-off floor
    squeeze = np.array([[-1.0e6, 0.0], [0.0, -1.0e6]])
    de0, inner = _heating("none", squeeze)
    de1, _ = _heating("balsara", squeeze)
    assert de0[inner].min() > 0.0
    # measured 1.99e-3 at every node (f = 2e6 / (2e6 + 4e3)); the bound 2.5x that
    np.testing.assert_allclose(de1[inner], de0[inner], rtol=5e-3)
    assert np.all(de1[inner] < de0[inner])  # f < 1: only ever less viscosity
