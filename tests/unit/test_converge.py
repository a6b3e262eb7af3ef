"""Grid convergence (python -m erosion.converge) and the robust crater profile."""

import json
import math
import os

import numpy as np
import pytest

from erosion.analysis import measures as analysis
from erosion.study import converge


# ---------------------------------------------------------------- the arithmetic on made-up sequences
@pytest.mark.parametrize("p", [0.7, 1.0, 1.5, 2.0, 3.0])
@pytest.mark.parametrize("d", [(0.04, 0.02, 0.01), (0.03, 0.02, 0.01), (0.09, 0.03, 0.02)])
def test_order_and_richardson_recover_a_known_power_law(p, d):
    """f(d) = a + C d^p: the observed order is p, the extrapolation is a (constant and varying ratio)."""
    a, c = 2.5, -40.0
    f = [a + c * x ** p for x in d]
    q = converge.analyse(f, d, tolerance=0.05)
    assert q["order"] == pytest.approx(p, rel=1e-8)
    assert q["extrapolated"] == pytest.approx(a, rel=1e-9)
    # with the exact order the GCI without its safety factor is the exact error of the finest level
    true_error = abs(f[-1] - a) / abs(f[-1])
    if p <= 2.0:  # the GCI uses min(p, max_order = 2)
        assert q["gci"] / 1.25 == pytest.approx(true_error, rel=1e-8)
    else:
        assert q["gci"] > 1.25 * true_error  # capped order: more cautious
    assert q["change"] == pytest.approx(abs(f[-1] - f[-2]) / abs(f[-1]), rel=1e-12)
    assert q["converged"] == (q["change"] < 0.05)


def test_four_levels_give_the_order_of_each_triple():
    d = [0.08, 0.04, 0.02, 0.01]
    f = [1.0 + 0.3 * x for x in d]
    q = converge.analyse(f, d)
    assert q["orders"] == pytest.approx([1.0, 1.0], rel=1e-9)
    assert q["converged"] is None and q["tolerance"] is None


def test_oscillating_diverging_and_two_levels_give_no_order():
    d = (0.04, 0.02, 0.01)
    for f in ([1.0, 1.2, 1.1], [1.0, 1.1, 1.3], [5.0, 5.0, 4.0], [30e-6, 35e-6, 40e-6]):
        # oscillating, diverging, a flat pair, equal steps (order ~0 from round-off)
        q = converge.analyse(f, d)
        assert q["order"] is None and q["extrapolated"] is None
        # Roache's two-grid form: safety 3, assumed formal order 1, ratio 2
        assert q["gci_safety"] == 3.0
        assert q["gci"] == pytest.approx(3.0 * abs(f[2] - f[1]) / abs(f[2]) / (2.0 - 1.0))
    q = converge.analyse([2.0, 2.1], [0.02, 0.01], tolerance=0.1, formal_order=2.0)
    assert q["order"] is None and q["gci"] == pytest.approx(3.0 * 0.1 / 2.1 / 3.0)
    assert q["converged"] is True


def test_relative_change_of_a_sign_flip_and_of_zeros():
    assert converge.relative_change(-100.0, 100.0) == pytest.approx(2.0)  # omega changing its sense
    assert converge.relative_change(0.0, 0.0) == 0.0
    assert converge.relative_change(0.0, 1.0) == math.inf
    assert converge.analyse([1.0, 0.0], [0.02, 0.01], tolerance=0.05)["converged"] is False


def test_observed_order_needs_increasing_spacings():
    with pytest.raises(ValueError):
        converge.observed_order((1, 2, 3), (0.01, 0.01, 0.02))


# ---------------------------------------------------------------- the robust profile
def lattice(nx=60, ny=8, d=1.0):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = np.vstack([(i.ravel() + 0.5) * d - nx * d / 2, -(j.ravel() + 0.5) * d])
    return x


