"""The graded target lattice (erosion.model.lattice): tiling, masses, h, the case keys."""

import numpy as np
import pytest

from erosion import case as casemod
from erosion.impact import driver as impact
from erosion.model import lattice, solid
from erosion_verification import planewave

CFG = solid.SolidConfig.from_material("ofhc-copper")


def _block(d=5e-6, length=1.4e-3, depth=0.3e-3, zone=(-0.6e-3, -0.35e-3), zdepth=0.08e-3, **kw):
    return lattice.graded_block(CFG, length, depth, d, zone, zdepth, **kw)


def test_cells_tile_the_block_exactly():
    d = 5e-6
    st, sp = _block(d)
    lay = lattice.layout(280, 60, (20, 70, 16), 4, 6)
    lmap = lattice.level_map(280, 60, map(tuple, lay.cells))
    assert lmap.min() >= 0  # every fine cell is covered
    area = np.sum((2.0 ** lay.cells[:, 0]) ** 2)
    assert area == 280 * 60  # and none twice
    assert st.mass.sum() == pytest.approx(CFG.rho0 * 1.4e-3 * 0.3e-3, rel=1e-13)
    assert np.allclose(st.mass, CFG.rho0 * sp**2, rtol=0, atol=0)


def test_levels_bands_and_balance():
    d = 5e-6
    nx, ny, band = 280, 60, 6
    lay = lattice.layout(nx, ny, (100, 150, 16), 4, band)
    lmap = lattice.level_map(nx, ny, map(tuple, lay.cells))
    assert set(np.unique(lmap)) == {0, 1, 2, 3}
    assert np.all(lmap[100:150, :16] == 0)  # the fine zone is fine
    # 2:1: fine cells that touch (edges or corners) differ by at most one level
    assert np.abs(np.diff(lmap, axis=0)).max() <= 1
    assert np.abs(np.diff(lmap, axis=1)).max() <= 1
    assert np.abs(lmap[1:, 1:] - lmap[:-1, :-1]).max() <= 1
    # every band under the fine zone is more than `band` of its own spacings thick
    col = lmap[125]
    for lev in (1, 2):
        rows = np.flatnonzero(col == lev)
        assert rows.size > band * 2**lev
    assert d > 0


def test_node_count_grows_with_the_zone_length_not_the_area():
    d = 2.5e-6
    n_short = _block(d, zone=(-0.6e-3, -0.5e-3))[0].n
    n_long = _block(d, zone=(-0.6e-3, -0.4e-3))[0].n
    n_wide_target = _block(d, length=2.8e-3, zone=(-0.6e-3, -0.5e-3))[0].n
    n_uniform = round(1.4e-3 / d) * round(0.3e-3 / d)
    assert n_short < n_uniform / 10
    # doubling the zone's length adds about its fine nodes; doubling the target's adds only coarse ones
    assert n_wide_target - n_short < 0.5 * (n_long - n_short)


def test_h_follows_the_local_spacing():
    st, sp = _block(5e-6)
    r = st.h / (1.2 * sp)
    assert r.min() > 0.6 and r.max() < 1.7
    # away from the jumps h is exactly h_factor d_local
    assert np.mean(r == 1.0) > 0.5
    # neighbours (within the kernel support) differ in h by less than the 2x of the spacing
    from erosion import core

    pairs = core.neighbour_pairs(st.x, st.h, 2.0)
    ratio = st.h[pairs[:, 0]] / st.h[pairs[:, 1]]
    assert np.max(np.maximum(ratio, 1 / ratio)) < 1.8


def test_fixed_layers_follow_the_local_spacing():
    st, sp = _block(5e-6, fixed_layers=3)
    d = 5e-6
    bottom = st.x[1] < -60 * d + 3 * sp
    sides = np.abs(st.x[0]) > 280 * d / 2 - 3 * sp
    assert np.array_equal(st.itype == 0, bottom | sides)
    assert np.all(st.itype[(st.x[1] > -0.2e-3) & (np.abs(st.x[0]) < 0.5e-3)] == 1)  # the top is free


