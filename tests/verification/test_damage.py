"""Johnson-Cook damage in the SPH solid: what a failed node carries (docs/model.md, "Damage and failure").

The material-point checks of the law itself (failure strain at triaxiality 1/3 and 0,
the rate and temperature factors, no damage in elastic loading or below the cut-off)
are in fortran/tests/test_material_laws.f90 (tests/verification/test_material_laws.py).
"""

import numpy as np
import pytest

from erosion import case
from erosion.impact import driver as impact
from erosion.model import materials, solid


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


def test_a_failed_node_pulled_apart_opens_a_crack_and_does_not_dilate():
    """Under a uniform expansion (div v = 2e5 /s) an intact block's density falls; a failed one's
    does not fall below the density it had below the reference density (0.99 rho0); one
    compressed above rho0 relaxes to rho0 and stops there (to within one step's change)."""
    cfg = jc_damage_cfg()
    rate = 1e5
    blocks = []
    for failed, ratio in ((False, 1.0), (True, 0.99), (True, 1.0005)):
        st = free_block(cfg, ratio)
        st.v = solid.core.convert(rate * (st.x - st.x.mean(axis=1, keepdims=True)))
        if failed:
            st.damage[:] = 1.0
        solid.advance(cfg, st, 20, dt_fixed=1e-9)  # a strain of 2e-3 each way
        blocks.append(st)
    intact, low, high = blocks
    assert np.median(intact.rho) < (1.0 - 3e-3) * cfg.rho0  # ~ exp(-4e-3) inside: the block dilated
    assert low.rho.min() >= 0.99 * cfg.rho0
    # the rule acts on the rate: the step that crosses rho0 still lowers the density, by at most
    # one step's change, rho div(v) dt = 2e-4 rho0; then it holds
    assert high.rho.min() >= (1.0 - 2e-4) * cfg.rho0 and high.rho.max() < 1.0005 * cfg.rho0
    assert np.all(high.rho < 1.0004 * cfg.rho0)  # it did relax: compressed, a failed node pushes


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


@pytest.fixture(scope="module")
def bar():
    from erosion import core
    from erosion_verification import tensile

    n0 = core.threads()
    core.set_threads(1)  # 1320 nodes: a second thread gains little and suffers on a busy machine
    try:
        return tensile.run_bar(d=0.05e-3, probe_times=(3.0e-5,))  # about 9,800 steps (10 s of CPU)
    finally:
        core.set_threads(n0)


@pytest.mark.slow
def test_tensile_bar_fails_in_the_neck(bar):
    print({k: bar[k] for k in ("failed_row", "mid_row", "section_strain", "failed_eps_p", "triaxiality", "eps_f")})
    assert bar["failed"]
    # the first failure is in the neck: the rows of the warmer band at mid length, not at a grip
    assert abs(bar["failed_row"] - bar["mid_row"]) <= 4
    # the section has thinned: a neck
    assert bar["section_width"] < 0.85 * bar["section_width0"]
    # the probe at 30 us, before the failure: the neck and its largest strain were still growing
    (probe,) = bar["probes"]
    assert probe["time"] < bar["time"]
    assert 0.0 < probe["peak_section_strain"] < bar["section_strain"]
    assert 0.0 < probe["max_eps_p_mid"] < bar["failed_eps_p"]


@pytest.mark.slow
@pytest.mark.xfail(raises=AssertionError, reason="at 0.05 mm the section strain at the first failure is 0.60 against eps_f = "
                   "1.02 at the section's triaxiality 0.91 (ratio 0.59; 0.95 at 0.1 mm, 0.43 at 0.025 mm): with the "
                   "pressure noise removed (delta-SPH) and a driven grip the SPH neck localises into crossing shear "
                   "bands a few nodes wide, and the first node fails at their crossing at eps_p 0.92 while the section "
                   "has strained 0.60; the localisation narrows with the spacing (not converged). Without any failure "
                   "the SPH bar itself comes apart along the bands at a section strain of about 0.60 at 0.05 mm (0.54 "
                   "at 0.025 mm, 1.84 at 0.1 mm): the local damage fails at about that point; docs/damage.md")
def test_section_strain_at_failure_is_eps_f_at_the_measured_triaxiality(bar):
    assert bar["ratio"] == pytest.approx(1.0, abs=0.10)


