"""The build and the packaging, and the Python/Fortran boundary."""

import os
import subprocess
import sys

import numpy as np
import pytest

from erosion import __version__, core
from erosion.book import cases as bookcases, fluid
from erosion.book.fluidrun import write_deck


def _py(code, **env):
    e = dict(os.environ)
    e.pop("OMP_NUM_THREADS", None)
    e.update(env)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=120)


def test_extension_reports_threads_from_environment():
    r = _py("from erosion import core; print(core.threads())", OMP_NUM_THREADS="1")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "1"
    r = _py("from erosion import core; print(core.threads())")
    assert r.returncode == 0, r.stderr
    assert int(r.stdout.strip()) == len(os.sched_getaffinity(0))


def test_set_threads_roundtrip():
    n0 = core.threads()
    try:
        core.set_threads(1)
        assert core.threads() == 1
        with pytest.raises(core.CoreError, match="threads must be >= 1"):
            core.set_threads(0)
    finally:
        core.set_threads(n0)


def test_fortran_error_becomes_exception_and_process_survives():
    case = bookcases.shock_tube(book=True)
    s = case.state
    params = case.config.values()
    params[fluid.PARAM_NAMES.index("skf")] = 7  # bypass the Python validation: the core itself must refuse it
    istep, ierr, msg = core._core.api_fluid_advance(
        s.x, s.v, s.mass, s.rho, s.p, s.u, s.c, s.h, s.itype, s.dvx, s.du, s.drho, s.av, 0, 1,
        case.dt, params)
    with pytest.raises(core.CoreInputError, match=r"fluid: skf = 7.0000000: must be 1 \(cubic\), 2 \(gauss\)"):
        core.check(ierr, msg)
    # A NaN in the state is reported with a message naming what is wrong ...
    s.x[0, 5] = np.nan
    with pytest.raises(core.CoreNonFiniteError, match="not finite"):
        fluid.advance(case.config, s, case.dt, 1)
    # ... and the interpreter is still alive and the core still works.
    case = bookcases.shock_tube(book=True)
    fluid.advance(case.config, case.state, case.dt, 2)
    assert case.state.step == 2


def test_nan_during_run_names_step_and_particle():
    case = bookcases.shock_tube(book=True)
    fluid.advance(case.config, case.state, case.dt, 3)
    case.state.u[0] = np.inf
    with pytest.raises(core.CoreNonFiniteError, match=r"step 4, particle 1 "):
        fluid.advance(case.config, case.state, case.dt, 2)


def test_wrong_arrays_are_refused_not_copied():
    case = bookcases.shock_tube(book=True)
    s = case.state
    s.rho = s.rho.astype(np.float32)
    with pytest.raises(core.CoreArrayError, match="rho: dtype must be float64"):
        fluid.advance(case.config, s, case.dt, 1)
    case = bookcases.shear_cavity(book=True)
    s = case.state
    s.v = np.ascontiguousarray(s.v)  # C order, (2, n)
    with pytest.raises(core.CoreArrayError, match="v: must be Fortran-ordered"):
        fluid.advance(case.config, s, case.dt, 1)
    # The state constructor converts once (outside the hot path); in place afterwards.
    st = fluid.FluidState(x=np.zeros((2, 4)), v=np.zeros((2, 4), dtype=np.float32), mass=np.ones(4),
                          rho=np.ones(4), p=np.zeros(4), u=np.ones(4), h=np.ones(4), itype=np.ones(4))
    assert st.v.dtype == np.float64 and st.v.flags.f_contiguous
    before = st.x
    core.require("x", st.x, (2, 4))
    assert st.x is before


def test_core_updates_arrays_in_place():
    case = bookcases.shock_tube(book=True)
    s = case.state
    ids = [id(s.x), id(s.rho), id(s.v)]
    x0 = s.x.copy()
    fluid.advance(case.config, s, case.dt, 2)
    assert [id(s.x), id(s.rho), id(s.v)] == ids
    assert not np.array_equal(s.x, x0)


