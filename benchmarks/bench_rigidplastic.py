"""Time per rigid-plastic case (both engines) against an SPH case of the same sweep, and a dense sweep, in one run.

The sweep is the study's particle B at 100 m/s and 30 deg (the built-in case
``study``), orientations -180..150 step 30 (``--orientations``). Each
rigid-plastic case (set-up, integration, summary; no files) prints one JSON
line {"bench": "rigid-plastic", "engine" ("fortran": the compiled kernel, the
default; "python": the numpy reference), "orientation_deg", "wall_s", "cpu_s",
"n_steps", "n_rejected"}; then one SPH case of the same sweep (orientation
``--sph-orientation``, the study's spacing or ``--spacing-mm``, 1 thread, no
figures) prints {"bench": "sph", ...}; then the dense sweep, end to end: the
command line ``python -m erosion.sweep --particle B --orientation
-180:180:1 --model rigid-plastic --quiet --out TMP`` in a new process (start-up,
every case's files, the table and the figures), prints {"bench":
"dense-sweep", "cases", "wall_s", "cpu_s", and the same for the figures
alone (``--figures-only`` on its folder) and for Python's start-up with the
imports} (``--dense``; ``--dense none`` skips it). Each case's line also
gives the CPU seconds of its set-up, integration and summary. The last line {"bench": "rigid-plastic-summary", ...} gives the median
time per rigid-plastic case of each engine, the ratios SPH / rigid-plastic and
python / fortran, in wall and in CPU seconds (on a shared machine the CPU ratio
is the steadier one), and the dense sweep's times.
Usage: python benchmarks/bench_rigidplastic.py [--orientations -180:180:30] [--sph-orientation 30]
       [--spacing-mm 0.02] [--rtol 1e-6] [--dense=-180:180:1 | --dense none]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

from erosion import case as casemod
from erosion.impact import driver as impact
from erosion.rigidplastic import model as rigidplastic
from erosion.study.sweep import parse_values


def base_case(rtol: float, spacing_mm: float | None) -> dict:
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "rigid_plastic.rtol": rtol}.items():
        c = casemod.apply_set(c, k, v)
    if spacing_mm:
        c = casemod.apply_set(c, "target.spacing_mm", spacing_mm)
    return c


def rigid_plastic_case(c: dict, engine: str) -> tuple:
    """Set-up, integration and summary of one case (no files): (wall s, CPU s, result, CPU s of each phase)."""
    t0, c0 = time.perf_counter(), time.process_time()
    s = rigidplastic.setup(c)
    c1 = time.process_time()
    r = rigidplastic.run(s, engine)
    c2 = time.process_time()
    rigidplastic.summary(s, r)
    c3 = time.process_time()
    phases = {"setup_cpu_s": c1 - c0, "integration_cpu_s": c2 - c1, "summary_cpu_s": c3 - c2}
    return time.perf_counter() - t0, c3 - c0, r, phases


def _timed(cmd: list) -> tuple:
    """(wall s, CPU s) of a command in a new process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def dense_sweep(spec: str) -> dict:
    """The rigid-plastic sweep of particle B over the orientations spec, by the command line in a new process."""
    with tempfile.TemporaryDirectory() as d:
        cmd = [sys.executable, "-m", "erosion.sweep", "--particle", "B", "--orientation", spec,
               "--model", "rigid-plastic", "--quiet", "--out", os.path.join(d, "dense")]
        wall, cpu = _timed(cmd)
        with open(os.path.join(d, "dense", "sweep.csv")) as fh:
            cases = sum(1 for _ in fh) - 1
        fig_wall, fig_cpu = _timed([*cmd, "--figures-only"])  # the figures alone, again from the same folder
        start_wall, start_cpu = _timed([sys.executable, "-c", "import erosion.sweep, erosion.rigidplastic.model"])
    return {"bench": "dense-sweep", "command": " ".join(["python", *cmd[1:-2]]), "cases": cases, "wall_s": wall,
            "cpu_s": cpu, "figures_wall_s": fig_wall, "figures_cpu_s": fig_cpu, "startup_wall_s": start_wall,
            "startup_cpu_s": start_cpu}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--orientations", default="-180:180:30")
    p.add_argument("--sph-orientation", type=float, default=30.0)
    p.add_argument("--spacing-mm", type=float, default=None, help="SPH node spacing (default: the study's)")
    p.add_argument("--rtol", type=float, default=1e-6)
    p.add_argument("--dense", default="-180:180:1", help="orientations of the dense sweep ('none': skip it)")
    a = p.parse_args(argv)
    c = base_case(a.rtol, a.spacing_mm)
    times = {e: ([], [], []) for e in rigidplastic.ENGINES}
    for th in parse_values("orientation", a.orientations):
        cc = casemod.apply_set(c, "impact.orientation_deg", float(th))
        for engine in rigidplastic.ENGINES:
            w, u, r, phases = rigid_plastic_case(cc, engine)
            times[engine][0].append(w)
            times[engine][1].append(u)
            times[engine][2].append(phases["integration_cpu_s"])
            print(json.dumps({"bench": "rigid-plastic", "engine": engine, "orientation_deg": th, "wall_s": w,
                              "cpu_s": u, **phases, "n_steps": r.n_steps, "n_rejected": r.n_rejected}), flush=True)
    cc = casemod.apply_set(c, "impact.orientation_deg", a.sph_orientation)
    cc["output"]["gif"] = None
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        s = impact.run_impact(cc, d, quiet=True, threads=1)
        w, u = time.perf_counter() - t0, time.process_time() - c0
    print(json.dumps({"bench": "sph", "orientation_deg": a.sph_orientation, "spacing_mm": cc["target"]["spacing_mm"],
                      "n": s["n_particles"], "steps": s["n_steps"], "threads": 1, "wall_s": w, "cpu_s": u}),
          flush=True)
    out = {"bench": "rigid-plastic-summary", "cases": len(times["fortran"][0]), "rtol": a.rtol,
           "sph_wall_s": w, "sph_cpu_s": u}
    for engine, (walls, cpus, integ) in times.items():
        mw, mc = statistics.median(walls), statistics.median(cpus)
        out.update({f"{engine}_median_wall_s": mw, f"{engine}_median_cpu_s": mc,
                    f"{engine}_median_integration_cpu_s": statistics.median(integ),
                    f"ratio_sph_over_{engine}_wall": w / mw, f"ratio_sph_over_{engine}_cpu": u / mc})
    out["ratio_python_over_fortran_cpu"] = out["python_median_cpu_s"] / out["fortran_median_cpu_s"]
    out["ratio_python_over_fortran_integration_cpu"] = (out["python_median_integration_cpu_s"]
                                                        / out["fortran_median_integration_cpu_s"])
    if a.dense != "none":
        dense = dense_sweep(a.dense)
        print(json.dumps(dense), flush=True)
        out.update({"dense_cases": dense["cases"], "dense_wall_s": dense["wall_s"], "dense_cpu_s": dense["cpu_s"],
                    "dense_figures_cpu_s": dense["figures_cpu_s"], "startup_cpu_s": dense["startup_cpu_s"]})
    print(json.dumps(out), flush=True)
    return 0

if __name__ == "__main__":
    raise SystemExit(main())
