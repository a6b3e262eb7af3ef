"""The rigid particle and the impact run (paper section 2.2, Eqs. 5-9)."""

import json

import numpy as np
import pytest

from erosion.analysis import measures as analysis
from erosion import case
from erosion.impact import driver as impact
from erosion.model import solid

from builders import small_case


def run(c, tmp_path):
    s = impact.setup(c)
    r = impact.ImpactRun(s, tmp_path, quiet=True).run()
    return s, r, r.history()


def test_free_flight_is_exactly_ballistic():
    c = small_case()
    s = impact.setup(c)
    b, B = s.body, solid.BODY
    b.state[B.yc] += 0.05  # far above the target: no contact
    b.state[B.omega] = 1234.0
    x0, v0, th0 = b.xc, b.vc, b.theta
    h = solid.advance(s.cfg, s.state, 300, body=b, box=s.box)
    t = s.state.time
    np.testing.assert_allclose(b.xc, x0 + v0 * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(b.vc, v0)
    assert b.theta == pytest.approx(th0 + 1234.0 * t, rel=1e-12)
    assert np.all(h[:, solid.HIST.contacts] == 0)


def test_symmetric_normal_impact_corner_down(tmp_path):
    c = small_case(**{"impact.angle_deg": 90.0, "impact.orientation_deg": 0.0, "impact.speed": 60.0})
    s, r, h = run(c, tmp_path)
    assert np.any(h["contacts"] > 0)
    # no rotation: the torque stays at round-off level compared with force x arm (measured 1.2e-12,
    # docs/verification.md, Measured errors; the bound 4x that)
    arm = 0.5e-3
    assert np.abs(h["torque"]).max() < 5e-12 * np.abs(h["fy"]).max() * arm
    assert abs(s.body.omega) < 1e-8 * 60.0 / 1.0e-3  # round-off against V / side
    _, _, f, _ = r.frames[-1]
    body = analysis.main_body(f["x"], f["itype"], s.d)
    xc, ys = analysis.crater_profile(f["x"], body, s.d, -3e-3 + 1e-9, 3e-3 - 1e-9)
    np.testing.assert_allclose(ys, ys[::-1], atol=5e-14 * s.d)  # measured 1.8e-14 d (docs/verification.md): 3x
    assert np.nanmin(ys) < -0.5 * s.d


def test_momentum_energy_and_penetration(tmp_path):
    c = small_case()
    s, r, h = run(c, tmp_path)
    m = s.mass
    st = s.state
    p_body = m * s.body.vc - m * r.frames[0][3][[solid.BODY.vx, solid.BODY.vy]]
    moving = st.itype > 0
    p_target = np.sum(st.mass[moving] * st.v[:, moving], axis=1)
    p_wall = np.array([np.sum(h["reaction_x"] * h["dt"]), np.sum(h["reaction_y"] * h["dt"])])
    # what the particle loses the target gains, with what the fixed layers took
    scale = m * c["impact"]["speed"]
    print("momentum change: body", p_body, "target", p_target, "fixed layers", p_wall)
    # measured 1.5e-5 of m V (docs/verification.md, Measured errors): 3x that
    np.testing.assert_allclose(p_body + p_target + p_wall, 0.0, atol=5e-5 * scale)
    # energy: what the particle loses is the target's kinetic + internal energy gain
    e_b = 0.5 * m * (h["vx"] ** 2 + h["vy"] ** 2) + 0.5 * s.inertia * h["omega"] ** 2
    e_t = h["target_kinetic"] + h["target_internal"]
    lost = e_b[0] - e_b[-1]
    gained = e_t[-1] - e_t[0]
    # measured 0.61 % (docs/verification.md, Measured errors; 0.1-0.5 % in docs/model.md): 3x that
    assert gained == pytest.approx(lost, rel=0.02)
    # chi = 0: the contact lets no node sink more than half a spacing into the contact range
    assert h["max_penetration"].max() < 0.5 * s.d


def test_crater_area_respects_the_energy_bound(tmp_path):
    c = small_case()
    s, r, h = run(c, tmp_path)
    _, _, f, _ = r.frames[-1]
    body = analysis.main_body(f["x"], f["itype"], s.d)
    raw = analysis.crater_measures(*analysis.crater_profile(f["x"], body, s.d, -3e-3, 3e-3), s.d)
    summary = impact.write_results(r)
    ke = 0.5 * s.mass * c["impact"]["speed"] ** 2  # J per m of thickness
    p_dyn = 1.0e9                                   # dynamic hardness of OFHC copper, lower end
    assert 0.0 <= summary["crater_area"] <= ke / p_dyn
    # at 0.1 mm this crater is about 0.2 spacings deep: the summary's profile (the median over
    # +-h) does not count it as a crater; the single-bin profile has it, within the same bound
    assert 0.0 < raw["crater_area"] <= ke / p_dyn
    for f in ("results.h5", "results.xdmf", "summary.json", "crater_profile.png", "trajectory.png",
              "angular_velocity.png", "plastic_strain.png"):
        assert (tmp_path / f).is_file(), f
    data = json.loads((tmp_path / "summary.json").read_text())
    for k in ("case", "n_particles", "n_steps", "t_end", "wall_time_s", "threads", "rebound_speed",
              "rebound_angle_deg", "rebound_omega", "energy_loss", "crater_depth", "crater_length",
              "crater_area", "removed_mass", "contact_episodes", "rake_angle_deg", "angularity_deg",
              "offset_angle_deg", "mechanism"):
        assert k in data, k


def test_resume_equals_uninterrupted(tmp_path):
    c = small_case(**{"numerics.t_end": 2.0e-5})
    full = impact.ImpactRun(impact.setup(c), tmp_path / "a", quiet=True).run()
    cut = impact.ImpactRun(impact.setup(c), tmp_path / "b", quiet=True)
    cut.interrupt_after_steps = full.s.state.step // 2
    with pytest.raises(impact.Interrupted, match="resume with --resume"):
        cut.run()
    assert (tmp_path / "b" / "checkpoint.ckpt").is_file()
    assert (tmp_path / "b" / "frames.partial").is_dir()  # the frames so far, on disk
    resumed = impact.ImpactRun(impact.setup(c), tmp_path / "b", quiet=True).run(resume=True)
    assert resumed.s.state.step == full.s.state.step
    for name in ("x", "v", "rho", "e", "tau", "eps_p", "temp"):
        np.testing.assert_array_equal(getattr(resumed.s.state, name), getattr(full.s.state, name), err_msg=name)
    np.testing.assert_array_equal(resumed.s.body.state, full.s.body.state)
    assert len(resumed.frames) == len(full.frames) > 2
    for fa, fb in zip(full.frames, resumed.frames):
        assert fa[:2] == fb[:2]
        np.testing.assert_array_equal(fa[3], fb[3])
        for k in fa[2]:
            np.testing.assert_array_equal(fa[2][k], fb[2][k], err_msg=k)
    # a checkpoint of another case is refused
    other = case.apply_set(c, "impact.speed", 50.0)
    with pytest.raises(case.CaseError, match="another case"):
        impact.ImpactRun(impact.setup(other), tmp_path / "b", quiet=True).run(resume=True)
    # a checkpoint whose frames are gone is refused with a clear error
    cut2 = impact.ImpactRun(impact.setup(c), tmp_path / "d", quiet=True)
    cut2.interrupt_after_steps = full.s.state.step // 2
    with pytest.raises(impact.Interrupted):
        cut2.run()
    next((tmp_path / "d" / "frames.partial").glob("frame_*.npz")).unlink()
    with pytest.raises(case.CaseError, match="a frame of the checkpoint is missing; run without --resume"):
        impact.ImpactRun(impact.setup(c), tmp_path / "d", quiet=True).run(resume=True)
    # a fresh run in that directory removes the stale checkpoint
    impact.ImpactRun(impact.setup(small_case(**{"numerics.max_steps": 60})), tmp_path / "d", quiet=True).run()
    assert not (tmp_path / "d" / "checkpoint.ckpt").exists()
    resumed.s.case = dict(c, output=dict(c["output"], gif=None))  # no figures: the results only
    impact.write_results(resumed)
    assert not (tmp_path / "b" / "frames.partial").exists() and not (tmp_path / "b" / "checkpoint.ckpt").exists()
    import h5py

    with h5py.File(tmp_path / "b" / "results.h5") as f:
        assert len(f["frames"]) == len(full.frames)


def test_the_same_impact_without_python(tmp_path, erosion_sph):
    """--deck writes a deck that erosion-sph runs to the same result; --post turns it into the same results."""
    import subprocess

    c = small_case(**{"numerics.max_steps": 400})
    deck = impact.write_deck(c, tmp_path / "deck")
    r = subprocess.run([str(erosion_sph), str(deck)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from_deck = impact.post(tmp_path / "deck")
    s = impact.setup(c)
    py = impact.ImpactRun(s, tmp_path / "py", quiet=True).run()
    from_py = impact.write_results(py)
    a = np.loadtxt(tmp_path / "deck" / "frames.dat", ndmin=2)[-1]
    np.testing.assert_allclose(a[3:], py.s.body.state, rtol=1e-12, atol=1e-15)  # index, step, time, the slots
    last = np.loadtxt(tmp_path / "deck" / f"frame_{int(a[0]):06d}.dat", ndmin=2)
    np.testing.assert_allclose(last[:, [solid.FRAME.x, solid.FRAME.y]].T, py.s.state.x, rtol=0, atol=1e-15)
    for k in ("rebound_speed", "rebound_omega", "energy_loss", "crater_depth", "crater_area", "n_steps"):
        assert from_deck[k] == pytest.approx(from_py[k], rel=1e-9, abs=1e-15), k


@pytest.mark.parametrize("theta", [-20.0, 20.0])
def test_offset_angle_sign_sets_the_rotation(tmp_path, theta):
    """Negative gamma drives forward rotation (the paper, Fig. 15); mirror cases mirror the spin."""
    c = small_case(**{"impact.angle_deg": 90.0, "impact.orientation_deg": theta, "numerics.t_end": 1.0e-4})
    s, r, h = run(c, tmp_path)
    summary = impact.write_results(r)
    assert np.sign(summary["offset_angle_deg"]) == np.sign(theta)
    assert np.sign(summary["rebound_omega"]) == np.sign(summary["offset_angle_deg"])
    assert abs(summary["rebound_omega"]) > 1000.0


def test_vertex_impacts_are_told_apart_by_the_striking_corner():
    t = np.arange(40) * 1e-6
    mask = np.zeros(40, dtype=np.int64)
    mask[2:30] |= 1 << 0     # vertex 0 from 2 us
    mask[18:26] |= 1 << 3    # vertex 3 lands 16 us later while vertex 0 still touches
    hits = analysis.vertex_impacts(mask, t)
    assert [h["vertices"] for h in hits] == [[0], [3]]
    assert hits[1]["t_from"] == pytest.approx(18e-6)
    # a face landing flat: both of its corners within 1 us is one impact
    flat = np.zeros(40, dtype=np.int64)
    flat[5:20] |= 1 << 1
    flat[6:20] |= 1 << 2
    assert [h["vertices"] for h in analysis.vertex_impacts(flat, t)] == [[1, 2]]
    # the same corner back after a pause longer than 5 us is a new impact
    again = np.zeros(40, dtype=np.int64)
    again[1:5] = 1
    again[15:20] = 1
    assert len(analysis.vertex_impacts(again, t)) == 2
    assert analysis.vertex_impacts(np.zeros(40, dtype=np.int64), t) == []


@pytest.mark.slow
@pytest.mark.timeout(600)  # measured 137 s on one thread beside other jobs, 250 s beside three; the default is 300 s
def test_default_case_strikes_with_its_tip_then_its_rear_corner_and_turns_backward(tmp_path):
    """The paper's validation case (section 3, Fig. 6): a primary and a secondary crater made
    by two corners, the tip first, and the particle turning backward as it leaves.

    What holds in every realisation at the case's resolution and one halving finer (graded,
    0.05 mm: eight realisations, python -m erosion.sweep default --orientation 50
    --realisations 8; 0.025 mm: four, python -m erosion.converge default --spacings
    0.05,0.025 --realisations 4; docs/convergence.md): the tip strikes first and the rear
    corner second, the particle leaves turning backward and sheds a chip (cutting-II). Its
    energy loss lay in 0.827 to 0.907 over the eight at 0.05 mm (this run, the case as
    given: 0.878); it falls under the halving (0.78 to 0.81 at 0.025 mm), so only this
    resolution's range is asserted."""
    c = case.apply_set(case.load("default"), "output.gif", False)
    s, r, h = run(c, tmp_path)
    res = analysis.impact_summary(s, r.frames, h)
    assert 0.80 < res["energy_loss"] < 0.93
    assert res["contact_episodes"] >= 2
    first, second = res["impacts"][:2]
    assert first["vertices"] == [s.descriptors.vertex]
    assert second["vertices"] != first["vertices"]
    assert res["craters"] >= 2
    assert res["rebound_omega"] > 0  # backward
    assert res["mechanism"] == "cutting-II"


def test_target_top_is_at_zero_when_depth_is_not_a_multiple_of_the_spacing():
    c = case.apply_set(small_case(), "target.depth_mm", 2.45)  # 24.5 spacings
    s = impact.setup(c)
    assert s.state.x[1].max() == pytest.approx(-0.5 * s.d, abs=1e-12)
    xc, ys = analysis.crater_profile(s.state.x, np.ones(s.state.n, bool), s.d, -2e-3, 2e-3)
    np.testing.assert_allclose(ys, 0.0, atol=1e-12)


@pytest.mark.slow
def test_one_and_two_threads_give_the_same_impact(tmp_path, monkeypatch):
    """The default case at 0.2 mm on 1 and on 2 OpenMP threads: the pair sums go
    to fixed blocks added in block order, so the whole run is the same bit for bit."""
    from erosion import core

    monkeypatch.setenv("EROSION_ADAPT_THREADS", "0")  # the team is what is set (erosion.core.sharing)

    c = case.apply_set(case.apply_set(case.load("default"), "target.spacing_mm", 0.2), "output.gif", False)
    old = core.threads()
    res = []
    try:
        for nt in (1, 2):
            core.set_threads(nt)
            s, r, h = run(c, tmp_path / f"t{nt}")
            res.append((analysis.impact_summary(s, r.frames, h), s.state.x.copy(), s.body.state.copy()))
    finally:
        core.set_threads(old)
    (a, xa, ba), (b, xb, bb) = res
    np.testing.assert_array_equal(xa, xb)
    np.testing.assert_array_equal(ba, bb)
    assert b["crater_depth"] == a["crater_depth"]
    assert b["rebound_velocity"] == a["rebound_velocity"]


def test_the_rates_do_not_depend_on_the_thread_count(monkeypatch):
    """600 steps of the default set-up (0.1 mm, in contact), 1 and 2 threads: bitwise equal."""
    from erosion import core

    monkeypatch.setenv("EROSION_ADAPT_THREADS", "0")  # the team is what is set (erosion.core.sharing)

    c = case.load("default")
    old = core.threads()
    out = []
    try:
        for nt in (1, 2):
            core.set_threads(nt)
            s = impact.setup(c)
            h = solid.advance(s.cfg, s.state, 600, body=s.body, box=s.box)
            assert h[-1, solid.HIST.contacts] > 0
            out.append((s.state.x.copy(), s.state.v.copy(), s.state.tau.copy(), s.state.e.copy(), s.body.state.copy()))
    finally:
        core.set_threads(old)
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("fraction", [0.3, 0.9])
def test_resume_stops_where_the_uninterrupted_run_stops(tmp_path, fraction):
    """A run that ends by the free-flight stop check, interrupted during and after
    the contact: the resumed run stops at the same step with the same state."""
    c = case.apply_set(case.apply_set(case.load("study"), "target.spacing_mm", 0.05), "output.gif", False)
    full = impact.ImpactRun(impact.setup(c), tmp_path / "a", quiet=True).run()
    assert "free flight" in full.stop_reason
    cut = impact.ImpactRun(impact.setup(c), tmp_path / "b", quiet=True)
    cut.interrupt_after_steps = int(fraction * full.s.state.step)
    with pytest.raises(impact.Interrupted):
        cut.run()
    resumed = impact.ImpactRun(impact.setup(c), tmp_path / "b", quiet=True).run(resume=True)
    assert resumed.s.state.step == full.s.state.step
    assert resumed.stop_reason == full.stop_reason
    for name in ("x", "v", "tau", "eps_p"):
        np.testing.assert_array_equal(getattr(resumed.s.state, name), getattr(full.s.state, name), err_msg=name)
    np.testing.assert_array_equal(resumed.s.body.state, full.s.body.state)


def test_per_node_contact_record_matches_the_history(tmp_path):
    """tcon: first/last contact time and deepest penetration per node agree with the
    per-step history (contact times, largest penetration of each step)."""
    c = small_case(**{"numerics.t_end": 2.0e-5})
    s, r, h = run(c, tmp_path)
    tc = s.state.tcon
    touched = tc[0] >= 0
    assert touched.any() and np.all(tc[:, ~touched] == -1.0)
    on = h["contacts"] > 0
    assert tc[0][touched].min() == pytest.approx(h["time"][on].min() - h["dt"][on][0], rel=1e-9)
    assert tc[1][touched].max() == pytest.approx(h["time"][on].max() - h["dt"][on][-1], rel=1e-9)
    assert np.all(tc[1][touched] >= tc[0][touched])
    hik = 0.5 * (s.state.h + s.body.h)
    assert np.max(tc[2][touched] * hik[touched]) == pytest.approx(h["max_penetration"].max(), rel=1e-12)
