"""A graded target through erosion-sph: the deck carries the pair correction (gcor.dat)."""

import subprocess

import numpy as np

from erosion import case as casemod
from erosion.impact import driver as impact
from erosion.model import solid


def _graded_case(steps):
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "impact.orientation_deg": 30.0,
                 "target.length_mm": 1.4, "target.depth_mm": 0.3, "target.spacing_mm": 0.02,
                 "numerics.max_steps": steps, "output.gif": False, "numerics.skip_flight": False,
                 "numerics.skip_return_flight": False}.items():
        c = casemod.apply_set(c, k, v)
    return c


def test_graded_deck_runs_as_python(tmp_path, erosion_sph):
    c = _graded_case(400)
    deck = impact.write_deck(c, tmp_path / "deck")
    assert (tmp_path / "deck" / "gcor.dat").is_file()
    r = subprocess.run([str(erosion_sph), str(deck)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    s = impact.setup(c)
    assert np.any(s.state.gcor)
    py = impact.ImpactRun(s, tmp_path / "py", quiet=True).run()
    a = np.loadtxt(tmp_path / "deck" / "frames.dat", ndmin=2)[-1]
    last = np.loadtxt(tmp_path / "deck" / f"frame_{int(a[0]):06d}.dat", ndmin=2)
    np.testing.assert_allclose(last[:, [solid.FRAME.x, solid.FRAME.y]].T, py.s.state.x, rtol=0, atol=1e-15)
    # a uniform deck written into the same folder leaves no correction behind
    impact.write_deck(casemod.apply_set(c, "target.grading", "uniform"), tmp_path / "deck")
    assert not (tmp_path / "deck" / "gcor.dat").exists()
