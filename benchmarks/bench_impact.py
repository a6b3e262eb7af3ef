"""Throughput of the solid core on the 2D impact case (the default case's set-up).

Each measurement runs in its own process (for its own peak memory) and prints
one JSON line: {"bench": "impact", "spacing_mm", "n", "steps", "threads",
"neighbours_per_particle", "wall_s": [...], "median_s", "particle_steps_per_s",
"ns_per_particle_step", "peak_rss_mb", "bytes_per_particle"}.

The steps measured start at the first contact of the default rhombus (85 m/s,
50 deg) on OFHC copper, so contact, plasticity and the rigid body are all in.
A last line {"bench": "impact-summary", ...} gives the ratios measured in this
run: the speed-up of the most threads over 1 per spacing, and the time per
particle-step of each spacing over the coarsest one's (O(N): 16x the
particles from 0.2 to 0.05 mm). --memory adds a run at 0.028 mm (about
100,000 nodes) for the peak memory per particle of the core's step, and
"memory_full_run": a whole impact run there (frames, checkpoints, results.h5;
no figures), cut to 3.2 us so that its 40 frames come in about 1,500 steps.
--against PYTHON measures the same steps with another build (the python of
another venv with erosion installed, e.g. the previous commit's) in the same
run, alternating the two builds measurement by measurement, and adds
"against_median_s" and "speed_vs_against" (the other build's median time over
this one's: > 1 is faster) to each row and "speed_vs_against" to the summary.
--compare-rates measures instead the two flow stress rules (numerics.flow_stress_rate =
previous and implicit) alternately on the same steps and prints "implicit_over_previous":
what the consistent rule costs.
Usage: python benchmarks/bench_impact.py [--spacings 0.2 0.1 0.05] [--threads 1 2]
       [--steps 200] [--repeats 5] [--memory] [--against OTHER/bin/python] [--compare-rates]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

CHILD = r"""
import json, resource, sys, time
import numpy as np
from erosion import case, core
try:
    from erosion.impact import driver as impact
    from erosion.model import solid
except ImportError:  # a build from before the subpackages (--against)
    from erosion import impact, solid
sp, steps, repeats = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
c = case.apply_sets(case.load("default"), {"target.spacing_mm": sp, "target.grading": "uniform"})
if len(sys.argv) > 4:
    c = case.apply_set(c, "numerics.flow_stress_rate", sys.argv[4])
walls = []
for r in range(repeats):
    s = impact.setup(c)
    # fly to first contact without timing, then time `steps` steps in contact
    while True:
        h = solid.advance(s.cfg, s.state, 20, body=s.body, box=s.box)
        if h[-1, solid.HIST_NAMES.index("contacts")] > 0:  # by name: old builds too (--against)
            break
    t0 = time.perf_counter()
    solid.advance(s.cfg, s.state, steps, body=s.body, box=s.box)
    walls.append(time.perf_counter() - t0)
n = s.state.n
pairs = len(core.neighbour_pairs(s.state.x, s.state.h, 2.0, "cells"))
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"n": n, "walls": walls, "pairs": pairs, "rss_mb": rss}))
"""

# A whole impact run (python -m erosion.run's path: frames, checkpoints, results.h5; no
# figures) at about 100,000 nodes, cut to 3.2 us so that its 40 frames come in ~1,500 steps.
FULL_RUN = r"""
import json, resource, sys, tempfile, time
from erosion import case
try:
    from erosion.impact import driver as impact
    from erosion.model import solid
except ImportError:  # a build from before the subpackages (--against)
    from erosion import impact, solid
