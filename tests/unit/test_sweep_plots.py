"""The figures of a parameter study (erosion.plots.study), on a tiny study made on the fly."""

import math
import shutil

import matplotlib.image as mpimg
import pytest

from erosion import case
from erosion.study import sweep
from erosion.plots import study as sweep_plots

FIGURES = sweep_plots.FIGURES


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """2 particles x 2 orientations at 0.05 mm spacing (a few seconds), figures drawn by run_study."""
    out = tmp_path_factory.mktemp("study")
    base = case.load("study")
    cases = sweep.build_cases(base, {"particle": ["A", "B"], "impact.orientation_deg": [0, 90]},
                              {"target.spacing_mm": 0.05})
    table = sweep.run_study(cases, out, workers=1, quiet=True, figures=True)
    assert [r["status"] for r in table] == ["done"] * 4, [r.get("error") for r in table]
    return out, table


def check_figures(folder, min_kb=15):
    for name in FIGURES:
        p = folder / name
        assert p.is_file(), f"{name} not written"
        assert p.stat().st_size > min_kb * 1024, f"{name} is only {p.stat().st_size} bytes"
        img = mpimg.imread(p)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 300
        assert img[..., :3].std() > 0.02, f"{name} looks blank"


def test_run_study_draws_the_six_figures(study):
    out, _ = study
    check_figures(out)


def test_keys_and_groups(study):
    _, table = study
    lay = sweep_plots.Layout(table)
    assert lay.xkey == "orientation_deg"
    assert [lab for lab, _ in lay.groups] == ["particle A (quartz)", "particle B (sic)"]
    assert lay.xvalues == [0.0, 90.0]
    # a speed sweep of one particle: speed on x, one group
    rows = [dict(r, orientation_deg=0.0, particle="particle_A", material="quartz", speed=50.0 + 10 * i)
            for i, r in enumerate(table)]
    lay = sweep_plots.Layout(rows)
    assert lay.xkey == "speed" and len(lay.groups) == 1
    # nothing varies: case_id on x
    rows = [dict(r, orientation_deg=0.0, particle="particle_A", material="quartz") for r in table]
    assert sweep_plots.Layout(rows).xkey == "case_id"


def test_failed_row_and_redraw_from_csv(study, tmp_path):
    out, table = study
    dst = tmp_path / "copy"
    shutil.copytree(out, dst, ignore=shutil.ignore_patterns("*.png"))
    rows = sweep.read_table(dst / "sweep.csv")  # the --figures-only path: NaN come back as ''
    bad = rows[1]
    bad.update(status="failed", error="RuntimeError: boom", mechanism="", energy_loss="", rake_angle_deg="",
               rebound_omega="")
    shutil.rmtree(dst / "cases" / bad["label"])
    rows[2]["energy_loss"] = math.nan
    written = sweep_plots.study_figures(dst, rows)
    assert [p.name for p in written] == list(FIGURES)
    check_figures(dst)


def test_one_case_and_none_done(study, tmp_path):
    out, table = study
    dst = tmp_path / "one"
    (dst / "cases").mkdir(parents=True)
    r = table[0]
    shutil.copytree(out / "cases" / r["label"], dst / "cases" / r["label"])
    assert len(sweep_plots.study_figures(dst, [r])) == len(FIGURES)
    check_figures(dst, min_kb=8)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert sweep_plots.study_figures(empty, [dict(r, status="failed")]) == []


def test_realisations_are_placed_at_their_case_and_drawn_side_by_side(study, tmp_path):
    """Realisations carry perturbed orientations and speeds: the figures place each at its case's
    nominal values (so a perturbed speed does not make a group of its own), and the mechanism map
    draws every realisation of a case in the case's slot."""
    out, table = study
    rows = []
    for r in table:
        for k in range(3):
            rows.append(dict(r, realisation=k, orientation_deg=r["orientation_deg"] + 0.1 * (k + 1),
                             speed=r["speed"] * (1 + 1e-4 * (k - 1)), nominal_orientation_deg=r["orientation_deg"],
                             nominal_speed=r["speed"], nominal_angle_deg=r["angle_deg"],
                             rebound_omega=(-1) ** k * 1e4))
    perturbed = sweep_plots.Layout(rows)
    assert "speed" in perturbed.gkeys  # what went wrong without the nominal values: a group per speed
    placed = [sweep.at_nominal(r) for r in rows]
    assert [p["orientation_deg"] for p in placed] == [r["orientation_deg"] for r in table for _ in range(3)]
    lay = sweep_plots.Layout(placed)
    assert lay.xkey == "orientation_deg" and lay.xvalues == [0.0, 90.0]
    assert [lab for lab, _ in lay.groups] == ["particle A (quartz)", "particle B (sic)"]
    assert all(len(rs) == 6 for _, rs in lay.groups)  # 2 orientations x 3 realisations
    dst = tmp_path / "ens"
    shutil.copytree(out, dst, ignore=shutil.ignore_patterns("*.png"))
    written = sweep_plots.study_figures(dst, [p for p in placed if p["realisation"] == 0], realisations=placed)
    assert [p.name for p in written] == list(FIGURES)
    check_figures(dst)
    assert sweep.at_nominal({"speed": 99.9}) == {"speed": 99.9}  # a row of a study without realisations
    placed[0]["realisation"] = ""  # a blank cell of a table read back: drawn as the first realisation
    (dst / "sweep_mechanisms.png").unlink()
    sweep_plots.mechanisms(dst, sweep_plots.Layout(placed))
    assert (dst / "sweep_mechanisms.png").stat().st_size > 15 * 1024
