"""Side-by-side throughput of erosion and PySPH on PySPH's colliding rubber rings.

What is compared
----------------
PySPH's own example ``pysph.examples.solid_mech.rings`` (Gray, Monaghan &
Swift 2001; PySPH 1.0b2): two elastic rings (r_in = 0.03, r_out = 0.04,
centres 0.082 apart, +-0.059 c0 each), dx = 5e-4, h = hdx dx with hdx = 1.5,
cubic spline, 17,592 particles, linear (isothermal) EOS, Monaghan artificial
viscosity (alpha = beta = 1), Monaghan artificial stress (eps = 0.3, n = 4,
W(dx, h) as reference), XSPH (eps = 0.5), fixed dt = 1e-8, and erosion's
solid core (``erosion.model.solid.advance``) on *the same particles*: the script
asks the PySPH example itself (``Rings.create_particles``) for positions,
velocities, masses and h, and feeds exactly those to erosion, with the same
options switched on (art_stress, xsph, form 2 = sigma/rho^2 sums as in
PySPH's MomentumEquationWithStress, linear EOS with PySPH's c0, G, dt_fixed).
The project's own set-up (``erosion.solidcases.cases.ring_positions``, which
keeps r = r_out and the grid end point) gives 17,584 particles at this dx;
that count is printed too, but it is not the one that is timed.

Both run on ONE thread: PySPH without --openmp (``--no-openmp``, serial
Cython), erosion with OMP_NUM_THREADS=1 (and ``core.set_threads(1)``).
Each timed run is its own process; the runs of the two codes alternate, and
the medians of --repeats runs are reported.

Timing
------
PySPH: the timed number is PySPH's own "Run took: X secs" (Application.solve
around Solver.solve: the N steps plus one initial acceleration evaluation;
setup and code generation are outside it). The wall time of the whole process
(interpreter start, imports, setup, run) is reported as process_wall_s.
PySPH compiles its generated code the first time (cached in ~/.pysph, which
can take minutes): an untimed warm-up run of 2 steps is done first, so that
neither number ever contains the compilation (it is not subtracted; it is
kept out). erosion: wall time around ``solid.advance(cfg, state, N)`` from
the initial state (includes its first neighbour-list build); the process
wall time is reported likewise.

Right-hand-side (RHS) evaluations per step
------------------------------------------
PySPH: the example's scheme (ElasticSolidsScheme.configure_solver) uses the
EPECIntegrator, whose ``one_timestep`` is: initialize, compute_accelerations,
stage1 (predict), compute_accelerations, stage2 (correct), i.e. 2 RHS per
step (each with an nnps.update and the two equation groups, i.e. two pair
loops). The script determines this itself: it counts the
``self.compute_accelerations(`` calls in ``inspect.getsource`` of the
integrator's ``one_timestep`` in the PySPH venv, and checks it against
PySPH's profiler (``--profile`` on the warm-up run: calls of
acceleration_eval_0 / steps). The timed region then holds 2N + 1 RHS
evaluations (Solver.solve calls initial_acceleration once first), which is
what particle_rhs_per_s counts for PySPH.
erosion: the solid leapfrog (fortran/solid/sph_solid_integrator.f90) does one full
rate evaluation (``solid_rates``: two pair passes, velocity gradient then
forces) per step, plus a cheaper energy-only pair pass
(``solid_energy_rate``, the de/dt with the time-centred velocity, reusing the
pair forces A_ij . grad W stored by the force pass); that is counted as 1 RHS per
step, N in the timed region. erosion keeps a Verlet pair list (skin 0.1 max
h, rebuilt when stale; ``--skin 0`` rebuilds it at every evaluation).

Output: one JSON line per code, {"bench": "pysph-rings", "code":
"pysph"|"erosion", "particles", "steps", "rhs_per_step", "wall_s",
"particle_steps_per_s", "particle_rhs_per_s", ...} and a final line with the
erosion/pysph ratios of particle_rhs_per_s and particle_steps_per_s.
Progress goes to stderr.

Installing PySPH
----------------
The script makes its own virtual environment (default
benchmarks/.pysph-venv, --venv PATH) and reuses it when it already works
(pysph, numpy < 2 and the example import). Otherwise it creates it (with the
interpreter of --python, default this one) and pip-installs
"numpy<2" setuptools cython mako pytools beaker cyarray compyle, then
pysph==1.0b2 (an sdist: built locally, a few minutes; the example needs
numpy < 2, hence Python <= 3.12). A C compiler is needed (PySPH compiles its
generated code at run time too). It installs only into a venv it created
itself (marked by a .bench_pysph file), never into another environment.
--skip-install never installs: it fails unless the venv already works.

Usage
-----
  python benchmarks/bench_pysph.py [--steps 200] [--repeats 3]
         [--venv benchmarks/.pysph-venv] [--skip-install] [--python PY] [--skin F]

This is a benchmark, not a test (it is outside tests/, pytest's testpaths).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_VENV = HERE / ".pysph-venv"
PYSPH_VERSION = "1.0b2"
EXAMPLE = "pysph.examples.solid_mech.rings"
RUNTIME_REQS = ["numpy<2", "setuptools", "cython", "mako", "pytools", "beaker", "cyarray", "compyle"]
WARMUP_STEPS = 2
MARKER = ".bench_pysph"  # in a venv this script created (it installs only into those)

# Runs in the PySPH venv: the example's parameters, the RHS count of its integrator, its particles.
PROBE = r"""
import contextlib, inspect, io, json, re, sys, warnings
warnings.simplefilter("ignore")
import numpy, pysph
if int(numpy.__version__.split(".")[0]) >= 2:
    sys.exit("numpy %s in the PySPH venv: the rings example needs numpy < 2" % numpy.__version__)
