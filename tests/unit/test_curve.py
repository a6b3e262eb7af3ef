"""Ensembles and the erosion curve: the statistics, the realisations of a sweep, and
python -m erosion.curve with both models."""

import csv
import json
import math

import numpy as np
import pytest

from erosion import case
from erosion.study import curve, ensemble, stats, sweep


# ---------------------------------------------------------------- statistics
def test_the_mean_interval_is_students_t():
    s = stats.mean_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    # t(0.975, 4) = 2.7764451051977987; s = sqrt(2.5)
    half = 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5)
    assert s["n"] == 5 and s["mean"] == 3.0 and s["sd"] == pytest.approx(math.sqrt(2.5), rel=1e-15)
    assert s["ci_low"] == pytest.approx(3.0 - half, rel=1e-12) and s["ci_high"] == pytest.approx(3.0 + half, rel=1e-12)
    one = stats.mean_ci([2.0, float("nan")])
    assert one["n"] == 1 and one["mean"] == 2.0 and math.isnan(one["ci_low"])


@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (10, 10), (1, 1), (37, 200)])
def test_the_probability_interval_is_wilsons(k, n):
    z = 1.959963984540054
    centre = (k + z * z / 2) / (n + z * z)
    half = z * math.sqrt(k * (n - k) / n + z * z / 4) / (n + z * z)
    w = stats.wilson(k, n)
    assert w["p"] == k / n
    assert w["ci_low"] == pytest.approx(max(centre - half, 0.0), abs=1e-12)
    assert w["ci_high"] == pytest.approx(min(centre + half, 1.0), abs=1e-12)
    assert 0.0 <= w["ci_low"] <= w["p"] <= w["ci_high"] <= 1.0


def test_the_bootstrap_of_a_curve_finds_a_clear_maximum_and_its_ratio():
    rng = np.random.default_rng(3)
    angles = [15.0, 30.0, 60.0, 90.0]
    means = [2.0, 3.0, 2.0, 1.0]
    samples = [m + 0.05 * rng.standard_normal(50) for m in means]
    top = stats.bootstrap_curve(angles, samples, stats.angle_of_maximum, 500, seed=1)
    assert top["value"] == 30.0 and top["ci_low"] == 30.0 and top["ci_high"] == 30.0
    r = stats.bootstrap_curve(angles, samples, stats.ratio_to_maximum(90.0), 500, seed=1)
    assert r["ci_low"] < r["value"] < r["ci_high"]
    # the ratio's standard error is (1/3) sqrt((0.05/sqrt(50))^2 + (0.05/(3 sqrt(50)))^2) = 2.5e-3
    # (measured: 0.3371, interval width 0.0092 against 2 x 1.96 x 2.5e-3 = 0.0097): 3 standard errors
    assert r["value"] == pytest.approx(1 / 3, abs=7.5e-3) and r["ci_high"] - r["ci_low"] < 0.015
    # two angles equal within their noise: the interval spans both
    tie = stats.bootstrap_curve([20.0, 40.0], [1 + 0.3 * rng.standard_normal(20), 1 + 0.3 * rng.standard_normal(20)],
                                stats.angle_of_maximum, 500, seed=1)
    assert (tie["ci_low"], tie["ci_high"]) == (20.0, 40.0)


# ---------------------------------------------------------------- realisations
def test_realisations_are_perturbed_within_their_amplitudes_and_seeded():
    base = case.apply_set(case.load("study"), "target.spacing_mm", 0.05)
    vary = {"particle": ["B"], "impact.orientation_deg": [0, 30]}
    cases = sweep.build_cases(base, vary, realisations=5, seed=7)
    assert len(cases) == 10 and len({sc.label for sc in cases}) == 10 and len({sc.digest for sc in cases}) == 10
    assert [sc.realisation for sc in cases] == [0, 1, 2, 3, 4] * 2 and [sc.case_id for sc in cases[4:6]] == [0, 1]
    for sc in cases:
        im, nom = sc.case["impact"], sc.nominal
        assert abs(im["orientation_deg"] - nom["orientation_deg"]) <= 0.5
        assert abs(im["x_mm"] - base["impact"]["x_mm"]) <= 0.5 * 0.05
        assert abs(im["speed"] / nom["speed"] - 1) <= 1e-4
    again = sweep.build_cases(base, vary, realisations=5, seed=7)
    assert [sc.case for sc in again] == [sc.case for sc in cases]
    other = sweep.build_cases(base, vary, realisations=5, seed=8)
    assert all(a.case["impact"]["speed"] != b.case["impact"]["speed"] for a, b in zip(other, cases))
    # a case's realisations do not depend on the other cases of the study
    alone = sweep.build_cases(base, {"particle": ["B"], "impact.orientation_deg": [30]}, realisations=5, seed=7)
    assert [sc.case["impact"] for sc in alone] == [sc.case["impact"] for sc in cases[5:]]


