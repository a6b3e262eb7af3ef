"""Johnson-Cook damage in the SPH solid: what a failed node carries (docs/model.md, "Damage and failure").

The material-point checks of the law itself (failure strain at triaxiality 1/3 and 0,
the rate and temperature factors, no damage in elastic loading or below the cut-off)
are in fortran/tests/test_material_laws.f90 (tests/test_material_laws.py).
"""

import numpy as np
import pytest

from erosion import case, impact, materials, solid


def free_block(cfg, rho_ratio, d=0.1e-3, nx=12, ny=8, seed=None):
    """A free block of copper at density rho_ratio * rho0 (all nodes move)."""
    x = solid.lattice(0.0, nx * d, 0.0, ny * d, d)
    n = x.shape[1]
    v = np.zeros((2, n))
    if seed is not None:
        v = np.random.default_rng(seed).normal(0.0, 5.0, (2, n))
    return solid.SolidState(x=x, v=v, mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, rho_ratio * cfg.rho0),
                            h=np.full(n, 1.2 * d), itype=np.ones(n, dtype=int), t_ref=cfg.t_ref)


def jc_damage_cfg(**kw):
    return solid.SolidConfig.from_material("ofhc-copper", damage=1, **kw)


def test_failed_nodes_carry_no_tension():
    cfg = jc_damage_cfg()
    intact = free_block(cfg, 0.99)   # stretched: p < 0
    solid.advance(cfg, intact, 1, dt_fixed=1e-9)
    assert np.abs(intact.dv).max() > 1e3  # the tension pulls the free surfaces in
    failed = free_block(cfg, 0.99)
    failed.damage[:] = 1.0
    solid.advance(cfg, failed, 1, dt_fixed=1e-9)
    assert np.all(failed.p >= 0.0)
    assert np.abs(failed.dv).max() == 0.0  # no tension across any pair, no viscosity at rest
    assert np.all(failed.tau == 0.0) and np.all(failed.damage == 1.0)


def test_failed_nodes_keep_compression():
    cfg = jc_damage_cfg()
    a, b = free_block(cfg, 1.01), free_block(cfg, 1.01)
    b.damage[:] = 1.0
    solid.advance(cfg, a, 1, dt_fixed=1e-9)
    solid.advance(cfg, b, 1, dt_fixed=1e-9)
    assert np.all(a.p > 0.0)
    # at rest the deviator is zero in both, so compression acts alike
    np.testing.assert_allclose(b.dv, a.dv, rtol=1e-12, atol=1e-9 * np.abs(a.dv).max())


def test_a_pair_with_a_failed_node_carries_no_tension():
    cfg = jc_damage_cfg()
    st = free_block(cfg, 0.99)
    col = np.isclose(st.x[0], st.x[0].min() + 5 * 0.1e-3)  # one column of failed nodes
    st.damage[col] = 1.0
    solid.advance(cfg, st, 1, dt_fixed=1e-9)
    # the two halves are held together by nothing: the failed column feels no pull towards either
    assert np.abs(st.dv[:, col]).max() == 0.0
    # left of the column the tension pulls to the left (towards the left half), away from the cut
    left_edge = np.isclose(st.x[0], st.x[0].min() + 4 * 0.1e-3)
    assert np.all(st.dv[0, left_edge] < 0.0)


def test_failed_and_intact_nodes_conserve_momentum():
    cfg = jc_damage_cfg()
    st = free_block(cfg, 0.995, seed=1)
    st.damage[::3] = 1.0
    m = st.mass
    p0 = np.sum(m * st.v, axis=1)
    solid.advance(cfg, st, 20)
    p1 = np.sum(m * st.v, axis=1)
    scale = np.sum(m * np.abs(st.v).sum(axis=0))
    assert np.abs(p1 - p0).max() < 1e-12 * scale
    assert st.mass.sum() == pytest.approx(m.sum(), rel=0)


def test_without_damage_the_damage_array_is_untouched():
    cfg = solid.SolidConfig.from_material("ofhc-copper")
    st = free_block(cfg, 0.99, seed=2)
    st.damage[:] = 0.5  # ignored: no damage model
    solid.advance(cfg, st, 5)
    assert np.all(st.damage == 0.5)


def test_damage_grows_under_plastic_tension_and_failure_zeroes_the_deviator():
    cfg = jc_damage_cfg(jc_d1=0.002, jc_d2=0.0)  # eps_f = 0.002: fails quickly
    st = free_block(cfg, 1.0, nx=20, ny=6)
    # stretch the block along x at 2e4 /s
    st.v[0] = 2.0e4 * (st.x[0] - st.x[0].mean())
    solid.advance(cfg, st, 300)
    assert st.damage.max() == 1.0 and np.all(st.damage >= 0.0)
    gone = st.damage >= 1.0
    assert np.all(st.tau[:, gone] == 0.0)
    assert np.all(st.p[gone] >= 0.0)


def test_damage_options_are_checked():
    c = case.apply_set(case.load("default"), "target.damage", "johnson-cook")
    c = case.apply_set(c, "target.strength", "elastic")
    with pytest.raises(case.CaseError, match="target.damage"):
        impact.setup(c)
    c = case.load("default")
    with pytest.raises(case.CaseError, match="target.damage = 'brittle': allowed values are none, johnson-cook"):
        case.apply_set(c, "target.damage", "brittle")


def test_a_material_without_failure_constants_refuses_damage(monkeypatch):
    m = {k: v for k, v in materials.target("ofhc-copper").items() if not k.startswith("jc_d")}
    monkeypatch.setattr(materials, "target", lambda name: m)
    with pytest.raises(ValueError, match="no Johnson-Cook failure constants"):
        solid.SolidConfig.from_material("ofhc-copper", damage=1)
    solid.SolidConfig.from_material("ofhc-copper")  # without damage: fine