from pysph.examples.solid_mech.rings import Rings
app = Rings()
with contextlib.redirect_stdout(io.StringIO()):
    pa, = app.create_particles()
scheme = app.create_scheme()
solver = scheme.solver
integ = solver.integrator
src = inspect.getsource(type(integ).one_timestep)
src = "\n".join(l.split("#")[0] for l in src.splitlines())
eqs = [type(e).__name__ for g in scheme.get_equations() for e in g.equations]
numpy.savez(sys.argv[1], x=pa.x, y=pa.y, u=pa.u, v=pa.v, m=pa.m, rho=pa.rho, h=pa.h)
print(json.dumps({
    "pysph": pysph.__version__, "numpy": numpy.__version__,
    "n": int(pa.get_number_of_particles()),
    "dx": app.dx, "hdx": app.hdx, "h": app.h, "dt": solver.dt, "tf": solver.tf,
    "adaptive": bool(solver.adaptive_timestep),
    "E": app.E, "nu": app.nu, "rho0": app.rho0, "ri": app.ri, "ro": app.ro, "spacing": app.spacing,
    "c0": float(pa.cs[0]), "G": float(pa.G[0]), "wdeltap": float(pa.wdeltap[0]), "as_n": float(pa.n[0]),
    "as_eps": scheme.artificial_stress_eps, "xsph_eps": scheme.xsph_eps,
    "alpha": scheme.alpha, "beta": scheme.beta,
    "kernel": type(solver.kernel).__name__, "integrator": type(integ).__name__,
    "rhs_per_step_source": len(re.findall(r"self\.compute_accelerations\(", src)),
    "equations": eqs}))
"""

# Runs in this interpreter (erosion): the same particles, N steps, one thread.
EROSION_CHILD = r"""
import json, sys, time
import numpy as np
from erosion import core
from erosion.model import solid
from erosion.solidcases import cases as verification
npz, steps, skin = sys.argv[1], int(sys.argv[2]), sys.argv[3]
p = json.loads(sys.argv[4])
core.set_threads(1)
if skin != "default":
    core.neighbour_skin(float(skin))
d = np.load(npz)
n = d["x"].size
cfg = solid.SolidConfig(dim=2, skf=1, form=2, eos=2, rho0=p["rho0"], c0=p["c0"], shear_modulus=p["G"],
                        strength=0, alpha=p["alpha"], beta=p["beta"], art_stress=True, as_eps=p["as_eps"],
                        as_n=p["as_n"], as_dp=p["dx"], xsph=True, xsph_eps=p["xsph_eps"])
st = solid.SolidState(x=np.stack([d["x"], d["y"]]), v=np.stack([d["u"], d["v"]]), mass=d["m"], rho=d["rho"],
                      h=d["h"], itype=np.ones(n))
