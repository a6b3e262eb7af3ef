"""The nonlocal (implicit-gradient) Johnson-Cook damage (fortran/solid/sph_nonlocal.f90,
docs/model.md "Damage and failure"): the smoothing operator against its exact answer, the
damage driven by the nonlocal plastic strain, conservation, threads, and the keys."""

import numpy as np
import pytest

from erosion import case, core
from erosion.impact import driver as impact
from erosion.model import solid

L_HALF = 2.0e-3   # the strip of the step test spans x in [-L_HALF, L_HALF]
LENGTH = 0.25e-3  # the material length l of the step test


def strip(cfg, d, ny, h_factor=1.5):
    x = solid.lattice(-L_HALF, L_HALF, 0.0, ny * d, d)
    n = x.shape[1]
    return solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, cfg.rho0),
                            h=np.full(n, h_factor * d), itype=np.ones(n, dtype=int), t_ref=cfg.t_ref)


def step_exact(x):
    """e - l^2 e'' = H(x) on [-L, L] with e' = 0 at both ends (the natural condition)."""
    a = 0.5 / np.cosh(L_HALF / LENGTH)
    return np.where(x < 0.0, a * np.cosh((L_HALF + x) / LENGTH), 1.0 - a * np.cosh((L_HALF - x) / LENGTH))


def step_error(d, ny=16):
    """A strip at rest with a step of plastic strain (0 for x < 0, 1 for x > 0), stepped until
    the Jacobi sweeps have converged: the largest error of e_bar in the rows more than 2 h
    from the free edges y = 0, ny d, and in all rows."""
    cfg = solid.SolidConfig.from_material("ofhc-copper", damage=1, damage_length=LENGTH)
    st = strip(cfg, d, ny)
    st.eps_p[:] = (st.x[0] > 0.0).astype(float)
    # (1 + l^2 sum_j a_ij) / 4 sweeps per e-fold of the slowest mode: about 16 steps at 0.1 mm,
    # 64 at 0.05 mm; 30 and 15 e-folds here
    solid.advance(cfg, st, int(round(500 * 0.1e-3 / d)), dt_fixed=1e-9)
    assert np.all(st.v == 0.0) and np.all(st.damage == 0.0)  # no stress: nothing moves, nothing is damaged
    assert np.all(st.eps_p == (st.x[0] > 0.0))  # the source is not touched
    err = np.abs(st.eps_nl - step_exact(st.x[0]))
    inner = (st.x[1] > 3.0 * d) & (st.x[1] < (ny - 3) * d)
    return float(err[inner].max()), float(err.max())


def test_the_implicit_gradient_of_a_step_is_the_exact_solution():
    """The solution of e - l^2 lap e = H(x) decays as exp(-|x|/l) away from the step. Measured
    (h = 1.5 d, l = 0.25 mm, 16 rows): interior 0.0146, 0.0046, 0.0032 and all rows 0.027,
    0.0099, 0.0049 at 0.1, 0.05, 0.025 mm (the Brookshaw Laplacian misses the kernel's cut
    part within 2 h of a free edge: there the effective length is shorter)."""
    inner_05, all_05 = step_error(0.05e-3)
    inner_1, all_1 = step_error(0.1e-3)
    assert inner_05 < 0.01   # of the jump 1
    assert all_05 < 0.02
    assert inner_05 < 0.5 * inner_1 and all_05 < 0.5 * all_1  # converges with the spacing


def test_a_uniform_plastic_strain_is_its_own_average():
    cfg = solid.SolidConfig.from_material("ofhc-copper", damage=1, damage_length=LENGTH)
    st = strip(cfg, 0.1e-3, 6)
    st.eps_p[:] = 0.3
    st.eps_nl[:] = 0.3
    solid.advance(cfg, st, 5, dt_fixed=1e-9)
    np.testing.assert_allclose(st.eps_nl, 0.3, rtol=1e-14)


def stretched(cfg, nx=20, ny=6, d=0.1e-3, seed=None):
    x = solid.lattice(0.0, nx * d, 0.0, ny * d, d)
    n = x.shape[1]
    v = np.zeros((2, n))
    v[0] = 2.0e4 * (x[0] - x[0].mean())
    if seed is not None:
        v += np.random.default_rng(seed).normal(0.0, 5.0, (2, n))
    return solid.SolidState(x=x, v=v, mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, cfg.rho0),
                            h=np.full(n, 1.2 * d), itype=np.ones(n, dtype=int), t_ref=cfg.t_ref)