def _study_case(**target):
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "impact.orientation_deg": 30.0,
                 "target.length_mm": 1.4, "target.depth_mm": 0.3, "target.spacing_mm": 0.01,
                 "target.grading": "uniform",  # the study case is graded by default
                 "contact.range": "h",  # the paper's form (the study's default is "spacing")
                 **{f"target.{k}": v for k, v in target.items()}}.items():
        c = casemod.apply_set(c, k, v)
    return c


def test_case_keys_and_errors():
    s = impact.setup(_study_case(grading="graded"))
    assert s.spacing is not None and s.spacing.shape == (s.state.n,)
    fine = s.spacing == s.d
    xv = -0.5e-3
    assert s.state.x[0][fine].min() < xv < s.state.x[0][fine].max()  # the derived zone holds the start point
    assert s.state.x[1].max() == pytest.approx(-0.5 * s.d)
    s2 = impact.setup(_study_case(grading="graded", fine_from_mm=-0.6, fine_to_mm=-0.3, fine_depth_mm=0.05))
    fine = s2.spacing == s2.d
    assert s2.state.x[0][fine].min() == pytest.approx(-0.6e-3 + 0.5 * s2.d)
    # widened to whole cells of the next level (2 d here)
    assert -0.05e-3 - s2.d - 1e-12 <= s2.state.x[1][fine].min() - 0.5 * s2.d <= -0.05e-3 + 1e-12
    u = impact.setup(_study_case())
    assert u.spacing is None and u.node_spacing == u.d
    with pytest.raises(casemod.CaseError, match="target.levels"):
        _study_case(levels=3)  # a graded key on a uniform target
    with pytest.raises(casemod.CaseError, match="target.grading"):
        _study_case(grading="adaptive")
    with pytest.raises(casemod.CaseError, match="from < to"):
        _study_case(grading="graded", fine_from_mm=0.2, fine_to_mm=0.1)
    with pytest.raises(casemod.CaseError, match="outside the target"):
        impact.setup(_study_case(grading="graded", fine_to_mm=4.0, fine_from_mm=3.0))


# ------------------------------------------------------------------ physics on the graded lattice
def _layered(cfg, nx, ny, jz, d, levels, fixed_layers=0):
    """A block whose fine zone spans its whole length: horizontal level jumps only."""
    length, depth = nx * d, ny * d
    return lattice.graded_block(cfg, length, depth, d, (-length / 2, length / 2), jz * d, levels=levels, band=6,
                                fixed_layers=fixed_layers, fixed_sides=fixed_layers > 0)


def _plane_wave(graded: bool):
    """A plane compressive pulse (cos^2, 40 d long, peak 0.1 m/s, linear elastic copper) running down
    from the fine zone (50 d deep) into 2d cells. Returns the times and the mean v_y of the central
    nodes at y = -40 d (fine, above the jump) and y = -81 d (coarse, below it)."""
    cfg = solid.SolidConfig.from_material("ofhc-copper", eos=2, strength=0)
    d, nx, ny = 10e-6, 180, 110
    if graded:
        st, _ = _layered(cfg, nx, ny, 50, d, levels=2)
    else:
        x = solid.lattice(-nx * d / 2, nx * d / 2, -ny * d, 0.0, d)
        n = x.shape[1]
        st = solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, cfg.rho0),
                              h=np.full(n, 1.2 * d), itype=np.ones(n))
    g, cl = cfg.shear_modulus, cfg.longitudinal_speed
    s = (st.x[1] + 25 * d) / (40 * d)
    vy = -0.1 * np.where(np.abs(s) < 0.5, np.cos(np.pi * s) ** 2, 0.0)
    e = vy / cl  # uniaxial strain of a wave running down: sigma_yy = rho0 c_L v_y
    st.v[1] = vy
    st.rho[:] = cfg.rho0 / (1.0 + e)
    st.tau[0], st.tau[1], st.tau[3] = -2 / 3 * g * e, 4 / 3 * g * e, -2 / 3 * g * e
    probes = []
    for yp in (-40 * d, -81 * d):
        dy = np.abs(st.x[1] - yp) + np.where(np.abs(st.x[0]) < 6 * d, 0.0, np.inf)
        probes.append(dy <= dy.min() + 1e-12)
    t, rec = [], []
    while st.time < 80 * d / cl:  # before the side and bottom edges are heard at the probes
        solid.advance(cfg, st, 5)
        t.append(st.time)
        rec.append([st.v[1][m].mean() for m in probes])
    return np.array(t), np.array(rec)


