"""Cost of the fluid core: the book's shock tube scaled in N, and the shear cavity.

Each measurement runs in its own process (for its own peak memory, and with
OMP_NUM_THREADS set before the core starts) and prints one JSON line:
  {"bench": "shocktube"|"cavity", "n", "steps", "threads", "nnps" (1 direct search,
   2 cell list), "neighbours_per_particle", "wall_s": [...], "median_s",
   "ms_per_step", "particle_steps_per_s", "ns_per_particle_step", "peak_rss_mb",
   "bytes_per_particle", "book_ms_per_step"}
and a last line {"bench": "fluid-summary", ...}: the speed-up of the most threads
over 1 and the ratio to the book's time per step, per case, from this run.

Usage: python benchmarks/bench_fluid.py [--repeats 5] [--threads 1 2] [--quick]
The book's code on the project machine (its own timings, measured once):
0.26 ms/step at N=400 and 837 ms/step at N=25600 (direct search), 16 ms/step at
N=25600 with its linked list and an enlarged grid cap; cavity 4.7 ms/step.
This is a benchmark, not a test (it is outside tests/, pytest's testpaths).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

# The book's times per step on this machine, keyed by (case, N, nnps): its direct search
# (nnps 1), and for the N = 25,600 shock tube its linked list with the grid cap enlarged
# (compared with our cell list, nnps 2). Its direct search at N = 25,600 took 837 ms/step
# (BOOK_DIRECT_25600; ours is not run there: O(N^2)), set against our cell list in the summary.
BOOK_MS_PER_STEP = {("shocktube", 400, 1): 0.26, ("shocktube", 25600, 2): 16.0, ("cavity", 1920, 1): 4.7}
BOOK_DIRECT_25600 = 837.0

CHILD = r"""
import json, resource, sys, time
from erosion import core
from erosion.book import cases as bookcases, fluid
bench, scale, nnps, steps, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
walls = []
for _ in range(repeats):
    case = bookcases.shock_tube(book=False, n_scale=scale) if bench == "shocktube" else bookcases.shear_cavity(book=False)
    case.config.nnps = nnps
    fluid.advance(case.config, case.state, case.dt, 1)  # warm-up (allocations, first step)
    t0 = time.perf_counter()
    fluid.advance(case.config, case.state, case.dt, steps)
    walls.append(time.perf_counter() - t0)
pairs = len(core.neighbour_pairs(case.state.x, case.state.h, 2.0, "cells"))
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"n": case.state.n, "walls": walls, "pairs": pairs, "rss_mb": rss, "threads": core.threads()}))
"""


def measure(bench: str, scale: int, nnps: int, steps: int, repeats: int, threads: int) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    r = subprocess.run([sys.executable, "-c", CHILD, bench, str(scale), str(nnps), str(steps), str(repeats)],
                       capture_output=True, text=True, env=env, check=True)
    d = json.loads(r.stdout.strip().splitlines()[-1])
    med = statistics.median(d["walls"])
    n = d["n"]
    return {"bench": bench, "n": n, "steps": steps, "threads": d["threads"], "nnps": nnps,
            "neighbours_per_particle": 2 * d["pairs"] / n,
            "wall_s": [round(w, 6) for w in d["walls"]], "median_s": med,
            "ms_per_step": 1e3 * med / steps, "particle_steps_per_s": n * steps / med,
            "ns_per_particle_step": 1e9 * med / (steps * n),
            "peak_rss_mb": d["rss_mb"], "bytes_per_particle": d["rss_mb"] * 2**20 / n,
            "book_ms_per_step": BOOK_MS_PER_STEP.get((bench, n, nnps))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sizes (a smoke run)")
    args = ap.parse_args(argv)
    scales = [1, 4, 16, 64] if not args.quick else [1, 4]
    repeats = 1 if args.quick else args.repeats
    runs = [("shocktube", s, 2, 40) for s in scales]
    runs += [("shocktube", 1, 1, 40), ("shocktube", 4, 1, 40), ("cavity", 1, 1, 100), ("cavity", 1, 2, 100)]
    rows = []
    for nt in args.threads:
        for bench, scale, nnps, steps in runs:
            row = measure(bench, scale, nnps, steps, repeats, nt)
            rows.append(row)
            print(json.dumps(row), flush=True)
    tmax = max(args.threads)
    key = {(r["bench"], r["n"], r["nnps"], r["threads"]): r for r in rows}
    summary = {"bench": "fluid-summary", "speedup_vs_1_thread": {}, "book_over_erosion": {}}
    for (bench, n, nnps, nt), r in key.items():
        name = f"{bench}_n{n}_nnps{nnps}"
        if nt == tmax and tmax > 1 and (bench, n, nnps, 1) in key:
            summary["speedup_vs_1_thread"][f"{name}_{tmax}threads"] = key[(bench, n, nnps, 1)]["median_s"] / r["median_s"]
        if r["book_ms_per_step"]:
            summary["book_over_erosion"][f"{name}_{nt}threads"] = r["book_ms_per_step"] / r["ms_per_step"]
        if (bench, n, nnps) == ("shocktube", 25600, 2):
            summary["book_over_erosion"][f"shocktube_n25600_book_direct_vs_our_nnps2_{nt}threads"] = (
                BOOK_DIRECT_25600 / r["ms_per_step"])
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