def test_erosion_sph_runs_a_deck(tmp_path, erosion_sph):
    deck = write_deck("shocktube-book", tmp_path / "deck", max_steps=5)
    r = subprocess.run([str(erosion_sph), str(deck)], cwd=deck.parent, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    out = np.loadtxt(deck.parent / "f_xv.dat")
    assert out.shape == (400, 3)
    # The same case through Python gives the same positions (the deck's inputs carry 8 digits).
    case = bookcases.shock_tube(book=True)
    fluid.advance(case.config, case.state, case.dt, 5)
    assert np.abs(out[:, 1] - case.state.x[0]).max() < 1e-6


def test_erosion_sph_fails_cleanly_on_bad_decks(tmp_path, erosion_sph):
    r = subprocess.run([str(erosion_sph), str(tmp_path / "missing.nml")], capture_output=True, text=True)
    assert r.returncode != 0
    assert "cannot open the deck" in r.stderr
    bad = tmp_path / "bad.nml"
    bad.write_text("&run\n  dim = 2, nsteps = 3, dt = 1e-3, bogus = 1\n/\n")
    r = subprocess.run([str(erosion_sph), str(bad)], capture_output=True, text=True)
    assert r.returncode != 0
    assert "malformed &run group" in r.stderr and "bogus" in r.stderr
    r = subprocess.run([str(erosion_sph)], capture_output=True, text=True)
    assert r.returncode != 0 and "usage" in r.stderr


def test_cli_help_and_version():
    r = subprocess.run([sys.executable, "-m", "erosion.run", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "usage" in r.stdout.lower()
    r = subprocess.run([sys.executable, "-m", "erosion.run", "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and __version__ in r.stdout


def test_cli_bad_input_is_one_clear_error(tmp_path):
    r = subprocess.run([sys.executable, "-m", "erosion.run", "shocktube", "--out", str(tmp_path),
                        "--set", "skf=9"], capture_output=True, text=True)
    assert r.returncode != 0
    assert "skf = 9" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "erosion.run", "shocktube", "--set", "nosuchkey=1"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "unknown key 'nosuchkey'" in r.stderr
    r = subprocess.run([sys.executable, "-m", "erosion.run", "nosuchcase"], capture_output=True, text=True)
    assert r.returncode != 0 and "unknown case" in r.stderr


def test_gil_is_released_while_the_core_computes():
    """A Python thread keeps running while a long core call is in progress."""
    import threading
    import time as _time

    case = bookcases.shock_tube(book=False, n_scale=16)
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(_time.perf_counter())
            _time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    t0 = _time.perf_counter()
    fluid.advance(case.config, case.state, case.dt, 60)
    t1 = _time.perf_counter()
    done.set()
    th.join()
    during = [t for t in ticks if t0 < t < t1]
    assert t1 - t0 > 0.05, "the core call was too short to tell"
    print(f"{len(during)} ticks in {t1 - t0:.3f} s")
    assert len(during) >= 0.2 * (t1 - t0) / 0.001  # with the GIL held there would be none


def test_cli_bad_case_file_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[impact]\nspeed = 'x'\n")
    for args in ([str(bad)], [str(tmp_path / "missing.toml")], ["default", "--set", "impact.sped=3"]):
        r = subprocess.run([sys.executable, "-m", "erosion.run", *args, "--out", str(tmp_path / "o")],
                           capture_output=True, text=True)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.startswith("error: ") and "Traceback" not in r.stderr


def test_the_products_core_holds_no_total_lagrangian_step():
    """The total-Lagrangian SPH step is the checks' own (erosion_verification._core, linked with the
    same core library), not the product's: erosion._core has no api_tl_* routine."""
    from erosion_verification import fcore

    assert not [n for n in dir(core.extension()) if n.startswith("api_tl")]
    assert {"api_tl_pairs", "api_tl_step_forces", "api_tl_step_update"} <= set(dir(fcore.extension()))
