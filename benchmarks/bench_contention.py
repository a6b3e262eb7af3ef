"""A 2-thread impact run beside other CPU-bound jobs, with libgomp's wait policy set in different ways.

Each measurement runs in its own process (so that libgomp reads its environment
afresh) and prints one JSON line: {"bench": "contention", "variant", "env",
"hogs", "threads", "n", "steps", "wall_s": [...], "median_s",
"particle_steps_per_s"}. A hog is a separate single-threaded busy loop
(another CPU-bound job). A last line {"bench": "contention-summary", ...}
gives, per variant, the median quiet time over libgomp's ("quiet_ratio": the
cost on a quiet machine), and per number of hogs the time over the fair share
("fair_ratio": the fastest quiet time of all variants x max(1, (threads + hogs)
/ cores), what the run would take if the cores were shared out evenly).

Variants (tokens joined by commas, e.g. "spin=300000,fixed"): "libgomp" (neither
OMP_WAIT_POLICY nor GOMP_SPINCOUNT set, and the program's own defaults switched
off with EROSION_OMP_DEFAULTS=0: libgomp's spin count and a fixed team),
"program" (what erosion does when the user sets nothing: erosion/core/ompenv.py and
erosion/core/sharing.py), "passive" (OMP_WAIT_POLICY=passive), "active"
(OMP_WAIT_POLICY=active), "spin=N" (GOMP_SPINCOUNT=N) and "fixed" (the team
does not follow the load: EROSION_ADAPT_THREADS=0).

The steps timed start at the first contact of the default case's rhombus; they
run in calls of 50 steps, as the impact driver makes them (erosion/impact/driver.py),
so that the team can follow the load between calls.
With --late the hogs start when the run reaches its first contact, after the core
was loaded (a job that starts while a run is going).
Usage: python benchmarks/bench_contention.py [--spacing 0.1] [--steps 300] [--hogs 0 1 2]
       [--variants libgomp program passive spin=10000] [--repeats 2] [--late]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

CHILD = r"""
import json, subprocess, sys, time
from erosion import case
from erosion.core import ompenv, sharing
from erosion.impact import driver as impact
from erosion.model import solid
sp, steps, repeats, late = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
c = case.apply_sets(case.load("default"), {"target.spacing_mm": sp, "target.grading": "uniform"})
walls, teams = [], []
for r in range(repeats):
    s = impact.setup(c)
    while True:  # fly to the first contact, untimed
        h = solid.advance(s.cfg, s.state, 20, body=s.body, box=s.box)
        if h[-1, 11] > 0:
            break
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(late)]
    t0 = time.perf_counter()
    done = 0
    while done < steps:
        k = min(50, steps - done)
        solid.advance(s.cfg, s.state, k, body=s.body, box=s.box)
        done += k
    walls.append(time.perf_counter() - t0)
    for p in hogs:
        p.kill()
        p.wait()
    g = sharing.governor()
    teams.append(None if g is None or g.team is None else g.team)
print(json.dumps({"n": s.state.n, "walls": walls, "teams": teams, "spin": ompenv.choice}))
"""

HOG = "while True:\n    pass\n"
WAIT_VARS = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "EROSION_OMP_DEFAULTS", "EROSION_ADAPT_THREADS")


def variant_env(name: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in WAIT_VARS}
    for tok in name.split(","):
        if tok == "libgomp":
            env["EROSION_OMP_DEFAULTS"] = "0"
        elif tok == "passive":
            env["OMP_WAIT_POLICY"] = "passive"
        elif tok == "active":
            env["OMP_WAIT_POLICY"] = "active"
        elif tok.startswith("spin="):
            env["GOMP_SPINCOUNT"] = tok.split("=", 1)[1]
        elif tok == "fixed":
            env["EROSION_ADAPT_THREADS"] = "0"
        elif tok != "program":
            raise SystemExit(f"unknown variant {name!r} (tokens: libgomp, program, passive, active, spin=N, fixed)")
    return env


def measure(variant, hogs, args):
    """hogs > 0: started before the run; with --late, started by the run at its first contact."""
    procs = [] if args.late else [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(hogs)]
    try:
        time.sleep(0.2)
        env = {**variant_env(variant), "OMP_NUM_THREADS": str(args.threads)}
        out = subprocess.run([sys.executable, "-c", CHILD, str(args.spacing), str(args.steps), str(args.repeats),
                              str(hogs if args.late else 0)],
                             env=env, capture_output=True, text=True, check=True).stdout
    finally:
        for p in procs:
            p.kill()
            p.wait()
    r = json.loads(out.strip().splitlines()[-1])
    med = statistics.median(r["walls"])
    env = {k: v for k, v in variant_env(variant).items() if k in WAIT_VARS}
    return {"bench": "contention", "variant": variant, "env": env, "hogs": hogs, "threads": args.threads,
            "n": r["n"], "steps": args.steps, "wall_s": r["walls"], "median_s": med, "teams": r["teams"], "spin": r["spin"], "late": args.late,
            "particle_steps_per_s": r["n"] * args.steps / med}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spacing", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--hogs", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=["libgomp", "program", "passive", "spin=10000"])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--late", action="store_true",
                    help="the hogs start at the run's first contact, after the core was loaded (use more --steps)")
    args = ap.parse_args()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    rows = []
    for hogs in args.hogs:  # variants side by side at each load
        for v in args.variants:
            rows.append(measure(v, hogs, args))
            print(json.dumps(rows[-1]), flush=True)
    def med(variant, hogs):  # a variant named twice (interleaved, against drift) pools its times
        return statistics.median([w for r in rows if r["variant"] == variant and r["hogs"] == hogs for w in r["wall_s"]])

    quiet = {r["variant"]: med(r["variant"], 0) for r in rows if r["hogs"] == 0}
    summary = {"bench": "contention-summary", "cores": cores, "threads": args.threads, "late": args.late,
               "note": "other jobs may share the machine: the hogs come on top of them"}
    base = quiet.get("libgomp") or quiet.get("program")
    if base:
        summary["quiet_ratio"] = {v: round(t / base, 3) for v, t in quiet.items()}
    fair = {}
    if quiet:
        best = min(quiet.values())
        for r in rows:
            if r["hogs"]:
                share = best * max(1.0, (args.threads + r["hogs"]) / cores)
                fair.setdefault(r["variant"], {})[str(r["hogs"])] = round(med(r["variant"], r["hogs"]) / share, 2)
    summary["fair_ratio"] = fair
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