t0 = time.perf_counter()
solid.advance(cfg, st, steps, dt_fixed=p["dt"])
wall = time.perf_counter() - t0
own = sum(verification.ring_positions(c, p["ri"], p["ro"], p["dx"]).shape[1] for c in (-p["spacing"], p["spacing"]))
print(json.dumps({"n": n, "wall_s": wall, "threads": core.threads(), "steps_done": st.step,
                  "finite": bool(np.isfinite(st.x).all()), "own_setup_particles": own}))
"""


class BenchError(Exception):
    """An expected failure: reported as one message, no traceback."""


def log(msg: str) -> None:
    print(f"[bench_pysph] {msg}", file=sys.stderr, flush=True)


def venv_python(venv: Path) -> Path:
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def tail(text: str, n: int = 25) -> str:
    lines = [l for l in (text or "").splitlines() if "DeprecationWarning" not in l]
    return "\n".join("    " + l for l in lines[-n:])


def child_env() -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env.pop("PYTHONPATH", None)
    return env


def probe(py: Path, npz: Path) -> tuple[dict | None, str]:
    """The example's parameters from the PySPH venv, or None and why not."""
    try:
        r = subprocess.run([str(py), "-c", PROBE, str(npz)], capture_output=True, text=True, env=child_env(),
                           timeout=600)
    except (OSError, subprocess.TimeoutExpired) as e:
        return None, str(e)
    if r.returncode != 0:
        last = [l for l in r.stderr.splitlines() if l.strip()]
        return None, "    " + (last[-1].strip() if last else f"exit code {r.returncode}")
    try:
        return json.loads(r.stdout.strip().splitlines()[-1]), ""
    except (ValueError, IndexError):
        return None, tail(r.stdout + r.stderr)


def pip(py: Path, args: list[str], what: str) -> None:
    cmd = [str(py), "-m", "pip", "install", "--progress-bar", "off", *args]
    log(f"{what}: {' '.join(cmd[1:])}")
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdout=sys.stderr, stderr=sys.stderr, env=dict(os.environ, PYTHONPATH=""))
    if r.returncode != 0:
        raise BenchError(
            f"pip install failed ({what}, exit code {r.returncode}); see pip's output above.\n"
            "  It needs access to PyPI (or a configured index), a C compiler and the Python headers;\n"
            "  numpy<2 has no wheels for Python >= 3.13 (use --python python3.12 or older).")
    log(f"{what}: done in {time.perf_counter() - t0:.0f} s")