@pytest.fixture(scope="module")
def plane_waves():
    return _plane_wave(True), _plane_wave(False)


@pytest.mark.slow
def test_plane_wave_is_not_reflected_by_a_level_jump(plane_waves):
    """The graded run minus the uniform one above the jump: what the jump reflects, below 2 % of the
    incident peak (measured 0.85 % with the pair correction, 1.27 % without). About 1 min."""
    (tg, vg), (tu, vu) = plane_waves
    incident = np.abs(vu[:, 0]).max()
    assert incident > 0.09
    t = tu[tu <= tg[-1]]  # the graded run's signal at the uniform run's sampling times
    assert np.abs(np.interp(t, tg, vg[:, 0]) - vu[: t.size, 0]).max() < 0.02 * incident


@pytest.fixture(scope="module", params=[80, 40], ids=["pulse80d", "pulse40d"])
def crossing(request):
    return planewave.Geometry(request.param, below=20), planewave.crossing(request.param, below=20)


@pytest.mark.slow
def test_plane_wave_crosses_a_level_jump_with_its_amplitude(crossing):
    """The jump's own transmission (erosion_verification.planewave.transmission): a cos^2 pulse 80 d
    long (40 coarse spacings) and one 40 d long (20), the viscosity as used (alpha = beta = 1); the
    peak 5, 10 and 20 coarse spacings under the jump over the peak 10 d over it, divided by what the
    uniform fine lattice does to the pulse from there to the jump and the uniform coarse lattice from
    the jump down: 1 within 2 %. Measured 1.0068, 1.0046, 1.0023 for 80 d (without viscosity 1.0053,
    1.0051, 1.0057) and 1.0052, 0.9974, 0.9874 for 40 d (without 1.0059, 1.0091, 1.0074). For the
    short pulse so far down the reference, which multiplies the two legs' losses, holds only to about
    1 %: the pulse reaches the jump narrower than the uniform coarse run's and so damps faster in the
    coarse cells. About 30 s (80 d) and 10 s (40 d).

    The graded run's raw peak under the jump is lower than the uniform fine run's: the viscosity of
    the 2d cells (it scales with h) damps the pulse about twice as fast as the fine cells'. The loss
    grows with the path in coarse cells and falls as 1 / pulse^2: it is the coarse lattice's, not the
    jump's. 30 d (15 coarse spacings) under the jump, graded / uniform fine: 0.9486 for the 40 d pulse
    (the first version of this test compared these raw peaks, read 0.949 at 31 d and was a strict
    xfail), 0.9874 for 80 d; without viscosity 1.0275 and 1.0040 (the uniform coarse lattice over the
    fine one there: 1.0141 and 1.0006, its own dispersion). docs/model.md (Graded target) has the
    table; `python -m erosion_verification.planewave` reproduces it."""
    geo, pr = crossing
    d = 10e-6
    assert planewave.at(pr["fine"], -geo.jump * d) > 0.09  # the pulse reaches the jump
    for below in (5, 10, 20):
        t = planewave.transmission(pr["graded"], pr["fine"], pr["coarse"], geo, d, below, above=10)
        assert t == pytest.approx(1.0, abs=0.02), below


def _prestress(cfg, st, p0):
    """A uniform pressure p0 through the linear equation of state (rho = rho0 (1 + p0/K)), no shear stress."""
    st.rho[:] = cfg.rho0 * (1.0 + p0 / (cfg.rho0 * cfg.c0**2))
    st.tau[...] = 0.0


