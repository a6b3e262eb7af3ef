"""The public Python API (docs/api.md): the documented session runs as written."""

import re
from pathlib import Path

import pytest

import erosion
from erosion.case import CaseError

DOC = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def _blocks(text: str) -> list:
    """The ```python blocks of a markdown page (not those marked ```python skip)."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_documented_session_runs(tmp_path, monkeypatch):
    blocks = _blocks(DOC.read_text())
    assert blocks, "docs/api.md has no runnable session"
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    for code in blocks:
        exec(compile(code, str(DOC), "exec"), ns)
    assert (tmp_path / "runs/coarse/summary.json").is_file()
    assert (tmp_path / "runs/coarse/crater_x5.png").is_file()
    assert len(ns["study"]) == 2


def test_overrides_in_every_spelling_agree():
    a = erosion.load_case("default", target={"spacing_mm": 0.3})
    b = erosion.load_case("default", target__spacing_mm=0.3)
    c = erosion.load_case("default", **{"target.spacing_mm": 0.3})
    assert a == b == c
    assert a["target"]["spacing_mm"] == 0.3
    assert erosion.load_case("default") != a


def test_bad_overrides_name_the_key():
    with pytest.raises(CaseError, match="target.spacing_nm"):
        erosion.load_case("default", target={"spacing_nm": 0.3})
    with pytest.raises(CaseError, match="nonsense"):
        erosion.load_case("nonsense")


def test_open_results_of_a_directory_without_results(tmp_path):
    with pytest.raises(CaseError, match="no results.h5"):
        erosion.open_results(tmp_path)
    with pytest.raises(CaseError, match="no sweep.csv"):
        erosion.open_study(tmp_path)


def test_run_and_sweep_are_callable_modules():
    import erosion.run
    import erosion.sweep

    assert callable(erosion.run) and callable(erosion.sweep)
    assert hasattr(erosion.run, "main") and hasattr(erosion.sweep, "main")  # still the CLI modules