def ensure_pysph(venv: Path, base_python: str, skip_install: bool, npz: Path) -> dict:
    py = venv_python(venv)
    if py.exists():
        info, why = probe(py, npz)
        if info is not None:
            log(f"reusing {venv} (pysph {info['pysph']}, numpy {info['numpy']})")
            return info
        if skip_install:
            raise BenchError(f"the venv {venv} does not run PySPH's rings example (--skip-install given):\n{why}")
        if not (venv / MARKER).exists():
            raise BenchError(f"{venv} exists but does not run PySPH's rings example, and this script did not "
                             f"create it, so it will not install into it:\n{why}\n"
                             "  remove it, or pass another --venv PATH")
        log(f"{venv} exists but does not run the example; installing into it again:\n{why}")
    elif skip_install:
        raise BenchError(f"no virtual environment at {venv} (--skip-install given); run without --skip-install "
                         "to create it, or pass --venv PATH of one with PySPH")
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        raise BenchError("no C compiler (cc/gcc) on PATH: PySPH needs one to build and to run")
    if not py.exists():
        try:
            ver = subprocess.run([base_python, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                                 capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError) as e:
            raise BenchError(f"cannot run the interpreter --python {base_python}: {e}") from None
        if tuple(int(v) for v in ver.split(".")) >= (3, 13):
            raise BenchError(f"--python {base_python} is Python {ver}: numpy<2 (needed by the rings example) "
                             "has no release for it; pass --python of a Python <= 3.12")
        log(f"creating the virtual environment {venv} (Python {ver})")
        r = subprocess.run([base_python, "-m", "venv", str(venv)], capture_output=True, text=True)
        if r.returncode != 0 or not py.exists():
            raise BenchError(f"creating the venv {venv} failed (exit code {r.returncode}):\n{tail(r.stderr)}\n"
                             "  (on Debian/Ubuntu the venv module may need the python3-venv package)")
        (venv / MARKER).write_text("created by benchmarks/bench_pysph.py\n")
    log("installing PySPH (the pysph sdist is compiled: expect several minutes)")
    pip(py, RUNTIME_REQS, "step 1/2, PySPH's dependencies")
    pip(py, ["numpy<2", f"pysph=={PYSPH_VERSION}"], f"step 2/2, pysph=={PYSPH_VERSION}")
    info, why = probe(py, npz)
    if info is None:
        raise BenchError(f"PySPH was installed in {venv} but its rings example does not import:\n{why}")
    log(f"installed pysph {info['pysph']}, numpy {info['numpy']} in {venv}")
    return info


def run_pysph(py: Path, steps: int, dt: float, tf: float, profile: bool = False) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_pysph_") as out:
        cmd = [str(py), "-m", EXAMPLE, "--max-steps", str(steps), "--disable-output", "--no-openmp", "-d", out]
        if (steps + 1) * dt > tf:
            cmd += ["--tf", repr((steps + 2) * dt)]
        if profile:
            cmd.append("--profile")
        t0 = time.perf_counter()
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, env=child_env(), cwd=out)
        except OSError as e:
            raise BenchError(f"cannot run PySPH ({py}): {e}") from None
        proc = time.perf_counter() - t0
        if r.returncode != 0:
            raise BenchError(f"the PySPH run failed (exit code {r.returncode}): {' '.join(cmd)}\n"
                             f"{tail(r.stdout + r.stderr)}")
        m = re.search(r"Run took:\s*([0-9.eE+-]+)\s*secs", r.stdout)
        if m:
            run_s = float(m.group(1))
        else:  # the same number, from the run's info file
            info = next(Path(out).glob("*.info"), None)
            if info is None:
                raise BenchError(f"no 'Run took' in PySPH's output:\n{tail(r.stdout)}")
            run_s = float(json.loads(info.read_text())["cpu_time"])
        m = re.search(r"solid:\s*(\d+)", r.stdout)
        res = {"run_s": run_s, "process_wall_s": proc, "n": int(m.group(1)) if m else None}
        m = re.search(r"Setup took:\s*([0-9.eE+-]+)", r.stdout)
        res["setup_s"] = float(m.group(1)) if m else None
        if profile:
            prof = next(Path(out).glob("profile_info*.csv"), None)
            calls = None
            if prof is not None:
                for line in prof.read_text().splitlines()[1:]:
                    f = line.split(",")
                    if len(f) >= 4 and f[2] == "acceleration_eval_0":
                        calls = int(f[3])
            res["acceleration_eval_calls"] = calls
        return res


def run_erosion(npz: Path, steps: int, params: dict, skin) -> dict:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", EROSION_CHILD, str(npz), str(steps),
                        "default" if skin is None else repr(skin), json.dumps(params)],
                       capture_output=True, text=True, env=child_env())
    proc = time.perf_counter() - t0
    if r.returncode != 0:
        raise BenchError(f"the erosion run failed (exit code {r.returncode}):\n{tail(r.stdout + r.stderr)}")
    d = json.loads(r.stdout.strip().splitlines()[-1])
    if d["threads"] != 1:
        raise BenchError(f"erosion ran on {d['threads']} threads, not 1")
    if d["steps_done"] != steps or not d["finite"]:
        raise BenchError(f"erosion did {d['steps_done']} of {steps} steps (finite: {d['finite']})")
    d["process_wall_s"] = proc
    return d


