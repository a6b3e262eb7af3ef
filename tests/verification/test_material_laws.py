"""Material laws (EOS, Johnson-Cook, Jaumann rate, radial return) against hand-computed
values and single material points driven by a prescribed velocity gradient.

The checks live in a Fortran program (fortran/tests/test_material_laws.f90)
compiled here against the core's own modules; `meson test -C BUILD` builds and
runs the same program (fortran/meson.build).
"""

import shutil
import subprocess
from pathlib import Path

import pytest

FORTRAN = Path(__file__).resolve().parents[2] / "fortran"


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    fc = shutil.which("gfortran")
    if fc is None:
        pytest.skip("gfortran is not installed")
    d = tmp_path_factory.mktemp("mlaws")
    srcs = [FORTRAN / f for f in ("base/sph_kinds.f90", "material/sph_eos.f90", "material/sph_strength.f90",
                                  "material/sph_damage.f90")]
    srcs.append(FORTRAN / "tests" / "test_material_laws.f90")
    exe = d / "test_material_laws"
    r = subprocess.run([fc, "-std=f2008", "-O2", "-fimplicit-none", *map(str, srcs), "-o", str(exe)],
                       cwd=d, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return exe


def test_material_laws_program(program):
    r = subprocess.run([str(program)], capture_output=True, text=True, timeout=300)
    print(r.stdout)
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    fails = [ln for ln in lines if ln.startswith("FAIL")]
    assert not fails, "\n".join(fails)
    assert r.returncode == 0
    assert lines[-1].endswith("0 failed")
    names = " ".join(lines)
    for check in ("mg_p_compression", "mg_p_tension", "jc_eps0.1_rate1e4", "jc_T1400_melted",
                  "uniaxial_sigma_xx_first_yield", "pure_shear_tau_xy_first_yield", "uniaxial_max_vm",
                  "uniaxial_heating", "damage_tension_eps_f_third", "damage_shear_eps_f_d1_d2",
                  "damage_shear_rate_factor", "damage_shear_temperature_factor", "damage_elastic_zero",
                  "damage_compression_zero", "own_rate_yields_every_step", "own_rate_on_the_surface",
                  "own_rate_tends_to_the_applied_rate"):
        assert check in names, f"check {check} missing from the program's output"