def test_before_a_failure_the_nonlocal_damage_does_not_touch_the_motion():
    """The damage only changes the stress state of a failing node: until a node fails the run is
    bitwise the run without damage; the damage grows, and differs from the local damage."""
    runs = {}
    for name, kw in (("none", {}), ("local", {"damage": 1}), ("nonlocal", {"damage": 1, "damage_length": 2e-4})):
        cfg = solid.SolidConfig.from_material("ofhc-copper", **kw)
        st = stretched(cfg)
        solid.advance(cfg, st, 100)
        runs[name] = st
    a, b = runs["none"], runs["nonlocal"]
    assert 1e-3 < b.damage.max() < 1.0
    for k in ("x", "v", "rho", "e", "tau", "eps_p", "temp"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert np.all(a.eps_nl == 0.0) and np.all(runs["local"].eps_nl == 0.0)  # not touched when local
    # the average is smoother than the node's strain: its spread across the block is smaller
    assert np.ptp(b.eps_nl) < np.ptp(b.eps_p)
    assert np.abs(b.damage - runs["local"].damage).max() > 1e-4


def st_cfg():  # eps_f = 0.002: fails quickly
    return solid.SolidConfig.from_material("ofhc-copper", damage=1, damage_length=2e-4, jc_d1=0.002, jc_d2=0.0)


def failing_run(nsteps=300, seed=None):
    cfg = st_cfg()
    st = stretched(cfg, seed=seed)
    m = st.mass
    p0 = np.sum(m * st.v, axis=1)
    solid.advance(cfg, st, nsteps)
    return st, p0


def test_nonlocal_failure_zeroes_the_deviator_and_conserves_momentum():
    st, p0 = failing_run(seed=3)
    gone = st.damage >= 1.0
    assert gone.any() and not gone.all()
    assert np.all(st.damage <= 1.0) and np.all(st.damage >= 0.0)
    assert np.all(st.tau[:, gone] == 0.0)
    p1 = np.sum(st.mass * st.v, axis=1)
    scale = np.sum(st.mass * np.abs(st.v).sum(axis=0))
    assert np.abs(p1 - p0).max() < 1e-12 * scale
    # the pressure of a node that failed in the last step is clipped at its next evaluation
    solid.advance(st_cfg(), st, 1)
    assert np.all(st.p[gone] >= 0.0) and np.all(st.tau[:, gone] == 0.0)


def test_the_nonlocal_damage_is_the_same_on_1_and_2_threads():
    old = core.threads()
    out = []
    try:
        for nt in (1, 2):
            core.set_threads(nt)
            st, _ = failing_run(nsteps=200)
            out.append(st)
    finally:
        core.set_threads(old)
    assert (out[0].damage >= 1.0).any()
    for k in ("x", "v", "tau", "damage", "eps_nl", "eps_p"):
        np.testing.assert_array_equal(getattr(out[0], k), getattr(out[1], k))


def test_the_core_refuses_a_nonlocal_length_it_would_not_use():
    st = stretched(solid.SolidConfig.from_material("ofhc-copper"))
    with pytest.raises(Exception, match="damage_length > 0 .* needs damage = 1"):
        solid.advance(solid.SolidConfig.from_material("ofhc-copper", damage_length=1e-4), st, 1)
    with pytest.raises(Exception, match="exclude each other"):
        solid.advance(solid.SolidConfig.from_material("ofhc-copper", damage=1, damage_length=1e-4,
                                                      damage_href=1e-4), st, 1)
    with pytest.raises(Exception, match="damage_length"):
        solid.advance(solid.SolidConfig.from_material("ofhc-copper", damage=1, damage_length=-1e-4), st, 1)


def test_the_damage_length_key():
    with pytest.raises(case.CaseError, match="target.damage_length_mm = 0.2 is ignored with target.damage"):
        case.apply_set(case.load("default"), "target.damage_length_mm", 0.2)  # ignored without damage
    c = case.apply_set(case.load("default"), "target.damage", "johnson-cook")
    with pytest.raises(case.CaseError, match="target.damage_length_mm = -0.1"):
        case.apply_set(c, "target.damage_length_mm", -0.1)
    c = case.apply_set(c, "target.damage_length_mm", 0.2)
    assert impact.setup(c).cfg.damage_length == pytest.approx(0.2e-3, rel=1e-12)
    both = case.apply_set(c, "target.damage_spacing_mm", 0.1)
    with pytest.raises(case.CaseError, match="target.damage_length_mm = 0.2 .* target.damage_spacing_mm = 0.1"):
        impact.setup(both)
    assert impact.setup(case.load("default")).cfg.damage_length == 0.0
    assert "eps_nl" in impact.setup(c).state.arrays()  # state: the checkpoint carries it
