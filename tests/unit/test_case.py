"""Impact case files: strict validation, defaults, the documented reference."""

from pathlib import Path

import pytest

from erosion import case
from erosion.impact import driver as impact

DOCS = Path(__file__).resolve().parents[2] / "docs" / "case-file.md"


def test_default_case_resolves_with_every_key():
    c = case.load("default")
    assert c["particle"]["shape"] == "rhombus" and c["particle"]["side_mm"] == 5.46
    assert c["impact"]["speed"] == 85.0 and c["impact"]["angle_deg"] == 50.0
    assert c["impact"]["orientation_deg"] == 50.0
    for table, keys in case.SCHEMA.items():
        assert set(c[table]) == set(keys)


@pytest.mark.parametrize("text,msg", [
    ("[particle]\nshape = 'square'\nsidee_mm = 2\n", "unknown key particle.sidee_mm"),
    ("[impact]\nspeed = -3\n", "impact.speed = -3.0: must be > 0"),
    ("[impact]\nspeed = 'fast'\n", "impact.speed = 'fast': must be a number"),
    ("[particle]\nshape = 'blob'\n", "particle.shape = 'blob': allowed values are"),
    ("[target]\nmaterial = 'cheese'\n", "target.material = 'cheese': allowed values are"),
    ("[numerics]\nkernel = 'wendland'\n", "numerics.kernel = 'wendland': allowed values are cubic, gauss, quintic"),
    ("[numerics]\nflow_stress_rate = 'current'\n",
     "numerics.flow_stress_rate = 'current': allowed values are previous, implicit"),
    ("[target]\nstrength = 'perfectly-plastic'\n[numerics]\nflow_stress_rate = 'previous'\n",
     "numerics.flow_stress_rate = 'previous'"),
    ("[nonsense]\na = 1\n", "unknown key or table 'nonsense'"),
    ("[particle]\nshape = 'polygon'\n", "needs particle.vertices_mm or particle.vertices_file"),
    ("[particle]\nshape = 'polygon'\nvertices_mm = [[0, 0], [1, 1], [1, 0], [0, 1]]\n", "intersect"),
    ("this is not toml", "not valid TOML"),
])
def test_bad_case_files_are_refused_with_the_key(tmp_path, text, msg):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(case.CaseError, match=msg):
        c = case.load(p)
        impact.setup(c)


def test_particle_starting_inside_the_target_is_refused():
    c = case.load("default")
    c = case.apply_set(c, "target.spacing_mm", 0.5)
    c["impact"]["gap_mm"] = -0.1
    with pytest.raises(case.CaseError, match="gap_mm"):
        case.resolve(c)


def test_set_overrides_are_validated():
    c = case.load("default")
    c2 = case.apply_set(c, "impact.speed", 100)
    assert c2["impact"]["speed"] == 100.0 and c["impact"]["speed"] == 85.0
    with pytest.raises(case.CaseError, match="unknown key 'impact.sped'"):
        case.apply_set(c, "impact.sped", 1.0)


def test_vertices_file(tmp_path):
    (tmp_path / "v.csv").write_text("# x, y in mm\n0, 0\n0.4, 0.05\n0.3, 0.35\n0.05, 0.3\n")
    (tmp_path / "c.toml").write_text("[particle]\nshape = 'polygon'\nvertices_file = 'v.csv'\n"
                                     "[target]\nspacing_mm = 0.05\nlength_mm = 2.0\ndepth_mm = 0.6\n"
                                     "[impact]\nx_mm = 0.0\n")
    s = impact.setup(case.load(tmp_path / "c.toml"))
    assert s.polygon.n_vertices == 4
    assert s.body.points.shape[0] == 2


def test_case_file_reference_is_current():
    assert DOCS.read_text() == case.page()


def test_the_documented_example_case_sets_up(tmp_path):
    text = (Path(__file__).resolve().parents[2] / "docs" / "cases.md").read_text()
    start = text.index("```toml\n") + len("```toml\n")
    block = text[start:text.index("```", start)]
    (tmp_path / "readme.toml").write_text(block)
    s = impact.setup(case.load(tmp_path / "readme.toml"))
    assert s.state.n > 1000 and s.body.points.shape[1] > 10