@pytest.fixture(scope="module")
def notched_bar():
    from erosion import core
    from erosion_verification import tensile

    n0 = core.threads()
    core.set_threads(1)
    try:  # two semicircular notches of 0.25 mm radius leave a ligament of 0.5 mm; no warm seed
        # on to the bar's fracture: about 4,800 steps (5 s of CPU)
        return tensile.run_bar(d=0.05e-3, notch_radius=0.25e-3, warm_k=0.0, until="fracture")
    finally:
        core.set_threads(n0)


@pytest.mark.slow
def test_a_notched_bar_necks_and_fails_in_its_notch(notched_bar):
    """The notch fixes where the bar necks, the same at every spacing, and the crack that starts at its
    first failed node runs through that section (the bar's fracture: the force across it falls below
    half its peak). Its ratio of the section strain to eps_f is not asserted: at the first failure
    1.14, 1.00, 0.91 and 0.67 at 0.1, 0.05, 0.025 and 0.0125 mm, at the fracture 1.14, 1.12, 1.00 and
    0.83 (docs/damage.md), falling with the spacing either way; the ratio's check stays the plain
    bar's, the xfail above."""
    b = notched_bar
    print({k: b[k] for k in ("failed_row", "mid_row", "section_strain", "failed_eps_p", "triaxiality", "eps_f", "ratio")})
    print({k: b["fracture"][k] for k in ("section_strain", "section_failed_nodes", "force_fraction", "ratio")})
    assert b["failed"] and not b["torn"]
    assert abs(b["failed_row"] - b["mid_row"]) <= 1  # in the notch's section
    assert b["section_width0"] == pytest.approx(0.5e-3, rel=1e-9)  # the ligament
    assert b["section_width"] < 0.6 * b["section_width0"]  # it necked
    assert b["triaxiality"] > 0.577  # above plane-strain tension's: the notch raises it
    f = b["fracture"]  # the same section, later, with more of its nodes failed and its load gone
    assert f["failed_row"] == b["failed_row"] and f["force_fraction"] < 0.5
    assert f["time"] >= b["time_first_failure"] and f["section_strain"] >= b["section_strain"]
    assert f["section_failed_nodes"] >= 1 and f["failed_nodes"] >= b["failed_nodes"]


@pytest.fixture(scope="module")
def nonlocal_bar():
    from erosion import core
    from erosion_verification import tensile

    n0 = core.threads()
    core.set_threads(1)
    try:
        return tensile.run_bar(d=0.05e-3, damage_length=0.2e-3)  # about 14,800 steps (30 s of CPU)
    finally:
        core.set_threads(n0)


@pytest.mark.slow
@pytest.mark.xfail(raises=AssertionError, reason="with the nonlocal damage (l = 0.2 mm) no node has failed when the SPH bar "
                   "comes apart along its shear bands (section strain 0.59, largest D 0.58 at 0.05 mm; l = 0.1 mm: "
                   "D 0.82; at 0.025 mm D 0.42 and 0.51); at 0.1 mm the ratio is 1.21 (l = 0.2 mm) and 1.02 "
                   "(l = 0.1 mm); before a failure the damage does not act on the motion, so the nonlocal damage "
                   "cannot delay the SPH bar's own separation; docs/damage.md")
def test_with_the_nonlocal_damage_the_section_strain_at_failure_is_eps_f(nonlocal_bar):
    print({k: nonlocal_bar.get(k) for k in ("failed", "torn", "tear_time", "tear_section_strain", "tear_max_damage",
                                            "ratio")})
    assert nonlocal_bar["failed"]
    assert nonlocal_bar["ratio"] == pytest.approx(1.0, abs=0.10)