def test_a_missing_column_sets_the_single_bin_depth_but_not_the_robust_one():
    d = 1.0
    x = lattice(d=d)
    keep = ~((np.abs(x[0] - 3.5) < 1e-9) & (x[1] > -3.0))  # a column 3 nodes short at x = 3.5
    x = x[:, keep]
    body = np.ones(x.shape[1], bool)
    xc, ys = analysis.crater_profile(x, body, d, -30.0, 30.0)
    assert analysis.crater_measures(xc, ys, d, pair=False)["crater_depth"] == pytest.approx(3.0)
    assert analysis.crater_measures(xc, ys, d)["crater_depth"] == 0.0  # the pair rule alone drops it too
    xc, ys = analysis.crater_profile(x, body, d, -30.0, 30.0, smooth=1.2 * d)
    for pair in (False, True):
        m = analysis.crater_measures(xc, ys, d, pair=pair)
        assert m["crater_depth"] == 0.0 and m["craters"] == 0


def test_two_pits_one_bin_apart_do_not_set_the_depth_and_a_tip_loses_at_most_its_slope_times_d():
    """A crater floor 3 deep and 10 bins wide with two one-bin pits, one node deeper, one bin
    apart (two of the median's three bins): the median keeps them, the pair rule does not.
    A V-shaped crater of slope 1/2 with its tip one bin wide reads at most d/2 shallower."""
    d = 1.0
    x = lattice(ny=10, d=d)
    dig = (x[0] > -5.0) & (x[0] < 5.0) & (x[1] > -3.0)
    pits = ((np.abs(x[0] - 0.5) < 1e-9) | (np.abs(x[0] - 2.5) < 1e-9)) & (x[1] > -4.0)
    x = x[:, ~(dig | pits)]
    body = np.ones(x.shape[1], bool)
    xc, ys = analysis.crater_profile(x, body, d, -30.0, 30.0, smooth=1.2 * d)
    assert analysis.crater_measures(xc, ys, d, pair=False)["crater_depth"] == pytest.approx(4.0)
    m = analysis.crater_measures(xc, ys, d)
    assert m["crater_depth"] == pytest.approx(3.0)
    assert m["crater_length"] == pytest.approx(10.0)  # length and area are the profile's
    xc = np.arange(-10.0, 10.0) + 0.5
    v = -np.maximum(0.0, 4.0 - 0.5 * np.abs(xc))  # tip at 3.75 deep in the two middle bins
    assert analysis.crater_measures(xc, v, d)["crater_depth"] == pytest.approx(3.75)
    v[10] = -4.25  # a tip one bin wide
    deep = analysis.crater_measures(xc, v, d)["crater_depth"]
    assert deep == pytest.approx(3.75) and 4.25 - deep <= 0.5 * d


def test_the_robust_profile_keeps_a_crater_wider_than_its_window():
    """A crater 6 bins wide and 4 deep with a 1-node spike standing up in it and one
    node sticking up beside it: the median keeps the depth, the length, drops the spikes."""
    d = 1.0
    x = lattice(d=d)
    dig = (x[0] > -3.0) & (x[0] < 3.0) & (x[1] > -4.0)
    x = x[:, ~dig]
    x = np.hstack([x, [[0.5], [-0.5]], [[10.5], [2.5]]])  # a node in the crater, a node 3 above the surface
    body = np.ones(x.shape[1], bool)
    xc, ys = analysis.crater_profile(x, body, d, -30.0, 30.0, smooth=1.2 * d)
    m = analysis.crater_measures(xc, ys, d)
    assert m["crater_depth"] == pytest.approx(4.0)
    assert m["crater_length"] == pytest.approx(6.0)
    assert m["lip_height"] == 0.0
    raw = analysis.crater_measures(*analysis.crater_profile(x, body, d, -30.0, 30.0), d)
    assert raw["lip_height"] == pytest.approx(3.0)


