"""python -m erosion.remeasure: a finished run measured again from its results.h5 gives the
summary of the run itself, and an older summary is brought to this version's definitions."""

import json

import numpy as np
import pytest

from builders import tiny_case
from erosion import remeasure as cli
from erosion.analysis.measures import SUMMARY_VERSION
from erosion.impact import driver


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A graded target with damage on, so that the graded lattice's cells and the damage field
    are read back as well: 2 us of contact of the tiny case."""
    out = tmp_path_factory.mktemp("remeasure") / "run"
    c = tiny_case(**{"target.grading": "graded", "target.damage": "johnson-cook", "numerics.t_end": 3.0e-5,
                     "output.gif": False})
    summ = driver.run_impact(c, out, quiet=True, threads=1)
    return out, json.loads((out / "summary.json").read_text()), summ


def _same(a: dict, b: dict):
    assert set(a) == set(b)
    for k in a:
        if isinstance(a[k], float) and np.isnan(a[k]):
            assert np.isnan(b[k]), k
        else:
            assert a[k] == b[k], k


def test_a_remeasured_run_has_the_summary_of_the_run(finished):
    out, fresh, _ = finished
    assert fresh["crater_depth"] > 0.0 and fresh["summary_version"] == SUMMARY_VERSION
    again = driver.remeasure(out, figures=False)
    assert again["remeasured"] == {"erosion_version": fresh["erosion_version"],
                                   "from_summary_version": SUMMARY_VERSION}
    written = json.loads((out / "summary.json").read_text())
    assert written.pop("remeasured") == again["remeasured"]
    _same(written, fresh)


def test_an_older_summary_is_brought_to_this_version_and_a_current_one_left_alone(finished, capsys):
    out, fresh, _ = finished
    old = dict(fresh, summary_version=SUMMARY_VERSION - 1, crater_depth=1.0, crater_area=2.0)
    (out / "summary.json").write_text(json.dumps(old))
    assert cli.main([str(out), "--no-figures"]) == 0
    assert "-> " in capsys.readouterr().out
    new = json.loads((out / "summary.json").read_text())
    assert new.pop("remeasured")["from_summary_version"] == SUMMARY_VERSION - 1
    _same(new, fresh)
    before = (out / "summary.json").read_bytes()
    assert cli.main([str(out.parent)]) == 2  # neither a run nor a folder with cases/
    assert "not a run, study or convergence folder" in capsys.readouterr().err
    assert cli.main([str(out)]) == 0  # at this version: left alone
    assert "up to date" in capsys.readouterr().out
    assert (out / "summary.json").read_bytes() == before


def test_a_results_file_of_another_case_is_refused(finished, tmp_path, capsys):
    import shutil

    import h5py

    out, fresh, _ = finished
    other = tmp_path / "cases" / "x"
    shutil.copytree(out, other)
    with h5py.File(other / "results.h5", "r+") as f:
        c = json.loads(f.attrs["case_json"])
        c["target"]["length_mm"] = 5.0  # sets up more nodes than the frames hold
        f.attrs["case_json"] = json.dumps(c)
    (other / "summary.json").write_text(json.dumps(dict(fresh, summary_version=1)))
    assert cli.main([str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "its case sets up" in err and str(other) in err
    assert json.loads((other / "summary.json").read_text())["summary_version"] == 1  # untouched
