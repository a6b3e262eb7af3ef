"""The graded target lattice (erosion.lattice): tiling, masses, h, the case keys."""

import numpy as np
import pytest

from erosion import case as casemod
from erosion import impact, lattice, solid

CFG = solid.SolidConfig.from_material("ofhc-copper")


def _block(d=5e-6, length=1.4e-3, depth=0.3e-3, zone=(-0.6e-3, -0.35e-3), zdepth=0.08e-3, **kw):
    return lattice.graded_block(CFG, length, depth, d, zone, zdepth, **kw)


def test_cells_tile_the_block_exactly():
    d = 5e-6
    st, sp = _block(d)
    lay = lattice.layout(280, 60, (20, 70, 16), 4, 6)
    lmap = lattice.level_map(280, 60, map(tuple, lay.cells))
    assert lmap.min() >= 0  # every fine cell is covered
    area = np.sum((2.0 ** lay.cells[:, 0]) ** 2)
    assert area == 280 * 60  # and none twice
    assert st.mass.sum() == pytest.approx(CFG.rho0 * 1.4e-3 * 0.3e-3, rel=1e-13)
    assert np.allclose(st.mass, CFG.rho0 * sp**2, rtol=0, atol=0)


def test_levels_bands_and_balance():
    d = 5e-6
    nx, ny, band = 280, 60, 6
    lay = lattice.layout(nx, ny, (100, 150, 16), 4, band)
    lmap = lattice.level_map(nx, ny, map(tuple, lay.cells))
    assert set(np.unique(lmap)) == {0, 1, 2, 3}
    assert np.all(lmap[100:150, :16] == 0)  # the fine zone is fine
    # 2:1: fine cells that touch (edges or corners) differ by at most one level
    assert np.abs(np.diff(lmap, axis=0)).max() <= 1
    assert np.abs(np.diff(lmap, axis=1)).max() <= 1
    assert np.abs(lmap[1:, 1:] - lmap[:-1, :-1]).max() <= 1
    # every band under the fine zone is more than `band` of its own spacings thick
    col = lmap[125]
    for lev in (1, 2):
        rows = np.flatnonzero(col == lev)
        assert rows.size > band * 2**lev
    assert d > 0


def test_node_count_grows_with_the_zone_length_not_the_area():
    d = 2.5e-6
    n_short = _block(d, zone=(-0.6e-3, -0.5e-3))[0].n
    n_long = _block(d, zone=(-0.6e-3, -0.4e-3))[0].n
    n_wide_target = _block(d, length=2.8e-3, zone=(-0.6e-3, -0.5e-3))[0].n
    n_uniform = round(1.4e-3 / d) * round(0.3e-3 / d)
    assert n_short < n_uniform / 10
    # doubling the zone's length adds about its fine nodes; doubling the target's adds only coarse ones
    assert n_wide_target - n_short < 0.5 * (n_long - n_short)


def test_h_follows_the_local_spacing():
    st, sp = _block(5e-6)
    r = st.h / (1.2 * sp)
    assert r.min() > 0.6 and r.max() < 1.7
    # away from the jumps h is exactly h_factor d_local
    assert np.mean(r == 1.0) > 0.5
    # neighbours (within the kernel support) differ in h by less than the 2x of the spacing
    from erosion import core

    pairs = core.neighbour_pairs(st.x, st.h, 2.0)
    ratio = st.h[pairs[:, 0]] / st.h[pairs[:, 1]]
    assert np.max(np.maximum(ratio, 1 / ratio)) < 1.8


def test_fixed_layers_follow_the_local_spacing():
    st, sp = _block(5e-6, fixed_layers=3)
    d = 5e-6
    bottom = st.x[1] < -60 * d + 3 * sp
    sides = np.abs(st.x[0]) > 280 * d / 2 - 3 * sp
    assert np.array_equal(st.itype == 0, bottom | sides)
    assert np.all(st.itype[(st.x[1] > -0.2e-3) & (np.abs(st.x[0]) < 0.5e-3)] == 1)  # the top is free


def _study_case(**target):
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "impact.orientation_deg": 30.0,
                 "target.length_mm": 1.4, "target.depth_mm": 0.3, "target.spacing_mm": 0.01,
                 "target.grading": "uniform",  # the study case is graded by default
                 **{f"target.{k}": v for k, v in target.items()}}.items():
        c = casemod.apply_set(c, k, v)
    return c


def test_case_keys_and_errors():
    s = impact.setup(_study_case(grading="graded"))
    assert s.spacing is not None and s.spacing.shape == (s.state.n,)
    fine = s.spacing == s.d
    xv = -0.5e-3
    assert s.state.x[0][fine].min() < xv < s.state.x[0][fine].max()  # the derived zone holds the start point
    assert s.state.x[1].max() == pytest.approx(-0.5 * s.d)
    s2 = impact.setup(_study_case(grading="graded", fine_from_mm=-0.6, fine_to_mm=-0.3, fine_depth_mm=0.05))
    fine = s2.spacing == s2.d
    assert s2.state.x[0][fine].min() == pytest.approx(-0.6e-3 + 0.5 * s2.d)
    # widened to whole cells of the next level (2 d here)
    assert -0.05e-3 - s2.d - 1e-12 <= s2.state.x[1][fine].min() - 0.5 * s2.d <= -0.05e-3 + 1e-12
    u = impact.setup(_study_case())
    assert u.spacing is None and u.node_spacing == u.d
    with pytest.raises(casemod.CaseError, match="target.levels"):
        _study_case(levels=3)  # a graded key on a uniform target
    with pytest.raises(casemod.CaseError, match="target.grading"):
        _study_case(grading="adaptive")
    with pytest.raises(casemod.CaseError, match="from < to"):
        _study_case(grading="graded", fine_from_mm=0.2, fine_to_mm=0.1)
    with pytest.raises(casemod.CaseError, match="outside the target"):
        impact.setup(_study_case(grading="graded", fine_to_mm=4.0, fine_from_mm=3.0))
