"""Time to a converged answer of the study case: uniform against graded target, in one run.

The convergence study's case (particle B, SiC, theta_i = 30 deg, 100 m/s at
30 deg on OFHC copper, a 1.4 x 0.3 mm target) is run at each surface spacing of
--spacings (coarsest first) on a uniform and on a graded target (target.grading =
graded: the spacing only in the surface zone the particle reaches). Each run is an
ordinary ``python -m erosion.run`` in its own process. One JSON line per run:
{"bench": "graded", "grading", "spacing_mm", "n", "steps", "wall_s",
"ns_per_particle_step", "crater_depth", "rebound_speed", "energy_loss", "rebound_omega"}.
The last line, {"bench": "graded-summary", ...}, gives per grading the spacing at which
one more halving changed crater_depth, rebound_speed and energy_loss by less than 5 %
and |rebound_omega| by less than 10 % (the convergence study's tolerances; null if none did), the
time to that answer (the sum of the wall times of the runs it took, the confirming one
included), their ratio, and the time per particle-step of graded over uniform at each
spacing (the graded lattice's cost per node; O(N) when the ratio stays near 1).
The summary also gives, per spacing, graded minus uniform relative to uniform for each
quantity. --set KEY=VALUE (repeatable) passes a case key to every run, after the case's own
(e.g. another study case: --set particle.shape=particle_A --set particle.material=quartz
--set impact.orientation_deg=0).
Usage: python benchmarks/bench_graded.py [--spacings 0.02 0.01 0.005] [--threads 1] [--set KEY=VALUE]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

CASE = ["--set", "particle.shape=particle_B", "--set", "particle.material=sic", "--set",
        "impact.orientation_deg=30", "--set", "target.length_mm=1.4", "--set", "target.depth_mm=0.3",
        "--set", "output.gif=false"]
QUANTITIES = {"crater_depth": 0.05, "rebound_speed": 0.05, "energy_loss": 0.05, "rebound_omega": 0.10}


def one_run(grading: str, spacing: float, threads: int, sets=()) -> dict:
    with tempfile.TemporaryDirectory() as d:
        cmd = [sys.executable, "-m", "erosion.run", "study", *CASE, "--set", f"target.spacing_mm={spacing}",
               "--set", f"target.grading={grading}", *[a for kv in sets for a in ("--set", kv)],
               "--threads", str(threads), "--out", d, "--quiet"]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        s = json.loads((Path(d) / "summary.json").read_text())
    n, steps, wall = s["n_particles"], s["n_steps"], s["wall_time_s"]
    return {"bench": "graded", "grading": grading, "spacing_mm": spacing, "n": n, "steps": steps, "wall_s": wall,
            "ns_per_particle_step": 1e9 * wall / (n * steps), **{k: s[k] for k in QUANTITIES}}


def converged_at(rows: list) -> tuple:
    """(spacing, time to it) of the first run whose quantities changed within tolerance from the previous one."""
    total = rows[0]["wall_s"] if rows else 0.0
    for a, b in zip(rows, rows[1:]):
        total += b["wall_s"]
        ok = all(abs(abs(b[k]) - abs(a[k])) <= tol * abs(b[k]) for k, tol in QUANTITIES.items())
        if ok:
            return b["spacing_mm"], total
    return None, None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spacings", type=float, nargs="+", default=[0.02, 0.01, 0.005])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    rows = {"uniform": [], "graded": []}
    for sp in args.spacings:
        for grading in ("graded", "uniform"):
            r = one_run(grading, sp, args.threads, args.set)
            rows[grading].append(r)
            print(json.dumps(r), flush=True)
    summary = {"bench": "graded-summary", "threads": args.threads, "spacings_mm": args.spacings, "set": args.set}
    for grading, rr in rows.items():
        sp, t = converged_at(rr)
        summary[f"{grading}_converged_at_mm"] = sp
        summary[f"{grading}_time_to_converged_s"] = t
    tu, tg = summary["uniform_time_to_converged_s"], summary["graded_time_to_converged_s"]
    summary["time_to_converged_uniform_over_graded"] = tu / tg if tu and tg else None
    summary["nodes_uniform_over_graded"] = {str(u["spacing_mm"]): u["n"] / g["n"]
                                            for u, g in zip(rows["uniform"], rows["graded"])}
    summary["ns_per_particle_step_graded_over_uniform"] = {
        str(u["spacing_mm"]): g["ns_per_particle_step"] / u["ns_per_particle_step"]
        for u, g in zip(rows["uniform"], rows["graded"])}
    # graded against uniform at the same spacing: (graded - uniform) / |uniform| per quantity
    summary["graded_minus_uniform_relative"] = {
        str(u["spacing_mm"]): {k: (g[k] - u[k]) / abs(u[k]) if u[k] else None for k in QUANTITIES}
        for u, g in zip(rows["uniform"], rows["graded"])}
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
