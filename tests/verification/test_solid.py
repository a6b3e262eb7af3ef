"""The elastic-plastic target: elastic wave, colliding rings, flat punch (docs/definitions.md)."""

import h5py
import numpy as np
import pytest

from erosion.model import solid
from erosion.solidcases import cases as verification


def test_elastic_wave_speed_stress_and_energy(tmp_path):
    s = verification.elastic_wave(tmp_path, quiet=True)
    print({k: s[k] for k in ("wave_speed_error", "stress_error", "energy_drift_max")})
    # measured: speed -4.64e-5 of c_L, stress 2.58e-4, energy drift 3e-16 (docs/verification.md);
    # each bound about three times that (the energy's: round-off over the run)
    assert abs(s["wave_speed_error"]) < 1.5e-4
    assert abs(s["stress_error"]) < 8e-4
    assert s["energy_drift_max"] < 1e-12
    assert (tmp_path / "elastic_wave.png").stat().st_size > 10000
    with h5py.File(tmp_path / "results.h5") as f:
        assert "history" in f and f["history/dt"].shape[0] == s["n_steps"]
        assert np.all(f["history/dt"][:] > 0)


def test_rings_with_artificial_stress_rebound_whole(tmp_path):
    s = verification.rings(tmp_path, dx=2.0e-3, art_stress=True, quiet=True)
    print({k: s[k] for k in ("momentum_change_max", "energy_change_max", "rebound_speed_left", "gap_final",
                             "fragments")})
    # momentum and energy to round-off: measured 2.9e-17 of the scale and 4.4e-16 (docs/verification.md,
    # the rings' row); the bounds a round-off floor
    assert s["momentum_change_max"] < 1e-12 * s["momentum_scale"]
    assert s["energy_change_max"] < 1e-12
    assert s["separated"] and s["rebound_speed_left"] > 0.2 * s["approach_speed_each"]
    assert s["fragments"] == 2
    assert s["particles_exchanged"] <= 0.01 * s["n_particles"]


def test_rings_without_artificial_stress_break_up(tmp_path):
    """The tensile instability: without the artificial stress the rings fracture."""
    s = verification.rings(tmp_path, dx=2.0e-3, art_stress=False, quiet=True, figures=False)
    print({k: s[k] for k in ("energy_change_max", "rebound_speed_left", "gap_final", "fragments")})
    assert s["momentum_change_max"] < 1e-12 * s["momentum_scale"]  # measured 1.3e-16: a round-off floor
    assert s["fragments"] > 2


def test_flat_punch_plastic_zone_pile_up_and_pressure(tmp_path):
    s = verification.punch(tmp_path, d=0.1e-3, quiet=True)
    print({k: s[k] for k in ("mean_contact_pressure", "prandtl_pressure", "pressure_ratio", "pile_up_height",
                             "plastic_nodes")})
    # measured 1.136 (docs/verification.md, the punch's row: 1.14): 14 % above Prandtl's, the bounds 2.2x that
    assert 0.8 < s["pressure_ratio"] < 1.3
    assert s["pile_up_height"] > 0.0
    assert s["plastic_nodes"] > 50
    for f in ("punch_plastic_strain.png", "punch_von_mises.png", "punch_pressure.png"):
        assert (tmp_path / f).is_file()


def test_fixed_layers_do_not_move_and_free_surface_stays_at_rest():
    cfg = solid.SolidConfig.from_material("ofhc-copper")
    st = verification.target_block(cfg, 2e-3, 1e-3, 0.1e-3)
    x0 = st.x.copy()
    solid.advance(cfg, st, 200)
    # An unloaded block stays put: no spurious motion from the free surface or the layers (measured:
    # none, 0; the bound a round-off floor)
    assert np.abs(st.x - x0).max() < 1e-12 * 0.1e-3
    assert np.all(st.v[:, st.itype == 0] == 0.0)