def test_ensemble_keys_are_refused_where_no_realisations_are_drawn():
    base = case.apply_set(case.load("study"), "ensemble.speed_relative", 1e-3)
    with pytest.raises(case.CaseError, match="ensemble.speed_relative = 0.001 is read only where realisations"):
        sweep.build_cases(base, {"impact.orientation_deg": [0]})
    with pytest.raises(case.CaseError, match="ensemble.x_spacings"):
        case.apply_set(case.load("study"), "ensemble.x_spacings", 11.0)
    from erosion import run as runmod

    assert runmod.main(["study", "--set", "ensemble.orientation_deg=1", "--dry-run"]) == 2


def _physics(path):
    """A study table's rows without what depends on the machine (wall time, threads)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: v for k, v in r.items() if k not in ("wall_time_s", "threads", "wall_time_s_mean")} for r in rows]


def test_a_sweeps_realisations_give_an_ensemble_table_the_same_for_the_same_seed(tmp_path):
    """Three realisations of one coarse case: the ensemble table's statistics; the same seed
    gives the same tables bit for bit on 1 and 2 threads and on resume."""
    from erosion import core

    kw = dict(case="study", vary={"particle": ["B"], "impact.orientation_deg": [30]},
              sets={"target.spacing_mm": 0.04}, figures=False, progress=False, realisations=3, seed=5)
    st = sweep.sweep(out=tmp_path / "a", **kw)
    assert len(st.rows) == 3 and {r["realisation"] for r in st.rows} == {0, 1, 2}
    ens = st.ensemble
    assert ens is not None and len(ens) == 1 and ens["n"][0] == 3
    e = [r["erosion_ratio"] for r in st.rows]
    assert ens["erosion_ratio_mean"][0] == pytest.approx(np.mean(e), rel=1e-12)
    assert ens["erosion_ratio_ci_low"][0] <= ens["erosion_ratio_mean"][0] <= ens["erosion_ratio_ci_high"][0]
    assert ens["orientation_deg"][0] == 30.0
    assert ens["p_backward"][0] == np.mean([r["rebound_omega"] > 0 for r in st.rows])
    old = core.threads()
    try:
        sweep.sweep(out=tmp_path / "b", threads=2, **kw)
    finally:
        core.set_threads(old)
    for name in ("sweep.csv", "ensemble.csv"):
        assert _physics(tmp_path / "a" / name) == _physics(tmp_path / "b" / name)
    (tmp_path / "a" / "ensemble.csv").unlink()
    again = sweep.sweep(out=tmp_path / "a", **kw)  # every realisation kept, the table written again
    assert _physics(tmp_path / "a" / "ensemble.csv") == _physics(tmp_path / "b" / "ensemble.csv")
    assert len(again.rows) == 3


# ---------------------------------------------------------------- the curve
REQUIRED = ("particle", "model", "angle_deg", "n", "erosion_ratio_mean", "erosion_ratio_ci_low",
            "erosion_ratio_ci_high")


def _read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_rigid_plastic_curve_command(tmp_path, capsys):
    out = tmp_path / "c"
    assert curve.main(["--model", "rigid-plastic", "--particle", "B", "--angles", "20,45,90",
                       "--orientations", "200", "--out", str(out), "--quiet"]) == 0
    rows = _read(out / "curve.csv")
    assert [float(r["angle_deg"]) for r in rows] == [20.0, 45.0, 90.0]
    for r in rows:
        assert set(REQUIRED) <= set(r) and r["particle"] == "B" and r["model"] == "rigid-plastic"
        lo, m, hi = (float(r[k]) for k in ("erosion_ratio_ci_low", "erosion_ratio_mean", "erosion_ratio_ci_high"))
        assert all(map(math.isfinite, (lo, m, hi))) and lo <= m <= hi and int(r["n"]) == 200
        assert 0.0 <= float(r["p_cutting-I_ci_low"]) <= float(r["p_cutting-I"]) <= float(r["p_cutting-I_ci_high"])
    runs = _read(out / "rigid_plastic_runs.csv")
    assert len(runs) == 600
    # the stratified sample: run k of 200 in the k-th 1.8 deg bin of the turn
    for r in runs[:200]:
        k = int(r["realisation"])
        assert -180 + 1.8 * k <= float(r["orientation_deg"]) < -180 + 1.8 * (k + 1)
    # the rigid-plastic crater's plastic work P A is at most the particle's energy: E <= rho_t V^2 / (2 P),
    # within the model's energy balance (docs/rigid-plastic.md: 3.2e-4; here at most 1.7e-4 over it)
    bound = [8960.0 * float(r["speed"]) ** 2 / (2 * float(r["flow_pressure"])) for r in runs]
    ratio = np.array([float(r["erosion_ratio"]) for r in runs]) / bound
    assert ratio.max() <= 1 + 3.2e-4 and ratio.max() > 0.99  # at 90 deg nearly all of it
    summ = json.loads((out / "curve.json").read_text())
    d = summ["derived"][0]
    assert d["measure"] == "erosion_ratio" and d["angle_of_maximum_deg"]["value"] in (20.0, 45.0, 90.0)
    assert d["e90_over_emax"]["ci_low"] <= d["e90_over_emax"]["value"] <= d["e90_over_emax"]["ci_high"]
    assert (out / "curve.png").stat().st_size > 10_000
    # the same seed, the same curve
    assert curve.main(["--model", "rigid-plastic", "--particle", "B", "--angles", "20,45,90", "--orientations", "200",
                       "--out", str(tmp_path / "d"), "--quiet", "--no-figures"]) == 0
    assert _physics(out / "curve.csv") == _physics(tmp_path / "d" / "curve.csv")


@pytest.mark.parametrize("args,msg", [
    (["--angles", "0,30"], "--angles: 0.0 is not an impact angle; each must be in (0, 90]"),
    (["--angles", "30,95"], "--angles: 95.0 is not an impact angle"),
    (["--angles", "30,x"], "--angles: 'x' is not a number"),
    (["--angles", "30,30"], "repeats an angle"),
    (["--orientations", "0"], "--orientations 0: must be a whole number >= 1"),
    (["--particle", "Z"], "--particle Z, angle 30.0: particle.shape = 'Z'"),
    (["--model", "fem"], "--model 'fem': allowed values are sph, rigid-plastic, both"),
    (["--set", "target.spacing_mm=-1"], "target.spacing_mm = -1"),
])
def test_bad_curve_arguments_are_refused_by_name(tmp_path, capsys, args, msg):
    base = ["--model", "rigid-plastic", "--angles", "30", "--orientations", "2", "--out", str(tmp_path / "c")]
    assert curve.main(base + args) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


def test_the_sph_curve_runs_resumes_and_has_both_measures_with_damage(tmp_path):
    """Two angles, two orientations, coarse, with Johnson-Cook failure: the displaced and the
    removed measure; a second call keeps every run."""
    kw = dict(particles=["B"], angles=[30, 90], orientations=2, model="sph", figures=False, progress=False,
              sets={"target.spacing_mm": 0.04, "target.damage": "johnson-cook"})
    c = curve.curve(out=tmp_path / "c", **kw)
    assert [(r["angle_deg"], r["n"]) for r in c.rows] == [(30.0, 2), (90.0, 2)]
    for r in c.rows:
        assert r["erosion_ratio_ci_low"] <= r["erosion_ratio_mean"] <= r["erosion_ratio_ci_high"]
        assert math.isfinite(r["erosion_ratio_removed_mean"]) and r["erosion_ratio_removed_mean"] >= 0
    study = sweep.read_table(tmp_path / "c" / "sweep.csv")
    assert len(study) == 4 and all(r["status"] == "done" for r in study)
    first = _physics(tmp_path / "c" / "curve.csv")
    (tmp_path / "c" / "curve.csv").unlink()
    again = curve.curve(out=tmp_path / "c", **kw)
    assert _physics(tmp_path / "c" / "curve.csv") == first
    assert [r["erosion_ratio_mean"] for r in again.rows] == [r["erosion_ratio_mean"] for r in c.rows]
    assert sum(r["wall_time_s"] for r in sweep.read_table(tmp_path / "c" / "sweep.csv")) == pytest.approx(
        sum(r["wall_time_s"] for r in study))  # kept, not run again


def test_the_erosion_ratio_of_one_run():
    c = case.load("study")
    s = {"particle_mass": 2.0e-8, "crater_area": 1.0e-10, "thickness": 4e-4, "removed_mass": 1e-10}
    e = ensemble.erosion_ratios(s, c)
    assert e["erosion_ratio"] == pytest.approx(8960.0 * 1e-10 * 4e-4 / 2e-8, rel=1e-14)
    assert math.isnan(e["erosion_ratio_removed"])  # no failure model: no removed measure
    e = ensemble.erosion_ratios(s, case.apply_set(c, "target.damage", "johnson-cook"))
    assert e["erosion_ratio_removed"] == pytest.approx(1e-10 / 2e-8, rel=1e-14)


def test_the_documented_curve_session_runs(tmp_path, monkeypatch):
    """docs/curve.md's Python block, as written (rigid-plastic, seconds)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "curve.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    assert blocks
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile("\n".join(blocks), "docs/curve.md", "exec"), ns)
    assert (tmp_path / "runs" / "c-rp" / "curve.csv").is_file()
    assert ns["c"].select("B", "rigid-plastic")[0]["n"] == 200