def _patch_test(graded: bool, correct: bool = True) -> float:
    """A confined block pre-compressed uniformly (outer layers held, top included), 300 steps:
    the largest relative deviation of the pressure of the moving nodes from p0."""
    cfg = solid.SolidConfig.from_material("ofhc-copper", eos=2, strength=0)
    d, nx, ny, p0 = 10e-6, 96, 48, 1.0e8
    if graded:
        st, sp = lattice.graded_block(CFG, nx * d, ny * d, d, (-16 * d, 16 * d), 12 * d, levels=3, band=4,
                                      fixed_layers=3, correct=correct)
    else:
        x = solid.lattice(-nx * d / 2, nx * d / 2, -ny * d, 0.0, d)
        n = x.shape[1]
        sp = np.full(n, d)
        fixed = (x[1] < -ny * d + 3 * d) | (np.abs(x[0]) > nx * d / 2 - 3 * d)
        st = solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, cfg.rho0),
                              h=np.full(n, 1.2 * d), itype=np.where(fixed, 0, 1))
    top = st.x[1] > -3 * sp
    st.itype[top] = 0
    _prestress(cfg, st, p0)
    solid.advance(cfg, st, 300)
    moving = st.itype > 0
    return float(np.max(np.abs(st.p[moving] - p0)) / p0)


def test_uniform_prestress_stays_uniform_on_the_uniform_lattice():
    """The patch test's control: on the uniform lattice the pre-stress stays (round-off)."""
    assert _patch_test(graded=False) < 1e-9


def test_uniform_prestress_stays_uniform_across_the_level_jumps():
    """With the pair correction (erosion.model.consistency) the graded block keeps the pre-stress to
    round-off (measured 1e-13, as the uniform lattice); without it the pressure deviates by 0.25 p0."""
    assert _patch_test(graded=True) < 3e-13  # measured 1.0e-13 (docs/model.md, Graded target): 3x that
    assert _patch_test(graded=True, correct=False) > 0.1  # the jumps do push without the correction


def _free_block(shear: bool, switch: str = "none"):
    kw = {"visc_switch": solid.VISC_SWITCH[switch], **({} if shear else {"shear_modulus": 0.0})}
    cfg = solid.SolidConfig.from_material("ofhc-copper", **kw)
    d = 10e-6
    st, sp = lattice.graded_block(cfg, 60 * d, 40 * d, d, (-10 * d, 10 * d), 10 * d, levels=3, band=3,
                                  fixed_layers=0, fixed_sides=False)
    rng = np.random.default_rng(7)
    st.v[...] = rng.normal(0.0, 5.0, st.v.shape)
    return cfg, st


def _momenta(st):
    p = np.sum(st.mass * st.v, axis=1)
    lz = float(np.sum(st.mass * (st.x[0] * st.v[1] - st.x[1] * st.v[0])))
    return p, lz


@pytest.mark.parametrize("shear,switch", [(True, "none"), (False, "none"), (True, "balsara"), (False, "balsara")])
def test_free_graded_block_keeps_its_momentum(shear, switch):
    """Random velocities in a free graded block (Johnson-Cook copper), 200 steps. Every pair
    term is applied +/- with the pair's mean h, so linear momentum is kept to round-off; the
    pair forces are central when the stress is a pressure (no shear modulus), and then the
    angular momentum is kept to round-off too. The Balsara switch scales a pair's viscosity by the
    mean of its two nodes' factors, the same for both: the same holds with it."""
    cfg, st = _free_block(shear, switch)
    scale_p = float(np.sum(st.mass * np.hypot(st.v[0], st.v[1])))
    scale_l = scale_p * 60 * 10e-6
    p0, l0 = _momenta(st)
    solid.advance(cfg, st, 200)
    p1, l1 = _momenta(st)
    assert np.max(np.abs(p1 - p0)) < 1e-13 * scale_p
    assert st.eps_p.max() > 0 or not shear  # the test is not trivially elastic
    if not shear:
        assert abs(l1 - l0) < 1e-13 * scale_l


def _graded_study(spacing):
    return casemod.apply_set(_study_case(grading="graded", spacing_mm=spacing), "output.gif", False)


