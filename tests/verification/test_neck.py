"""The notched bar's neck before any failure, SPH against the finite elements
(erosion.verify.solid.neck, docs/damage.md): the artificial stress with the bar's epsilon of 1.0
holds the SPH neck back, and 0.5 halves the lag at 0.025 mm; the SPH notch's surface does not
strain as the continuum's does at any epsilon (a physics check that fails, kept)."""

import pytest

from erosion.verify.solid import neck


@pytest.fixture(scope="module")
def runs():
    fe = neck.fe_neck(16)  # about 35 s
    sph = {eps: neck.sph_neck(0.025e-3, as_eps=eps) for eps in (1.0, 0.5)}  # about 45 s
    return fe, sph


def test_the_section_profile_is_measured_across_the_current_width():
    import numpy as np

    x = np.array([-2.0, -1.9, -0.5, -0.4, 0.4, 0.5, 1.9, 2.0]) + 3.0  # a section away from the axis
    s = neck.section_stats(x, np.abs(x - 3.0), bins=4)
    assert s["profile"] == pytest.approx([1.95, 0.45, 0.45, 1.95])
    assert s["surface"] == pytest.approx(1.95) and s["centre"] == pytest.approx(0.45)
    assert s["mean"] == pytest.approx(1.2) and s["max"] == 2.0


@pytest.mark.slow
def test_the_artificial_stress_holds_the_sph_neck_back_and_a_smaller_epsilon_halves_the_lag(runs):
    fe, sph = runs
    assert fe["failed_triangles"] == 0 and all(r["failed_nodes"] == 0 for r in sph.values())
    lag = {eps: (fe["mean"] - r["mean"]) / fe["mean"] for eps, r in sph.items()}
    # measured at 10 us: the section's mean eps_p 0.332 (epsilon 1.0) and 0.428 (0.5) against 0.522
    assert lag[1.0] > 0.25
    assert 0.0 < lag[0.5] < 0.6 * lag[1.0]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="physics check that fails: the SPH notch's surface nodes strain about half "
                   "as much as the continuum's notch surface (0.30 against 0.61 at 10 us, 0.025 mm, epsilon 0.5; "
                   "0.25 at 0.0125 mm against 0.56 at NX = 32) and the section's centre more, so the SPH's first "
                   "node fails at the centre before the section has strained as the continuum's has (docs/damage.md)")
def test_the_sph_notch_surface_strains_as_the_continuums_does(runs):
    fe, sph = runs
    assert sph[0.5]["surface"] == pytest.approx(fe["surface"], rel=0.2)


@pytest.mark.parametrize("args, fragment", [(["--spacings", "0.05,x"], "--spacings"),
                                            (["--fe", "1"], "--fe >= 2"),
                                            (["--time", "2e-5"], "--time")])
def test_the_command_line_names_a_bad_option(args, fragment, capsys):
    with pytest.raises(SystemExit) as e:
        neck.main(args)
    assert e.value.code == 2
    assert fragment in capsys.readouterr().err