def test_the_floor_profile_sees_under_an_overhang_but_not_into_a_closed_void():
    """A crater 8 bins wide and 4 deep whose right half is roofed by a lip (2 rows at the
    surface, open on the left): the top profile reads the roof over those bins, the floor
    profile the crater's bottom. A closed void of 4 x 4 nodes inside the block is not floor.
    With nothing overhanging the two profiles are the same."""
    d = 1.0
    x = lattice(ny=14, d=d)
    plain = np.ones(x.shape[1], bool)
    np.testing.assert_array_equal(analysis.floor_profile(x, plain, d, -30.0, 30.0)[1],
                                  analysis.crater_profile(x, plain, d, -30.0, 30.0)[1])
    dig = (x[0] > -4.0) & (x[0] < 4.0) & (x[1] > -4.0)
    roof = dig & (x[0] > 0.0) & (x[1] > -2.0)  # kept: a lip over the right half
    void = (np.abs(x[0] - 15.0) < 1.6) & (np.abs(x[1] + 10.0) < 1.6)
    x = x[:, ~(dig & ~roof) & ~void]
    body = np.ones(x.shape[1], bool)
    xc, top = analysis.crater_profile(x, body, d, -30.0, 30.0)
    xc, fl = analysis.floor_profile(x, body, d, -30.0, 30.0)
    right = (xc > 0.0) & (xc < 4.0)
    np.testing.assert_allclose(top[right], 0.0)
    np.testing.assert_allclose(fl[right], -4.0)
    np.testing.assert_allclose(fl[~right], top[~right])
    m = analysis.crater_measures(*analysis.floor_profile(x, body, d, -30.0, 30.0, smooth=1.2 * d), d)
    assert m["crater_depth"] == pytest.approx(4.0)


def test_the_floor_profile_s_probe_does_not_enter_a_crevice_one_node_high():
    """A crater 8 bins wide and 3 deep whose right half is roofed by one row at the surface
    with one row missing below it: the crevice under the roof is one node high (centres 2 d
    apart across it), node-scale noise, and the probe (a disc of d/2 radius) does not enter
    it: the floor there is the roof's top. With probe = 0 every connected pixel of air counts
    and the floor is the crevice's bottom. Roofed by the same row over a void two nodes
    high, the probe goes in."""
    d = 1.0
    x = lattice(ny=14, d=d)
    dig = (x[0] > -4.0) & (x[0] < 4.0) & (x[1] > -3.0)
    right = dig & (x[0] > 0.0)
    for gap, seen in ((1, False), (2, True)):
        roof = right & (x[1] > -1.0)
        under = right & (x[1] < -1.0) & (x[1] > -1.0 - gap)
        x1 = x[:, ~(dig & ~roof) | (right & ~under & ~roof)]
        body = np.ones(x1.shape[1], bool)
        xc, top = analysis.crater_profile(x1, body, d, -30.0, 30.0)
        _, fl = analysis.floor_profile(x1, body, d, -30.0, 30.0)
        _, fl0 = analysis.floor_profile(x1, body, d, -30.0, 30.0, probe=0.0)
        r = (xc > 0.0) & (xc < 4.0)
        np.testing.assert_allclose(top[r], 0.0)
        np.testing.assert_allclose(fl0[r], -1.0 - gap)       # the crevice's bottom: the row below it
        np.testing.assert_allclose(fl[r], -1.0 - gap if seen else 0.0)
        np.testing.assert_allclose(fl[~r], top[~r])
        assert np.all(fl <= top) and np.all(fl0 <= fl)