def test_graded_impact_energy_balance(tmp_path):
    """The study case (particle B, theta_i = 30 deg) on the graded target at 10 um: what the
    particle loses the target gains (kinetic + internal), within 0.25 %."""
    c = _graded_study(0.01)
    s = impact.setup(c)
    r = impact.ImpactRun(s, tmp_path, quiet=True).run()
    h = r.history()
    e_b = 0.5 * s.mass * (h["vx"] ** 2 + h["vy"] ** 2) + 0.5 * s.inertia * h["omega"] ** 2
    e_t = h["target_kinetic"] + h["target_internal"]
    lost, gained = e_b[0] - e_b[-1], e_t[-1] - e_t[0]
    assert lost > 0.5 * e_b[0]  # the particle does lose most of its energy
    assert gained == pytest.approx(lost, rel=2.5e-3)  # measured 8.0e-4 (docs/verification.md, Measured errors): 3x


def test_graded_impact_is_the_same_on_one_and_two_threads(tmp_path, monkeypatch):
    from erosion import core

    monkeypatch.setenv("EROSION_ADAPT_THREADS", "0")  # the team is what is set (erosion.core.sharing)

    c = casemod.apply_set(_graded_study(0.02), "numerics.max_steps", 3000)
    old = core.threads()
    out = []
    try:
        for nt in (1, 2):
            core.set_threads(nt)
            s = impact.setup(c)
            impact.ImpactRun(s, tmp_path / f"t{nt}", quiet=True).run()
            out.append((s.state.x.copy(), s.state.tau.copy(), s.body.state.copy()))
    finally:
        core.set_threads(old)
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


def test_contact_range_tied_to_the_spacing(tmp_path):
    """contact.range = spacing (0.5 local spacings): at 10 um the particle's corner now reaches below
    the original surface (with the paper's h_ik it stays 1.6 um above, measured), and the radial
    contact still conserves energy: what the particle loses the target gains, within 3 %."""
    c = casemod.apply_set(_graded_study(0.01), "contact.range", "spacing")
    s = impact.setup(c)
    assert s.body.range == pytest.approx(0.5 / 1.2)
    r = impact.ImpactRun(s, tmp_path, quiet=True).run()
    h = r.history()
    verts = s.polygon.vertices
    y = h["yc"][:, None] + np.sin(h["theta"])[:, None] * verts[None, :, 0] + \
        np.cos(h["theta"])[:, None] * verts[None, :, 1]
    assert y.min() < -0.5 * s.d
    e_b = 0.5 * s.mass * (h["vx"] ** 2 + h["vy"] ** 2) + 0.5 * s.inertia * h["omega"] ** 2
    e_t = h["target_kinetic"] + h["target_internal"]
    # measured 0.95 % (docs/verification.md, Measured errors): 3x that
    assert e_t[-1] - e_t[0] == pytest.approx(e_b[0] - e_b[-1], rel=0.03)
    with pytest.raises(casemod.CaseError, match="contact.range_spacings"):
        casemod.apply_set(_graded_study(0.01), "contact.range_spacings", 0.4)


def test_cell_search_with_varying_h_matches_the_direct_search():
    """Where h varies the cell list is sized for min(h) and finds each pair from its larger-h side:
    the same pair list as the O(N^2) search, on a graded lattice and on random h."""
    from erosion import core

    st, _ = _block(5e-6)
    rng = np.random.default_rng(3)
    x = st.x + rng.normal(0.0, 1e-7, st.x.shape)
    np.testing.assert_array_equal(core.neighbour_pairs(x, st.h, 2.0, "cells"),
                                  core.neighbour_pairs(x, st.h, 2.0, "direct"))
    xr, hr = rng.uniform(0.0, 1.0, (2, 2000)), rng.uniform(0.005, 0.05, 2000)
    np.testing.assert_array_equal(core.neighbour_pairs(xr, hr, 2.0, "cells"),
                                  core.neighbour_pairs(xr, hr, 2.0, "direct"))
