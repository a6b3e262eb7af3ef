"""Time to an erosion curve: a reduced curve timed as a whole and per phase.

The reduced curve is particle B of the study case at its resolution (2.5 um, graded),
Johnson-Cook failure on, at 2 impact angles x 4 orientations (8 SPH impacts), run by
``python -m erosion.curve`` with 2 workers of 1 thread each (the machine's 2 cores).
Each run records the wall time of its phases in its summary.json ("timing", see
docs/results.md); this script adds them over the runs:

* setup: the target lattice, its graded pair correction, the rigid body;
* step: the solid step in the core, split into its phases (neighbours, forces, contact,
  correct: the stress update and the Johnson-Cook return; predict, time step and the
  rigid body's update as "other");
* between_chunks: what the driver does every 50 steps (frames, the stop test, progress,
  checkpoints);
* analysis and output: the measures of the finished run, results.h5 and summary.json;
* figures: the run's figures (none in a curve);
* idle: workers x wall time minus the runs' own times (start-up of the worker
  processes, the pool's waits, the curve's table and figure).

It prints one JSON line per build measured ({"bench": "curve", ...}) and a last line
{"bench": "curve-summary", ...} with the extrapolation to the documented curve (7 angles x
24 orientations = 168 impacts): the mean time of a measured impact x 168 / workers, and the
same at 1.25 um scaled by the measured cost per node-step and 8 x the node-steps (4 x the
fine nodes, 2 x the steps; an estimate, not a measurement). The run cost varies with the
angle and the orientation (long sliding contacts cost most), so the extrapolation from 8
impacts has an uncertainty of its own: the summary gives the spread of the runs' times.
Each curve line also carries "multirate_bound": the most that stepping every node at its own
level's time step could save, sum(n steps) / sum(sum_k n_k / 2^k steps), with n_k the run's
nodes whose smoothing length is 2^k to 2^(k+1) times the finest (from the run's first
frame) and its step count; the stable step of a node grows with its h, so a level k node
could take 2^k times fewer steps. It is an upper bound: it ignores the interfaces' extra
work. ``--bound-only DIR`` prints it for the finished runs of an existing curve or sweep
folder (DIR/cases/*) without running anything.
--against OTHER/bin/python measures the same reduced curve with another build (e.g. the
previous commit's) in the same run, alternating build by build, and adds the ratio of the
wall times. Nothing else should run on the machine meanwhile (say what did when you quote it).

Usage: python benchmarks/bench_curve.py [--angles 30,90] [--orientations 4] [--workers 2]
       [--spacing-mm 0.0025] [--repeats 1] [--against OTHER/bin/python] [--keep DIR]
       python benchmarks/bench_curve.py --bound-only DIR
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STEP_PHASES = ("predict", "neighbours", "forces", "time_step", "contact", "correct", "body")
DOCUMENTED_RUNS = 7 * 24


def run_curve(python: str, out: Path, args) -> float:
    cmd = [python, "-m", "erosion.curve", "--particle", "B", "--angles", args.angles,
           "--orientations", str(args.orientations), "--set", "target.damage=johnson-cook",
           "--set", f"target.spacing_mm={args.spacing_mm}", "--workers", str(args.workers), "--threads", "1",
           "--out", str(out), "--quiet"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def breakdown(out: Path, wall: float, workers: int) -> dict:
    runs = []
    for p in sorted((out / "cases").glob("*/summary.json")):
        s = json.loads(p.read_text())
        t = s.get("timing") or {}
        runs.append({"case": s["case"], "n": s["n_particles"], "steps": s["n_steps"], "timing": t,
                     "total": sum(v for k, v in t.items() if not k.startswith("step_"))})
    if not runs:
        raise SystemExit(f"bench_curve: no finished runs in {out}")
    phases: dict = {}
    for r in runs:
        for k, v in r["timing"].items():
            phases[k] = phases.get(k, 0.0) + v
    step = {k: phases.pop("step_" + k, 0.0) for k in STEP_PHASES}
    busy = sum(r["total"] for r in runs)
    other = step["predict"] + step["time_step"] + step["body"]
    node_steps = sum(r["n"] * r["steps"] for r in runs)
    times = [r["total"] for r in runs]
    return {
        "runs": len(runs), "wall_s": wall, "workers": workers, "busy_s": busy,
        "phases_s": {"setup": phases.get("setup", 0.0),
                     "step": phases.get("step", 0.0),
                     "step_neighbours": step["neighbours"], "step_forces": step["forces"],
                     "step_contact": step["contact"], "step_correct": step["correct"], "step_other": other,
                     "between_chunks": phases.get("between_chunks", 0.0),
                     "analysis": phases.get("analysis", 0.0), "output": phases.get("output", 0.0),
                     "figures": phases.get("figures", 0.0),
                     "idle": max(workers * wall - busy, 0.0)},
        "run_s": {"median": statistics.median(times), "min": min(times), "max": max(times),
                  "mean": statistics.fmean(times)},
        "node_steps": node_steps,
        "ns_per_node_step": 1e9 * phases.get("step", 0.0) / node_steps if node_steps else math.nan,
    }


def multirate_bound(out: Path) -> dict:
    """Node-steps now over node-steps if each level stepped at its own step (see above)."""
    import h5py
    import numpy as np

    now = per_level = 0.0
    by_angle: dict = {}
    for p in sorted((out / "cases").glob("*/summary.json")):
        s = json.loads(p.read_text())
        h5 = p.parent / "results.h5"
        if not h5.exists():
            continue
        with h5py.File(h5, "r") as f:
            first = sorted(f["frames"])[0]
            h = f["frames"][first]["h"][:]
        level = np.floor(np.log2(h / h.min()) + 1e-9).astype(int)
        counts = np.bincount(level)
        a, b = float(h.size * s["n_steps"]), float(sum(c / 2.0**k for k, c in enumerate(counts)) * s["n_steps"])
        now, per_level = now + a, per_level + b
        angle = re.search(r"_a(\d+)_", s["case"])  # a curve's runs: study_B_a30_o002
        key = f"{angle.group(1)} deg" if angle else "all"
        x = by_angle.setdefault(key, [0.0, 0.0])
        x[0], x[1] = x[0] + a, x[1] + b
    if not per_level:
        raise SystemExit(f"bench_curve: no finished runs with results.h5 in {out}")
    return {"multirate_bound": now / per_level, "node_steps": now,
            "multirate_bound_by_group": {k: v[0] / v[1] for k, v in sorted(by_angle.items())}}


def extrapolate(b: dict) -> dict:
    per_run = b["wall_s"] * b["workers"] / b["runs"]  # what one impact costs a worker, idle included
    documented = per_run * DOCUMENTED_RUNS / b["workers"]
    return {"documented_runs": DOCUMENTED_RUNS, "per_run_s": per_run,
            "documented_curve_min": documented / 60.0,
            "documented_curve_1p25um_min_estimate": 8.0 * documented / 60.0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--angles", default="30,90")
    ap.add_argument("--orientations", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spacing-mm", type=float, default=0.0025)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--against", default=None, help="the python of another build to measure side by side")
    ap.add_argument("--keep", default=None, help="keep the curves' folders under this directory")
    ap.add_argument("--bound-only", default=None, metavar="DIR",
                    help="print the multi-rate bound of the finished runs in DIR/cases and stop")
    args = ap.parse_args(argv)
    if args.bound_only:
        print(json.dumps({"bench": "curve-multirate-bound", "folder": args.bound_only,
                          **multirate_bound(Path(args.bound_only))}), flush=True)
        return 0
    builds = [("this", sys.executable)] + ([("against", args.against)] if args.against else [])
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_curve_"))
    results: dict = {name: [] for name, _ in builds}
    for rep in range(args.repeats):
        for name, python in builds:
            out = root / f"{name}_{rep}"
            if out.exists():
                raise SystemExit(f"bench_curve: {out} exists: give an empty --keep directory")
            wall = run_curve(python, out, args)
            b = breakdown(out, wall, args.workers)
            b.update(extrapolate(b))
            b["multirate_bound"] = multirate_bound(out)["multirate_bound"]
            b.update({"bench": "curve", "build": name, "python": python, "repeat": rep,
                      "angles": args.angles, "orientations": args.orientations, "spacing_mm": args.spacing_mm})
            results[name].append(b)
            print(json.dumps(b), flush=True)
    summary = {"bench": "curve-summary", "cpu_count": os.cpu_count()}
    walls = {name: [r["wall_s"] for r in rs] for name, rs in results.items()}
    summary["median_wall_s"] = {name: statistics.median(w) for name, w in walls.items()}
    summary["documented_curve_min"] = statistics.median(r["documented_curve_min"] for r in results["this"])
    summary["documented_curve_1p25um_min_estimate"] = statistics.median(
        r["documented_curve_1p25um_min_estimate"] for r in results["this"])
    if args.against:
        summary["speed_vs_against"] = summary["median_wall_s"]["against"] / summary["median_wall_s"]["this"]
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