def test_removed_material_is_what_failed_nodes_no_longer_hold():
    from erosion.analysis import measures as analysis, removal

    d = 0.1e-3
    x = solid.lattice(0.0, 2e-3, -1e-3, 0.0, d)
    n = x.shape[1]
    itype = np.where(x[1] < -0.7e-3, 0, 1)
    v = np.zeros((2, n))
    dmg = np.zeros(n)
    np.testing.assert_array_equal(removal.target_body(x, v, itype, dmg, d, 1.0), analysis.main_body(x, itype, d))
    # a failed row and a failed column cut off the top two rows over x < 1 mm
    cut = ((x[0] < 1.1e-3) & np.isclose(x[1], -0.25e-3)) | (np.isclose(x[0], 1.05e-3) & (x[1] > -0.3e-3))
    top = (x[0] < 1e-3) & (x[1] > -0.2e-3)
    dmg[cut] = 1.0
    # the failed nodes at rest still lie on the body; the intact piece they held is cut off
    body = removal.target_body(x, v, itype, dmg, d, 1.0)
    np.testing.assert_array_equal(~body, top)
    # failed nodes moving up faster than v_away are removed too
    v[1, cut] = 5.0
    body2 = removal.target_body(x, v, itype, dmg, d, 1.0)
    np.testing.assert_array_equal(~body2, top | cut)
    ch = removal.chips(x, x, ~body, np.ones(n), np.full((3, n), -1.0), d, [], 1.0, dmg >= 1)
    assert len(ch) == 1 and ch[0]["nodes"] == int((~body).sum()) and ch[0]["impact"] == 0
    # every link it broke ends on a failed node: cut off by failure
    assert ch[0]["by"] == "failure" and ch[0]["broken_links"] > 0 and ch[0]["intact_broken_links"] == 0
    # the piece breaks in two in flight (intact nodes part): each half is still a piece cut off by failure
    xf = x.copy()
    xf[1, top] += 1e-3
    xf[0, top & (x[0] > 0.5e-3)] += 1e-3
    ch = removal.chips(x, xf, top, np.ones(n), np.full((3, n), -1.0), d, [], 1.0, dmg >= 1)
    assert len(ch) == 2 and all(c["by"] == "failure" for c in ch) and sum(c["nodes"] for c in ch) == top.sum()


def test_a_chip_that_parted_without_failed_material_is_a_numerical_separation():
    from erosion.analysis import removal

    d = 0.1e-3
    x0 = solid.lattice(0.0, 2e-3, -1e-3, 0.0, d)
    n = x0.shape[1]
    itype = np.where(x0[1] < -0.7e-3, 0, 1)
    top = (x0[0] < 1e-3) & (x0[1] > -0.2e-3)  # the top two rows over x < 1 mm
    x = x0.copy()
    x[1, top] += 3 * d  # lifted off as a whole: intact nodes moved apart
    no = np.zeros(n, dtype=bool)
    body = removal.target_body(x, np.zeros((2, n)), itype, np.zeros(n), d, 1.0)
    np.testing.assert_array_equal(~body, top)
    tcon = np.full((3, n), -1.0)
    ch = removal.chips(x0, x, ~body, np.ones(n), tcon, d, [], 1.0, no)
    assert len(ch) == 1 and ch[0]["by"] == "separation"
    assert ch[0]["intact_broken_links"] == ch[0]["broken_links"] > 0
    # it parted along its bottom (y = -0.2 mm) and its right side (x = 1 mm)
    assert 0.0 < ch[0]["parted_x"] < 1e-3 and -0.2e-3 <= ch[0]["parted_y"] < 0.0
    # failed nodes along the bottom only: the right side still tore through intact nodes
    below = (x0[0] < 1e-3) & np.isclose(x0[1], -0.25e-3)
    ch = removal.chips(x0, x, ~body, np.ones(n), tcon, d, [], 1.0, below)
    assert ch[0]["by"] == "separation" and 0 < ch[0]["intact_broken_links"] < ch[0]["broken_links"]
    assert ch[0]["parted_x"] == pytest.approx(1e-3)  # the intact links that broke are those at x = 1 mm