def test_the_floor_profile_of_a_graded_block_does_not_leak_through_its_coarse_cells():
    """A block with a fine zone (d = 1, |x| < 10, 4 rows) in coarse cells of 2 d, a crater 2
    deep in the fine zone and a slot 2 wide and 6 deep in the coarse cells at x = 15 (deeper
    than the fine zone). With nothing overhanging, the floor is the top profile everywhere,
    the slot included: the slot's air reaches no further than its own walls (read with the
    coarse cells as their top rows only, it ran under the fine zone and read the crater's
    floor 4 deeper)."""
    d = 1.0
    fx, fy = np.meshgrid(np.arange(-9.5, 10.0, d), np.arange(-0.5, -4.0, -d))
    cx, cy = np.meshgrid(np.arange(-29.0, 30.0, 2 * d), np.arange(-1.0, -12.5, -2 * d))
    fx, fy, cx, cy = fx.ravel(), fy.ravel(), cx.ravel(), cy.ravel()
    keep_c = ~((np.abs(cx) < 10.0) & (cy > -4.0)) & ~((cx == 15.0) & (cy > -6.5))
    keep_f = ~((np.abs(fx) < 3.0) & (fy > -2.0))  # the crater, 2 deep
    x = np.vstack([np.concatenate([fx[keep_f], cx[keep_c]]), np.concatenate([fy[keep_f], cy[keep_c]])])
    sp = np.concatenate([np.full(keep_f.sum(), d), np.full(keep_c.sum(), 2 * d)])
    body = np.ones(x.shape[1], bool)
    xc, top = analysis.crater_profile(x, body, d, -30.0, 30.0, spacing=sp)
    xc, fl = analysis.floor_profile(x, body, d, -30.0, 30.0, spacing=sp)
    crater = np.abs(xc) < 3.0
    np.testing.assert_allclose(top[crater], -2.0)
    np.testing.assert_allclose(top[(xc > 14.0) & (xc < 16.0)], -6.0)  # the slot's bottom
    np.testing.assert_allclose(fl, top)


def test_running_median_skips_gaps_and_edges():
    y = np.array([np.nan, 1.0, 5.0, 1.0, np.nan, np.nan, np.nan, 2.0])
    m = analysis.running_median(y, 1)
    np.testing.assert_allclose(m[:4], [1.0, 3.0, 1.0, 3.0])
    assert np.isnan(m[5]) and m[6] == 2.0 and m[7] == 2.0


# ---------------------------------------------------------------- the command
TINY = ["study", "--set", "target.length_mm=1.0", "--set", "target.depth_mm=0.6", "--set", "impact.x_mm=-0.2",
        "--set", "target.grading=uniform"]