def test_runaway_particle_is_reported_with_step_and_index():
    cfg = solid.SolidConfig.from_material("ofhc-copper")
    st = verification.target_block(cfg, 2e-3, 1e-3, 0.1e-3)
    k = int(np.flatnonzero(st.itype > 0)[0])
    st.x[:, k] = [0.0, 0.3e-3]  # a detached particle flying up
    st.v[1, k] = 100.0
    from erosion import core

    with pytest.raises(core.CoreError, match=rf"runaway particle {k + 1} left the domain box at step \d+"):
        solid.advance(cfg, st, 400, box=(-2e-3, 2e-3, -2e-3, 0.4e-3))


def test_non_finite_particle_is_reported_with_step_and_index():
    """A NaN in one particle's energy (which nothing else reads with the linear EOS) is found
    at the first step, by its index, also when the particles are split over blocks."""
    from dataclasses import replace

    from erosion import core

    cfg = replace(solid.SolidConfig.from_material("ofhc-copper"), eos=2)
    st = verification.target_block(cfg, 2e-3, 1e-3, 0.1e-3)
    k = int(np.flatnonzero(st.itype > 0)[-1]) - 3  # in the last of the blocks
    st.e[k] = np.nan
    with pytest.raises(core.CoreError, match=rf"non-finite state at step 1, particle {k + 1} "):
        solid.advance(cfg, st, 10)


def test_unknown_material_is_a_clear_error():
    with pytest.raises(KeyError, match="unknown target material 'unobtainium'"):
        solid.SolidConfig.from_material("unobtainium")


def test_xsph_option_keeps_the_wave_right(tmp_path):
    s = verification.elastic_wave(tmp_path, quiet=True, figures=False, xsph=True, xsph_eps=0.5)
    # measured: -4.64e-5, 2.58e-4 and 7e-16, within 4e-8 of the run without XSPH
    assert abs(s["wave_speed_error"]) < 1.5e-4
    assert abs(s["stress_error"]) < 8e-4
    assert s["energy_drift_max"] < 1e-12


def test_time_step_obeys_the_cfl_and_acceleration_limits():
    cfg = solid.SolidConfig.from_material("ofhc-copper", cfl=0.3)
    st = verification.target_block(cfg, 2e-3, 1e-3, 0.1e-3)
    st.v[1, st.itype > 0] = -5.0 * np.exp(-(st.x[0, st.itype > 0] / 3e-4) ** 2)
    hist = solid.advance(cfg, st, 30)
    c_l = cfg.longitudinal_speed
    h = st.h.min()
    dt = hist[:, solid.HIST.dt]
    # measured: the step 0.3 h / c_L less 7.9e-4 to 1.24e-3 of it (the moving nodes' signal speed), never
    # above it; the upper bound a round-off floor, the lower 3x the largest shortfall
    assert np.all(dt <= 0.3 * h / c_l * (1 + 1e-12))
    assert np.all(dt > 0.3 * (1 - 3.7e-3) * h / c_l)


def test_verlet_skin_does_not_change_the_impact(tmp_path):
    """The pair list with a skin (rebuilt after skin/2 of motion) gives the rates of
    a list rebuilt every step, bit for bit: pairs beyond the support add zeros."""
    from erosion import case, core
    from erosion.impact import driver as impact

    c = case.load("default")
    for k, v in {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 4.0,
                 "target.depth_mm": 1.5, "impact.x_mm": 0.0, "impact.gap_mm": 0.0}.items():
        c = case.apply_set(c, k, v)
    old = core.neighbour_skin()
    runs = []
    try:
        for skin in (0.0, 0.1, 0.3):
            core.neighbour_skin(skin)
            s = impact.setup(c)
            h = solid.advance(s.cfg, s.state, 400, body=s.body, box=s.box)
            assert h[:, solid.HIST.contacts].max() > 0  # in contact
            runs.append((s.state.x.copy(), s.state.v.copy(), s.state.tau.copy(), s.body.state.copy(), h))
    finally:
        core.neighbour_skin(old)
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            np.testing.assert_array_equal(a, b)
    with pytest.raises(core.CoreError, match="skin"):
        core.neighbour_skin(-1.0)
