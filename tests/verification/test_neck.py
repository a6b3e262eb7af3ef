"""The notched bar's neck before any failure, SPH against the finite elements
(erosion_verification.neck, docs/damage.md): the artificial stress with the bar's epsilon of 1.0
holds the SPH neck back, and 0.5 halves the lag at 0.025 mm; the SPH notch's surface does not
strain as the continuum's does at any epsilon (a physics check that fails, kept). The
total-Lagrangian SPH (erosion_verification.tlsph) on the same particles approaches the continuum's
neck from below, with its profile, and fails its first particle near the continuum's time."""

import pytest

from erosion_verification import neck, tensile, tlsph


#: the limit of a test that may carry the set-up of `runs` (measured 58 s on 2 cores beside other jobs;
#: with tl_runs 90 s); the suite's default is 300 s
LONG = pytest.mark.timeout(600)


@pytest.fixture(scope="module")
def runs():
    fe = neck.fe_neck(16)  # about 35 s
    sph = {eps: neck.sph_neck(0.025e-3, as_eps=eps) for eps in (1.0, 0.5)}  # about 45 s
    return fe, sph


@pytest.fixture(scope="module")
def tl_runs():
    # to the first failure, with the neck read at 10 us: about 10 and 55 s
    return {d: tlsph.run_tl_bar(d, max_time=3.0e-5, probe_times=(1.0e-5,)) for d in (5.0e-5, 2.5e-5)}


def test_the_section_profile_is_measured_across_the_current_width():
    import numpy as np

    x = np.array([-2.0, -1.9, -0.5, -0.4, 0.4, 0.5, 1.9, 2.0]) + 3.0  # a section away from the axis
    s = tensile.section_stats(x, np.abs(x - 3.0), bins=4)
    assert s["profile"] == pytest.approx([1.95, 0.45, 0.45, 1.95])
    assert s["surface"] == pytest.approx(1.95) and s["centre"] == pytest.approx(0.45)
    assert s["mean"] == pytest.approx(1.2) and s["max"] == 2.0
    # too few items across for the bins: an empty bin is nan and left out of the surface and centre
    s = tensile.section_stats(np.array([0.0, 0.1, 2.9, 3.0]), np.array([1.0, 3.0, 5.0, 7.0]), bins=4)
    assert np.isnan(s["profile"][1]) and np.isnan(s["profile"][2]) and np.isnan(s["centre"])
    assert s["surface"] == pytest.approx(4.0)


@LONG
@pytest.mark.slow
def test_the_artificial_stress_holds_the_sph_neck_back_and_a_smaller_epsilon_halves_the_lag(runs):
    fe, sph = runs
    assert fe["failed_triangles"] == 0 and all(r["failed_nodes"] == 0 for r in sph.values())
    lag = {eps: (fe["mean"] - r["mean"]) / fe["mean"] for eps, r in sph.items()}
    # measured at 10 us: the section's mean eps_p 0.332 (epsilon 1.0) and 0.428 (0.5) against 0.522
    assert lag[1.0] > 0.25
    assert 0.0 < lag[0.5] < 0.6 * lag[1.0]


@LONG
@pytest.mark.slow
@pytest.mark.xfail(raises=AssertionError, reason="physics check that fails: the SPH notch's surface nodes strain about half "
                   "as much as the continuum's notch surface (0.30 against 0.61 at 10 us, 0.025 mm, epsilon 0.5; "
                   "0.25 at 0.0125 mm against 0.56 at NX = 32) and the section's centre more, so the SPH's first "
                   "node fails at the centre before the section has strained as the continuum's has (docs/damage.md)")
def test_the_sph_notch_surface_strains_as_the_continuums_does(runs):
    fe, sph = runs
    assert sph[0.5]["surface"] == pytest.approx(fe["surface"], rel=0.2)


@LONG
@pytest.mark.slow
def test_the_total_lagrangian_neck_approaches_the_continuums_with_its_profile(runs, tl_runs):
    fe, _ = runs
    at = {d: r["probes"][0] for d, r in tl_runs.items()}
    assert all(p["failed_nodes"] == 0 and p["time"] == pytest.approx(1.0e-5) for p in at.values())
    # measured: the section's mean eps_p 0.442 and 0.480 at 0.05 and 0.025 mm against 0.522 (7.9 % short:
    # the bound 1.3x that)
    assert at[5.0e-5]["mean"] < at[2.5e-5]["mean"] < fe["mean"]
    assert at[2.5e-5]["mean"] == pytest.approx(fe["mean"], rel=0.10)
    # the notch's surface strains more than the centre, as in the continuum (0.532 and 0.445
    # against 0.605 and 0.487: 11.9 % short, the bound 1.7x that), and the largest strain is the
    # continuum's within 15 % (measured 0.586 against 0.669: 12.3 % short, the bound 1.2x that)
    assert at[2.5e-5]["surface"] > at[2.5e-5]["centre"] and fe["surface"] > fe["centre"]
    assert at[2.5e-5]["surface"] == pytest.approx(fe["surface"], rel=0.2)
    assert at[2.5e-5]["max_zone"]["value"] == pytest.approx(fe["max_zone"]["value"], rel=0.15)


@pytest.mark.slow
def test_the_total_lagrangian_bar_fails_its_first_particle_near_the_continuums_time(tl_runs):
    # the finite elements: 12.46, 12.41 and 12.00 us at NX = 16, 32 and 64 (docs/damage.md);
    # measured here 15.50 and 13.40 us at 0.05 and 0.025 mm (7.6 % late: the bound 1.3x that)
    t = {d: r["first_failure"]["time"] for d, r in tl_runs.items()}
    assert t[5.0e-5] > t[2.5e-5]
    assert t[2.5e-5] == pytest.approx(12.46e-6, rel=0.10)
    for r in tl_runs.values():
        e = r["energy"]
        # measured 2.4e-4 and 1.5e-4 of the work (docs/verification.md, Measured errors): 3x that
        assert abs(e["kinetic"] + e["internal"] - e["kinetic0"] - e["work"] - e["hourglass_work"]) < 7e-4 * e["work"]


def test_the_command_line_runs_each_method_and_prints_a_line_a_run(capsys):
    assert neck.main(["--spacings", "0.05", "--as-eps", "1.0", "--fe", "4", "--tlsph", "0.05", "--time", "5e-7"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in out] == ["fe NX 4", "sph 0.05 mm eps 1", "tlsph 0.05 mm alpha 0.01"]
    assert all("section mean eps_p" in line for line in out)


@pytest.mark.parametrize("args, fragment", [(["--spacings", "0.05,x"], "--spacings"),
                                            (["--tlsph", "-0.05"], "--tlsph"),
                                            (["--tlsph", "0.05", "--alpha", "-1"], "--alpha"),
                                            (["--alpha", "0.1"], "give --tlsph"),
                                            (["--fe", "1"], "--fe >= 2"),
                                            (["--time", "2e-5"], "--time")])
def test_the_command_line_names_a_bad_option(args, fragment, capsys):
    with pytest.raises(SystemExit) as e:
        neck.main(args)
    assert e.value.code == 2
    assert fragment in capsys.readouterr().err