def record(code: str, n: int, steps: int, rhs_per_step: int, rhs_timed: int, walls: list, procs: list,
           **extra) -> dict:
    wall = statistics.median(walls)
    return {"bench": "pysph-rings", "code": code, "particles": n, "steps": steps, "rhs_per_step": rhs_per_step,
            "wall_s": round(wall, 4), "particle_steps_per_s": round(n * steps / wall, 1),
            "particle_rhs_per_s": round(n * rhs_timed / wall, 1), "rhs_timed": rhs_timed, "threads": 1,
            "repeats": len(walls), "wall_s_all": [round(w, 4) for w in walls],
            "process_wall_s": round(statistics.median(procs), 4), **extra}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200, help="time steps per timed run (default 200)")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per code; medians reported (default 3)")
    ap.add_argument("--venv", type=Path, default=DEFAULT_VENV,
                    help=f"PySPH's virtual environment (default {DEFAULT_VENV})")
    ap.add_argument("--skip-install", action="store_true", help="never install; fail unless --venv already works")
    ap.add_argument("--python", default=sys.executable,
                    help="interpreter that creates the venv (default: this one; Python <= 3.12)")
    ap.add_argument("--skin", type=float, default=None,
                    help="erosion's Verlet skin as a fraction of max h (default: the core's, 0.1; 0: rebuild "
                         "the pair list at every evaluation, as PySPH's NNPS does)")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        ap.error("--steps and --repeats must be >= 1")
    venv = args.venv.expanduser().absolute()
    try:
        with tempfile.TemporaryDirectory(prefix="bench_pysph_") as tmp:
            npz = Path(tmp) / "rings_particles.npz"
            p = ensure_pysph(venv, args.python, args.skip_install, npz)
            py = venv_python(venv)
            if p["kernel"] != "CubicSpline" or p["adaptive"]:
                log(f"note: the example uses {p['kernel']}, adaptive dt {p['adaptive']} (not what this expects)")
            log(f"PySPH {EXAMPLE}: {p['n']} particles, dx {p['dx']}, h = {p['hdx']} dx, {p['kernel']}, "
                f"dt {p['dt']}, {p['integrator']} ({p['rhs_per_step_source']} compute_accelerations per "
                f"one_timestep), equations {', '.join(p['equations'])}")

            log(f"PySPH warm-up ({WARMUP_STEPS} steps, untimed; compiles the generated code on first use, "
                "cached in ~/.pysph)")
            t0 = time.perf_counter()
            w = run_pysph(py, WARMUP_STEPS, p["dt"], p["tf"], profile=True)
            log(f"  warm-up took {time.perf_counter() - t0:.1f} s")
            rhs_pysph = p["rhs_per_step_source"]
            calls = w.get("acceleration_eval_calls")
            if calls is not None and calls != rhs_pysph * WARMUP_STEPS:
                log(f"warning: PySPH's profiler counts {calls} acceleration evaluations in {WARMUP_STEPS} steps, "
                    f"the source {rhs_pysph} per step; using the profiler's count")
                rhs_pysph = max(1, round(calls / WARMUP_STEPS))
            elif calls is not None:
                log(f"  profiler: {calls} acceleration_eval_0 calls in {WARMUP_STEPS} steps "
                    f"(+1 initial_acceleration): {rhs_pysph} RHS per step confirmed")
            run_erosion(npz, 2, p, args.skin)  # warm-up: load the core once (untimed)

            pys, ers = [], []
            for k in range(args.repeats):
                r = run_pysph(py, args.steps, p["dt"], p["tf"])
                pys.append(r)
                log(f"  repeat {k + 1}/{args.repeats}: pysph {r['run_s']:.3f} s ({r['process_wall_s']:.2f} s process)")
                e = run_erosion(npz, args.steps, p, args.skin)
                ers.append(e)
                log(f"  repeat {k + 1}/{args.repeats}: erosion {e['wall_s']:.3f} s "
                    f"({e['process_wall_s']:.2f} s process)")
            n_p = pys[0]["n"] or p["n"]
            n_e = ers[0]["n"]
            if n_p != n_e:
                log(f"warning: particle counts differ: pysph {n_p}, erosion {n_e}")
            rp = record("pysph", n_p, args.steps, rhs_pysph, rhs_pysph * args.steps + 1,
                        [r["run_s"] for r in pys], [r["process_wall_s"] for r in pys],
                        version=p["pysph"], timing="PySPH 'Run took' (steps + 1 initial RHS)",
                        integrator=p["integrator"])
            re_ = record("erosion", n_e, args.steps, 1, args.steps,
                         [e["wall_s"] for e in ers], [e["process_wall_s"] for e in ers],
                         timing="solid.advance wall time", integrator="leapfrog (+1 energy-only pair pass/step)",
                         own_setup_particles=ers[0]["own_setup_particles"],
                         skin="default" if args.skin is None else args.skin)
            print(json.dumps(rp), flush=True)
            print(json.dumps(re_), flush=True)
            print(json.dumps({
                "bench": "pysph-rings", "code": "ratio", "ratio": "erosion/pysph",
                "particle_rhs_per_s": round(re_["particle_rhs_per_s"] / rp["particle_rhs_per_s"], 3),
                "particle_steps_per_s": round(re_["particle_steps_per_s"] / rp["particle_steps_per_s"], 3)}),
                flush=True)
    except BenchError as e:
        print(f"bench_pysph: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bench_pysph: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