def test_impact_with_damage_writes_the_damage_and_keeps_the_energy_balance(tmp_path):
    import json

    import h5py

    from builders import small_case

    # a 1 mm rhombus with the default case's positive rake, fast, into the less ductile 6061-T6: it cuts
    c = small_case(**{"particle.shape": "rhombus", "target.material": "al6061-t6", "target.damage": "johnson-cook",
                      "impact.speed": 150.0,
                      "impact.x_mm": -1.0})
    s = impact.setup(c)
    r = impact.ImpactRun(s, tmp_path, quiet=True).run()
    summary = impact.write_results(r)
    h = r.history()
    print({k: summary[k] for k in ("failed_nodes", "removed_mass", "chip_mass", "removed_nodes", "mechanism")})
    assert summary["failed_nodes"] > 0
    assert summary["failed_nodes"] == int((s.state.damage >= 1).sum())
    assert 0 <= summary["chip_mass"] <= summary["removed_mass"]
    # every node off the body is in a chip, cut off by failure or parted by numerical separation
    off = summary["removed_nodes"] + summary["numerical_separation_nodes"]
    assert off == sum(c["nodes"] for c in summary["chips"]) or len(summary["chips"]) == 10
    # what the particle lost is in the target: the body and the removed material
    lost = (summary["particle_energy_initial_per_thickness"] - summary["particle_energy_final_per_thickness"])
    # measured 1.0 % (docs/verification.md, Measured errors): 3x that
    assert summary["target_energy_gain_per_thickness"] == pytest.approx(lost, rel=0.03)
    split = (summary["body_energy_gain"] + summary["removed_energy_gain"]) / summary["thickness"]
    e_t = h["target_kinetic"] + h["target_internal"]
    assert split == pytest.approx(e_t[-1] - e_t[0], rel=1e-12)  # the same sum split in two: measured 1e-16
    with h5py.File(tmp_path / "results.h5") as f:
        last = sorted(f["frames"])[-1]
        np.testing.assert_array_equal(f["frames"][last]["damage"][:], s.state.damage)
    assert "damage" in (tmp_path / "results.xdmf").read_text()
    assert (tmp_path / "chip.png").stat().st_size > 10000
    assert json.loads((tmp_path / "summary.json").read_text())["failed_nodes"] == summary["failed_nodes"]


def test_the_damage_is_state_that_the_checkpoint_carries(tmp_path):
    from builders import small_case

    c = small_case(**{"target.damage": "johnson-cook"})
    s = impact.setup(c)
    run = impact.ImpactRun(s, tmp_path, quiet=True)
    s.state.damage[:7] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0]
    run.save_checkpoint()
    s2 = impact.setup(c)
    r2 = impact.ImpactRun(s2, tmp_path, quiet=True)
    r2.load_checkpoint()
    np.testing.assert_array_equal(s2.state.damage, s.state.damage)
    assert "damage" in s.state.arrays()


