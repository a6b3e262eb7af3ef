"""The crater measures of a graded target are read over its fine zone (analysis.target_crater)."""

import numpy as np
import pytest

from erosion.analysis import measures as analysis
from erosion.study import converge
from erosion.model import lattice, solid

CFG = solid.SolidConfig.from_material("ofhc-copper")
D = 2.5e-6


def _deformed():
    """A graded block (fine zone x = -0.2 .. 0.05 mm) with a 5 um dent in the fine zone and, outside it,
    a top coarse node (20 um) moved sideways by 0.3 of its cell: the gap this leaves in the coarse cells' tops
    shows the node below, a dip about one coarse cell deep (the study's fault: a touch among the coarse
    cells outside the fine zone)."""
    length, depth = 0.6e-3, 0.2e-3
    st, sp = lattice.graded_block(CFG, length, depth, D, (-0.2e-3, 0.05e-3), 0.04e-3, correct=False)
    x0 = st.x.copy()
    x = st.x.copy()
    dent = (sp == D) & (np.abs(x[0] + 0.1e-3) < 10e-6) & (x[1] > -12e-6)
    x[1][dent] -= 5e-6
    top = x[1] > -sp  # each level's top row
    coarse_top = np.flatnonzero(top & (sp == sp.max()) & (x[0] > 0.1e-3))
    k = coarse_top[np.argmin(x[0][coarse_top])]
    x[0][k] += 0.3 * sp[k]
    x[1][k] -= 0.1 * sp[k]
    body = np.ones(st.n, dtype=bool)
    return x, body, x0, sp, length, sp[k]


def test_crater_is_read_over_the_fine_zone_only():
    x, body, x0, sp, length, cell = _deformed()
    xc, ys, yf, m, zone = analysis.target_crater(x, body, x0, D, length, spacing=sp, smooth=1.2 * D)
    assert zone[0] == pytest.approx(-0.2e-3, abs=1e-12) and zone[1] == pytest.approx(0.05e-3, abs=1e-12)
    assert m["crater_depth"] == pytest.approx(5e-6, rel=1e-9)  # the dent, not the gap among the coarse cells
    assert m["craters"] == 1
    # the whole profile (kept for the figures) does hold the dip outside the zone: what the measure over
    # the whole target read (the old behaviour)
    whole = analysis.crater_measures(xc, ys, D)
    assert whole["crater_depth"] > 0.5 * cell > m["crater_depth"]
    assert whole["craters"] == 2


def test_uniform_target_is_measured_over_its_whole_length():
    d = 10e-6
    st = lattice.target_block(CFG, 0.4e-3, 0.1e-3, d)
    body = ~((np.abs(st.x[0] - 0.15e-3) < 12e-6) & (st.x[1] > -2 * d))  # two columns lose their top two nodes
    xc, ys, yf, m, zone = analysis.target_crater(st.x, body, st.x, d, 0.4e-3, smooth=1.2 * d)
    assert zone is None
    ref = analysis.crater_measures(*analysis.crater_profile(st.x, body, d, -0.2e-3, 0.2e-3, smooth=1.2 * d), d)
    # nothing overhangs: the floor's depth is the stylus's, and the rest is the stylus profile's
    assert m == {**ref, "crater_depth_stylus": ref["crater_depth"]}
    assert m["crater_depth"] == pytest.approx(2 * d)


def test_converge_warns_of_a_level_whose_contact_left_the_fine_zone():
    levels = [{"spacing_mm": 0.01, "footprints_outside_fine_zone": None},
              {"spacing_mm": 0.0025, "footprints_outside_fine_zone": 0},
              {"spacing_mm": 0.00125, "footprints_outside_fine_zone": 3}]
    lines = converge.zone_warnings(levels)
    assert len(lines) == 1 and "1.25 um" in lines[0] and "(3 footprint(s))" in lines[0]
