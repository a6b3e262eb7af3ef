"""Parity with the Liu & Liu book's code (its reference output: see conftest.py; skipped when absent).

Every field of every particle must agree with the reference to 1e-5 of that
field's range; fields that are constant, or vary by less than the reference
can print (8 significant digits), are held to half the last printed digit.
The test holds each field closer, to about 3x its measured deviation (RANGE_BOUND).
"""

import numpy as np
import pytest

from erosion.book import cases as bookcases, fluid, parity
from erosion.io import files as io

pytestmark = pytest.mark.reference

#: a field's largest deviation over its range, where it is not within the print resolution: measured
#: 9.5e-8 in the shock tube (p; the book code's single precision) and 2.2e-8 in the shear cavity (v, 500
#: steps; docs/verification.md, the book code's rows): about 3x that
RANGE_BOUND = {"shocktube-book": 3e-7, "shearcavity-book": 6.5e-8}


@pytest.mark.parametrize("name,steps,sub", parity.REFERENCE_RUNS)
def test_book_case_matches_reference(liuliu, name, steps, sub):
    case = parity.run_reference(name, steps)
    res = parity.compare(case.state, case.n_real, liuliu / sub)
    report = {f: (r["max_dev"], r["max_dev_over_range"]) for f, r in res.items()}
    print(f"\n{name} {steps} steps: max deviation (absolute, /range) {report}")
    bad = [f for f, r in res.items() if not r["ok"]]
    assert not bad, f"fields off the reference: {bad}: {report}"
    # each field within RANGE_BOUND of its range, or else (constant, or at the file's 8 digits: the shear
    # cavity's rho, p, u; measured up to 1.0 of it) within half the last printed digit
    def near(r):
        rel = r["max_dev_over_range"]
        return (rel is not None and rel < RANGE_BOUND[name]) or r["max_dev_over_print_resolution"] <= 1 + 1e-6

    far = [f for f, r in res.items() if not near(r)]
    assert not far, f"fields beyond {RANGE_BOUND[name]:.1e} of their range: {far}: {report}"


@pytest.mark.parametrize("name,sub", [("shocktube-book", "shocktube"), ("shearcavity-book", "shearcavity")])
def test_initial_files_are_the_books(tmp_path, liuliu, name, sub):
    """The set-up writes ini_*.dat identical to the book's, byte for byte."""
    from erosion.book.fluidrun import write_initial

    write_initial(bookcases.CASES[name](), tmp_path)
    for f in ("ini_xv.dat", "ini_state.dat", "ini_other.dat"):
        assert (tmp_path / f).read_text() == (liuliu / sub / f).read_text(), f


def test_virtual_particle_files_are_the_books(tmp_path, liuliu):
    from erosion.book.fluidrun import run_case

    run_case("shearcavity-book", tmp_path, max_steps=500, quiet=True, figures=False)
    ref = io.read_book_files(liuliu / "shearcavity", "_vp")
    ours = io.read_book_files(tmp_path, "_vp")
    for k in ("x", "v", "mass", "rho", "p", "u", "h", "itype"):
        # measured: the same printed digits (0); the bound one last digit of the files' 8, their resolution
        np.testing.assert_allclose(ours[k], ref[k], rtol=1e-7, atol=1e-12, err_msg=k)


def test_shocktube_book_errors_match_the_books(liuliu):
    """Our -book shock tube has the book's errors against the exact solution."""
    from erosion.book.fluidrun import shock_tube_errors

    case = parity.run_reference("shocktube-book", 40)
    e = shock_tube_errors(case.state.x[0], case.state.rho, case.state.v[0], case.state.p, case.state.time)
    # measured 0.0160, 0.0223, 0.0188 (docs/verification.md); the book prints two digits: half the last one
    assert e["rho"] == pytest.approx(0.016, abs=5e-4)
    assert e["v"] == pytest.approx(0.022, abs=5e-4)
    assert e["p"] == pytest.approx(0.019, abs=5e-4)


def test_cell_list_gives_the_same_book_result():
    """nnps=2 (cell list) and nnps=1 (direct) give the same run, bitwise."""
    a = bookcases.shear_cavity(book=True)
    b = bookcases.shear_cavity(book=True)
    b.config.nnps = 2
    fluid.advance(a.config, a.state, a.dt, 20)
    fluid.advance(b.config, b.state, b.dt, 20)
    np.testing.assert_array_equal(a.state.x, b.state.x)
    np.testing.assert_array_equal(a.state.v, b.state.v)