@pytest.mark.parametrize("line, fragment", [
    ("damage = 1", "solid: damage = 1: erosion-sph decks do not support damage (allowed: 0, none)"),
    ("damage = 0, jc_d1 = 0.54", "solid: jc_d1: a damage constant, which erosion-sph decks do not use"),
    ("jc_d5 = 1.12", "solid: jc_d5: a damage constant"),
    ("damage_href = 0.0", "solid: damage_href: a damage constant"),
    ("damage_length = 0.0", "solid: damage_length: a damage constant"),
])
def test_an_erosion_sph_deck_refuses_damage(tmp_path, erosion_sph, line, fragment):
    """erosion-sph does not carry the damage: a deck asking for it, or setting a damage constant
    that it would ignore, is an input error naming the key, before any output."""
    import subprocess

    from builders import tiny_case

    d = tmp_path / "deck"
    nml = impact.write_deck(tiny_case(**{"numerics.max_steps": 10}), d)
    text = nml.read_text()
    assert "damage" not in text and "jc_d" not in text  # the Python side writes none
    nml.write_text(text.replace("&solid\n", f"&solid\n  {line}\n", 1))
    r = subprocess.run([str(erosion_sph), str(nml)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert fragment in r.stderr, r.stderr
    assert not (d / "frames.dat").exists()
    # damage = 0 (none) alone is allowed and runs
    nml.write_text(text.replace("&solid\n", "&solid\n  damage = 0\n", 1))
    r = subprocess.run([str(erosion_sph), str(nml)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert (d / "frames.dat").exists()


def test_the_regularised_failure_strain_scales_with_the_smoothing_length():
    """damage_href > 0: eps_f damage_href / h, so a node of h = damage_href / 2 collects half the damage
    (before any failure the damage does not feed back on the flow)."""
    runs = []
    for href in (0.0, 2.4e-4):  # h = 1.2e-4
        cfg = jc_damage_cfg(damage_href=href)
        st = free_block(cfg, 1.0, nx=20, ny=6)
        st.v[0] = 2.0e4 * (st.x[0] - st.x[0].mean())
        solid.advance(cfg, st, 100)
        runs.append(st.damage.copy())
    assert runs[0].max() > 1e-3 and runs[0].max() < 1.0
    np.testing.assert_allclose(runs[1], 0.5 * runs[0], rtol=1e-12, atol=1e-300)


def test_the_damage_spacing_key():
    with pytest.raises(case.CaseError, match="target.damage_spacing_mm = 0.1 is ignored with target.damage"):
        case.apply_set(case.load("default"), "target.damage_spacing_mm", 0.1)  # ignored without damage
    c = case.apply_set(case.load("default"), "target.damage", "johnson-cook")
    c = case.apply_set(c, "target.damage_spacing_mm", 0.1)
    c = case.apply_set(c, "target.spacing_mm", 0.2)
    s = impact.setup(c)
    assert s.cfg.damage_href == pytest.approx(0.1e-3 * 1.2, rel=1e-12)
    assert impact.setup(case.load("default")).cfg.damage_href == 0.0


@pytest.mark.xfail(raises=AssertionError, reason="physics check that fails with flow_rate = previous (the rule of the case "
                   "files before version 0.2, and still the core's SolidConfig default that the verification bars "
                   "use; the case files' default is implicit): the flow stress takes its rate factor from the "
                   "previous step's plastic rate, so a node that yields at one step is elastic at the next (its "
                   "flow stress raised by the rate factor) and the plastic rate alternates with 0; measured at "
                   "0.1 mm: 61 % of the plain bar's gauge nodes have rate 0 at any step from 4 to 23 us; the "
                   "finite-element bar with the same law carries a von Mises stress of 242 MPa against 291 MPa "
                   "with the step's total strain rate (docs/damage.md, the bar in finite elements)")
def test_the_plastic_rate_of_a_steadily_stretched_bar_does_not_alternate_with_zero():
    from erosion_verification import tensile

    cfg = solid.SolidConfig.from_material("ofhc-copper", damage=1, art_stress=True, as_dp=1e-4, as_eps=1.0, delta=0.1,
                                          flow_rate=solid.FLOW_RATE["previous"])
    st, top, row, col, g, ny = tensile.bar_state(cfg, 1e-3, 3e-3, 1e-4, 3, 0, 20.0, 2, 30.0, 1.5, True, 0.0)
    gauge = (row >= g) & (row < ny - g)
    solid.advance(cfg, st, 1200)
    assert st.eps_p[gauge].min() > 0.01  # the whole gauge yields
    assert np.mean(st.eps_rate[gauge] == 0.0) < 0.05


def test_with_the_implicit_flow_stress_rate_a_stretched_bar_yields_at_every_step_on_its_surface():
    # numerics.flow_stress_rate = "implicit": the return solved with the rate of its own increment
    from erosion_verification import tensile

    cfg = solid.SolidConfig.from_material("ofhc-copper", damage=1, art_stress=True, as_dp=1e-4, as_eps=1.0, delta=0.1,
                                          flow_rate=solid.FLOW_RATE["implicit"])
    st, top, row, col, g, ny = tensile.bar_state(cfg, 1e-3, 3e-3, 1e-4, 3, 0, 20.0, 2, 30.0, 1.5, True, 0.0)
    gauge = (row >= g) & (row < ny - g)
    solid.advance(cfg, st, 1200)
    assert st.eps_p[gauge].min() > 0.01
    assert np.mean(st.eps_rate[gauge] == 0.0) < 0.05
    on = gauge & (st.eps_rate > 0) & (st.damage < 1)
    t_star = (st.temp[on] - cfg.t_ref) / (cfg.t_melt - cfg.t_ref)
    y = ((cfg.jc_a + cfg.jc_b * st.eps_p[on] ** cfg.jc_n)
         * (1 + cfg.jc_c * np.log(np.maximum(st.eps_rate[on] / cfg.eps_rate_0, 1.0))) * (1 - t_star ** cfg.jc_m))
    # the flow stress at the node's own rate (the temperature is the step's end's: its heating moves
    # the thermal factor by about 1e-5)
    assert np.allclose(st.von_mises()[on], y, rtol=1e-4)
    # the rate hardening the previous step's rate loses: the same bar carries more
    cfg0 = solid.SolidConfig.from_material("ofhc-copper", damage=1, art_stress=True, as_dp=1e-4, as_eps=1.0, delta=0.1)
    st0, *_ = tensile.bar_state(cfg0, 1e-3, 3e-3, 1e-4, 3, 0, 20.0, 2, 30.0, 1.5, True, 0.0)
    solid.advance(cfg0, st0, 1200)
    assert np.median(st.von_mises()[gauge]) > 1.1 * np.median(st0.von_mises()[gauge])