def test_converge_runs_the_levels_writes_the_report_and_keeps_finished_levels(tmp_path, capsys):
    out = tmp_path / "conv"
    assert converge.main(TINY + ["--set", "target.spacing_mm=0.08", "--levels", "3", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    rep = json.loads((out / "convergence.json").read_text())
    assert [lv["spacing_mm"] for lv in rep["levels"]] == pytest.approx([0.08, 0.04, 0.02])
    for lv in rep["levels"]:
        for k in ("spacing_mm", "n_particles", "n_steps", "wall_time_s", "crater_depth", "crater_length",
                  "crater_area", "rebound_speed", "rebound_angle_deg", "rebound_omega", "energy_loss",
                  "removed_mass", "penetration", "crater_depth_stylus"):
            assert lv[k] is not None, k
        assert lv["crater_depth"] >= lv["crater_depth_stylus"] - 1e-12  # the floor is never above the top
        # the summary's stylus depth is the one read again from the run's last frame
        assert lv["crater_depth_stylus"] == pytest.approx(converge.crater_of_folder(lv["folder"], 1)["crater_depth"],
                                                          rel=1e-12, abs=1e-15)
        assert lv["footprints_outside_fine_zone"] is None  # a uniform target has no fine zone
        assert (tmp_path / "conv" / "cases").is_dir() and os.path.isfile(os.path.join(lv["folder"], "results.h5"))
        summ = json.loads(open(os.path.join(lv["folder"], "summary.json")).read())
        assert summ["rebound_speed"] == lv["rebound_speed"]
    n = [lv["n_particles"] for lv in rep["levels"]]
    assert n[1] > 3 * n[0] and n[2] > 3 * n[1]
    for k, tol in converge.TOLERANCES.items():
        q = rep["quantities"][k]
        assert q["tolerance"] == tol
        vals = [lv[k] for lv in rep["levels"]]
        assert q["change"] == pytest.approx(converge.relative_change(vals[2], vals[1]))
        assert q["converged"] == (q["change"] < tol)
        assert k in text  # one printed line per quantity
    assert (out / "convergence.png").stat().st_size > 10000
    # again, with one more level: the three finished ones are kept
    stamps = [os.stat(os.path.join(lv["folder"], "summary.json")).st_mtime_ns for lv in rep["levels"]]
    assert converge.main(TINY + ["--spacings", "0.08,0.04,0.02,0.1", "--out", str(out), "--quiet",
                                 "--tol", "crater_depth=0.5", "--no-figure"]) == 0
    rep2 = json.loads((out / "convergence.json").read_text())
    assert [lv["spacing_mm"] for lv in rep2["levels"]] == pytest.approx([0.1, 0.08, 0.04, 0.02])
    assert rep2["quantities"]["crater_depth"]["tolerance"] == 0.5
    assert [os.stat(os.path.join(lv["folder"], "summary.json")).st_mtime_ns for lv in rep2["levels"][1:]] == stamps


@pytest.mark.parametrize("extra, msg", [
    (["--levels", "1"], "--levels 1"),
    (["--spacings", "0.05"], "at least two"),
    (["--spacings", "0.05,0.1", "--set", "target.spacing_mm=0.05"], "ignored"),
    (["--tol", "speed=0.1"], "unknown quantity"),
    (["--tol", "energy_loss=-1"], "fraction"),
    (["--jobs", "0"], "--jobs"),
    (["--perturb", "-1"], "--perturb"),
    (["--set", "target.nope=1"], "nope"),
    (["--set", "ensemble.x_spacings=1"], "ensemble.x_spacings = 1.0 is read only where realisations are drawn"),
])
def test_converge_errors(tmp_path, capsys, extra, msg):
    assert converge.main(TINY + extra + ["--out", str(tmp_path / "c")]) == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "c" / "convergence.json").exists()


def test_every_level_of_a_graded_case_refines_the_zone_of_the_case_itself():
    from erosion import case as casemod
    from erosion.impact.driver import setup

    base = casemod.load("study")
    for k, v in {"target.spacing_mm": 0.01, "target.length_mm": 0.8, "target.depth_mm": 0.2,
                 "impact.x_mm": -0.2}.items():
        base = casemod.apply_set(base, k, v)
    cases = converge.level_cases(base, [0.01, 0.005])
    zone = converge.pin_fine_zone(cases, base, setup)
    assert set(zone) == set(converge.FINE_KEYS)
    alone = setup(base)
    pinned = [setup(sc.case) for sc in cases]
    # the level at the case's own spacing is the case as it runs alone, to the bit
    assert np.array_equal(pinned[0].state.x, alone.state.x) and np.array_equal(pinned[0].state.h, alone.state.h)
    for s in pinned:  # and every level's fine nodes fill that same zone
        fine = s.spacing == s.d
        x, y = s.state.x[0][fine], s.state.x[1][fine]
        assert x.min() - s.d / 2 == pytest.approx(zone["target.fine_from_mm"] * 1e-3, abs=1e-12)
        assert x.max() + s.d / 2 == pytest.approx(zone["target.fine_to_mm"] * 1e-3, abs=1e-12)
        assert -(y.min() - s.d / 2) == pytest.approx(zone["target.fine_depth_mm"] * 1e-3, abs=1e-12)
    # derived per level, the finer zone would be smaller: its margin is 12 fine spacings
    own = setup(casemod.apply_set(base, "target.spacing_mm", 0.005))
    f = own.spacing == own.d
    assert own.state.x[0][f].max() + own.d / 2 < zone["target.fine_to_mm"] * 1e-3 - 1e-9
    uniform = casemod.apply_set(casemod.load("default"), "target.grading", "uniform")
    assert converge.pin_fine_zone(converge.level_cases(uniform, [0.2, 0.1]), uniform, setup) is None  # a uniform target


def test_perturbed_copies_change_only_the_speed_by_k_times_1e_12():
    from erosion import case as casemod

    base = casemod.load("study")
    cases = converge.level_cases(base, [0.005, 0.0025])
    copies = converge.perturbed_cases(cases, 2)
    assert [c.label for c in copies] == [cases[0].label + "_p1", cases[0].label + "_p2",
                                         cases[1].label + "_p1", cases[1].label + "_p2"]
    assert len({c.digest for c in cases + copies}) == 6  # each its own run folder and digest
    for c, (lv, k) in zip(copies, [(0, 1), (0, 2), (1, 1), (1, 2)]):
        ref = cases[lv].case
        assert c.case["impact"]["speed"] == ref["impact"]["speed"] * (1 + k * 1e-12) != ref["impact"]["speed"]
        c2 = json.loads(json.dumps(c.case))
        c2["impact"]["speed"], c2["name"] = ref["impact"]["speed"], ref["name"]
        assert c2 == ref


def test_the_spread_is_the_range_over_the_copies_and_is_reported_beside_the_change():
    q = {k: 1.0 for k, _, _ in converge.QUANTITIES}
    base = dict(q, crater_depth=10.0, rebound_omega=-2.0)
    copies = [dict(q, crater_depth=10.4, rebound_omega=-2.2), dict(q, crater_depth=9.9, rebound_omega=-2.0)]
    sp = converge.spread(base, copies)
    assert sp["crater_depth"] == pytest.approx(0.05) and sp["rebound_omega"] == pytest.approx(0.1)
    assert sp["energy_loss"] == 0.0
    lv = lambda d, depth, s: dict(q, spacing_mm=d, crater_depth=depth, rebound_omega=-2.0, spread=s)
    rep = converge.report([lv(0.005, 10.0, dict(sp, crater_depth=0.01)), lv(0.0025, 10.3, sp)],
                          converge.TOLERANCES)
    cd = rep["quantities"]["crater_depth"]
    assert cd["spread"] == pytest.approx(0.05)  # the larger of the two finest levels'
    assert cd["within_spread"] is True and cd["converged"] is True  # 2.9 % < 5 % spread; tolerance unchanged
    assert "round-off spread 5.0 %; of the means 2.9 %: change within it" in converge.format_line("crater_depth", cd)
    # the change of the level means over the run and its copies
    lv2 = lambda d, vals: dict(lv(d, vals[0], sp), perturbed=[dict(q, crater_depth=v) for v in vals[1:]])
    rep = converge.report([lv2(0.005, [10.0, 11.0, 12.0]), lv2(0.0025, [10.0, 10.0, 10.0])], converge.TOLERANCES)
    assert rep["quantities"]["crater_depth"]["change"] == 0.0
    cd = rep["quantities"]["crater_depth"]
    assert cd["mean_change"] == pytest.approx(0.1)  # 11 against 10
    # standard error: sqrt(1^2/3 + 0/3) / 10 (sample deviation 1 of 10, 11, 12)
    assert cd["mean_change_error"] == pytest.approx(math.sqrt(1.0 / 3.0) / 10.0)
    assert cd["runs_per_level"] == 3 and cd["mean_converged"] is False  # 10 % > 5 %
    assert "of the means 10.0 % +- 5.8 %" in converge.format_line("crater_depth", cd)
    rep = converge.report([lv2(0.005, [10.0, 10.4, 10.2]), lv2(0.0025, [10.0, 10.1, 9.9])], converge.TOLERANCES)
    assert rep["quantities"]["crater_depth"]["mean_converged"] is True  # 10.2 against 10.0: 2 %
    rep = converge.report([lv(0.005, 10.0, sp), lv(0.0025, 13.0, sp)], converge.TOLERANCES)
    cd = rep["quantities"]["crater_depth"]
    assert cd["within_spread"] is False and cd["converged"] is False
    assert "spread" not in converge.report([dict(lv(0.005, 10.0, sp)), dict(q, spacing_mm=0.0025)],
                                           converge.TOLERANCES)["quantities"]["crater_depth"]


def test_difference_of_two_means_is_welch_s_interval():
    from scipy import stats as sst

    from erosion.study import stats

    a, b = [1.0, 2.0, 3.0, 4.0], [2.0, 2.5, 3.5]
    d = stats.difference_ci(a, b)
    va, vb = np.var(a, ddof=1) / 4, np.var(b, ddof=1) / 3
    dof = (va + vb) ** 2 / (va ** 2 / 3 + vb ** 2 / 2)
    half = sst.t.ppf(0.975, dof) * math.sqrt(va + vb)
    assert d["diff"] == pytest.approx(2.5 - 8.0 / 3.0) and d["dof"] == pytest.approx(dof)
    assert (d["ci_low"], d["ci_high"]) == pytest.approx((d["diff"] - half, d["diff"] + half))
    assert d["agree"] is True
    far = stats.difference_ci([10.0, 10.1, 9.9], [1.0, 1.1, 0.9])
    assert far["agree"] is False and far["ci_low"] > 0
    assert stats.difference_ci([1.0], [1.0, 2.0])["agree"] is None  # one run: no interval
    assert stats.difference_ci([1.0, 1.0], [1.0, 1.0])["agree"] is True  # no spread, no difference


def test_converge_with_realisations_compares_the_levels_means(tmp_path, capsys):
    from erosion import case as casemod

    out = tmp_path / "conv"
    args = TINY + ["--spacings", "0.08,0.04", "--realisations", "3", "--seed", "4", "--out", str(out), "--quiet",
                   "--no-figure"]
    assert converge.main(args) == 0
    text = capsys.readouterr().out
    rep = json.loads((out / "convergence.json").read_text())
    assert [lv["spacing_mm"] for lv in rep["levels"]] == pytest.approx([0.08, 0.04])
    for lv in rep["levels"]:
        runs = lv["realisations"]
        assert len(runs) == 3 and lv["ensemble"]["n"] == 3
        vals = [r["rebound_speed"] for r in runs]
        assert lv["rebound_speed"] == pytest.approx(np.mean(vals))  # the level's value is its mean
        assert lv["ensemble"]["rebound_speed_ci_low"] < lv["rebound_speed"] < lv["ensemble"]["rebound_speed_ci_high"]
        assert len(set(vals)) == 3  # each realisation its own impact
    for k in ("rebound_speed", "energy_loss", "crater_depth"):
        q = rep["quantities"][k]
        runs = [[r[k] for r in lv["realisations"]] for lv in rep["levels"]]
        from erosion.study import stats

        ref = stats.difference_ci(runs[1], runs[0])
        assert q["difference"]["diff"] == pytest.approx(ref["diff"]) and q["means_agree"] == ref["agree"]
        assert q["runs_per_level"] == 3 and len(q["ci"]) == 2
        assert k in text and ("means agree" in text or "means DIFFER" in text)
    assert "P(backward) by level" in text
    # realisation k draws the same numbers at every level: the same orientation and speed,
    # the impact point moved by the same fraction of each level's spacing
    base = casemod.load("study")
    from erosion.sets import parse_sets

    for k, v in parse_sets([a for a in TINY if "=" in a]).items():
        base = casemod.apply_set(base, k, v)
    cases = converge.realised_cases(converge.level_cases(base, [0.08, 0.04]), 3, 4)
    assert [c.label for c in cases][:3] == ["d0p08mm_r000", "d0p08mm_r001", "d0p08mm_r002"]
    for k in range(3):
        coarse, fine = cases[k].case["impact"], cases[3 + k].case["impact"]
        assert coarse["orientation_deg"] == fine["orientation_deg"] != base["impact"]["orientation_deg"]
        assert coarse["speed"] == fine["speed"]
        assert (coarse["x_mm"] - base["impact"]["x_mm"]) / 0.08 == pytest.approx(
            (fine["x_mm"] - base["impact"]["x_mm"]) / 0.04, rel=1e-9)
    # the ensemble's amplitudes are read here; --perturb with realisations is refused
    assert converge.main(args[:-4] + ["--realisations", "2", "--perturb", "1", "--out", str(tmp_path / "c")]) == 2
    assert "give one of the two" in capsys.readouterr().err