c = case.apply_sets(case.load("default"), {"target.spacing_mm": 0.028, "target.grading": "uniform"})
c = case.apply_set(c, "numerics.t_end", 3.2e-6)
c["output"]["gif"] = None
with tempfile.TemporaryDirectory() as d:
    t0 = time.perf_counter()
    s = impact.run_impact(c, d, quiet=True)
    wall = time.perf_counter() - t0
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"n": s["n_particles"], "steps": s["n_steps"], "frames": c["output"]["frames"], "wall_s": wall,
                  "rss_mb": rss}))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spacings", type=float, nargs="+", default=[0.2, 0.1, 0.05])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--memory", action="store_true", help="add a run at 0.028 mm (~100k nodes), 2 repeats")
    ap.add_argument("--against", metavar="PYTHON", help="another build's python: measured alternately, same steps")
    ap.add_argument("--compare-rates", action="store_true",
                    help="measure the flow stress rules previous and implicit alternately, same steps")
    args = ap.parse_args(argv)
    if args.compare_rates:
        return compare_rates(args)
    rows = []
    for sp in args.spacings:
        for nt in args.threads:
            env = dict(os.environ, OMP_NUM_THREADS=str(nt))

            def child(python, repeats):
                r = subprocess.run([python, "-c", CHILD, str(sp), str(args.steps), str(repeats)],
                                   capture_output=True, text=True, env=env, check=True)
                return json.loads(r.stdout.strip().splitlines()[-1])

            if args.against:  # one measurement at a time, alternating, so that load changes hit both
                d, other = {"walls": []}, []
                for _ in range(args.repeats):
                    d1 = child(sys.executable, 1)
                    other += child(args.against, 1)["walls"]
                    d = {**d1, "walls": d["walls"] + d1["walls"]}
            else:
                d = child(sys.executable, args.repeats)
            med = statistics.median(d["walls"])
            n = d["n"]
            row = {"bench": "impact", "spacing_mm": sp, "n": n, "steps": args.steps, "threads": nt,
                   "neighbours_per_particle": 2 * d["pairs"] / n,
                   "wall_s": [round(w, 5) for w in d["walls"]], "median_s": med,
                   "particle_steps_per_s": n * args.steps / med,
                   "ns_per_particle_step": 1e9 * med / (n * args.steps),
                   "peak_rss_mb": d["rss_mb"], "bytes_per_particle": d["rss_mb"] * 2**20 / n}
            if args.against:
                row["against_median_s"] = statistics.median(other)
                row["against_wall_s"] = [round(w, 5) for w in other]
                row["speed_vs_against"] = row["against_median_s"] / med
            rows.append(row)
            print(json.dumps(row), flush=True)
    summary = {"bench": "impact-summary", "speedup_vs_1_thread": {}, "ns_per_particle_step_vs_coarsest": {}}
    key = {(r["spacing_mm"], r["threads"]): r for r in rows}
    if args.against:
        summary["against"] = args.against
        summary["speed_vs_against"] = {f"{r['spacing_mm']}mm_{r['threads']}threads": r["speed_vs_against"]
                                       for r in rows}
    tmax = max(args.threads)
    for sp in args.spacings:
        if (sp, 1) in key and tmax > 1:
            summary["speedup_vs_1_thread"][f"{sp}mm_{tmax}threads"] = (key[(sp, 1)]["median_s"]
                                                                        / key[(sp, tmax)]["median_s"])
    coarse = args.spacings[0]
    for nt in args.threads:
        for sp in args.spacings[1:]:
            summary["ns_per_particle_step_vs_coarsest"][f"{sp}mm_vs_{coarse}mm_{nt}threads"] = (
                key[(sp, nt)]["ns_per_particle_step"] / key[(coarse, nt)]["ns_per_particle_step"])
    if args.memory:
        env = dict(os.environ, OMP_NUM_THREADS=str(tmax))
        r = subprocess.run([sys.executable, "-c", CHILD, "0.028", "50", "2"], capture_output=True, text=True,
                           env=env, check=True)
        d = json.loads(r.stdout.strip().splitlines()[-1])
        med = statistics.median(d["walls"])
        summary["memory"] = {"n": d["n"], "threads": tmax, "peak_rss_mb": d["rss_mb"],
                             "bytes_per_particle": d["rss_mb"] * 2**20 / d["n"],
                             "particle_steps_per_s": d["n"] * 50 / med}
        r = subprocess.run([sys.executable, "-c", FULL_RUN], capture_output=True, text=True, env=env, check=True)
        d = json.loads(r.stdout.strip().splitlines()[-1])
        summary["memory_full_run"] = {"n": d["n"], "steps": d["steps"], "frames": d["frames"], "threads": tmax,
                                      "wall_s": d["wall_s"], "peak_rss_mb": d["rss_mb"],
                                      "bytes_per_particle": d["rss_mb"] * 2**20 / d["n"]}
    print(json.dumps(summary), flush=True)


def compare_rates(args):
    """numerics.flow_stress_rate = previous and implicit, one measurement at a time,
    alternating, so that load changes hit both: a row per spacing and thread count with each
    rule's median and the ratio implicit / previous (the consistent rule's cost)."""
    rows = []
    for sp in args.spacings:
        for nt in args.threads:
            env = dict(os.environ, OMP_NUM_THREADS=str(nt))
            walls = {"previous": [], "implicit": []}
            n = None
            for _ in range(args.repeats):
                for rule in walls:
                    r = subprocess.run([sys.executable, "-c", CHILD, str(sp), str(args.steps), "1", rule],
                                       capture_output=True, text=True, env=env, check=True)
                    d = json.loads(r.stdout.strip().splitlines()[-1])
                    walls[rule] += d["walls"]
                    n = d["n"]
            med = {rule: statistics.median(w) for rule, w in walls.items()}
            row = {"bench": "impact-flow-stress-rate", "spacing_mm": sp, "n": n, "steps": args.steps, "threads": nt,
                   "wall_s": {rule: [round(x, 5) for x in w] for rule, w in walls.items()}, "median_s": med,
                   "particle_steps_per_s": {rule: n * args.steps / m for rule, m in med.items()},
                   "implicit_over_previous": med["implicit"] / med["previous"]}
            rows.append(row)
            print(json.dumps(row), flush=True)
    print(json.dumps({"bench": "impact-flow-stress-rate-summary",
                      "implicit_over_previous": {f"{r['spacing_mm']}mm_{r['threads']}threads":
                                                 r["implicit_over_previous"] for r in rows}}), flush=True)


if __name__ == "__main__":
    main()
