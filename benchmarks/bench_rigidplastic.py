"""Time per rigid-plastic case against an SPH case of the same sweep, measured in one run.

The sweep is the study's particle B at 100 m/s and 30 deg (the built-in case
``study``), orientations -180..150 step 30 (``--orientations``). Each
rigid-plastic case (set-up, integration, summary; no files) prints one JSON
line {"bench": "rigid-plastic", "orientation_deg", "wall_s", "cpu_s",
"n_steps", "n_rejected"}; then one SPH case of the same sweep (orientation
``--sph-orientation``, the study's spacing or ``--spacing-mm``, 1 thread, no
figures) prints {"bench": "sph", ...}; the last line {"bench":
"rigid-plastic-summary", ...} gives the median time per rigid-plastic case
and the ratio SPH / rigid-plastic, in wall and in CPU seconds (on a shared
machine the CPU ratio is the steadier one).
Usage: python benchmarks/bench_rigidplastic.py [--orientations -180:180:30] [--sph-orientation 30]
       [--spacing-mm 0.02] [--rtol 1e-6]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time

from erosion import case as casemod
from erosion import impact, rigidplastic
from erosion.sweep import parse_values


def base_case(rtol: float, spacing_mm: float | None) -> dict:
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic", "rigid_plastic.rtol": rtol}.items():
        c = casemod.apply_set(c, k, v)
    if spacing_mm:
        c = casemod.apply_set(c, "target.spacing_mm", spacing_mm)
    return c


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--orientations", default="-180:180:30")
    p.add_argument("--sph-orientation", type=float, default=30.0)
    p.add_argument("--spacing-mm", type=float, default=None, help="SPH node spacing (default: the study's)")
    p.add_argument("--rtol", type=float, default=1e-6)
    a = p.parse_args(argv)
    c = base_case(a.rtol, a.spacing_mm)
    walls, cpus = [], []
    for th in parse_values("orientation", a.orientations):
        cc = casemod.apply_set(c, "impact.orientation_deg", float(th))
        t0, c0 = time.perf_counter(), time.process_time()
        s = rigidplastic.setup(cc)
        r = rigidplastic.run(s)
        rigidplastic.summary(s, r)
        w, u = time.perf_counter() - t0, time.process_time() - c0
        walls.append(w)
        cpus.append(u)
        print(json.dumps({"bench": "rigid-plastic", "orientation_deg": th, "wall_s": w, "cpu_s": u,
                          "n_steps": r.n_steps, "n_rejected": r.n_rejected}), flush=True)
    cc = casemod.apply_set(c, "impact.orientation_deg", a.sph_orientation)
    cc["output"]["gif"] = None
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        s = impact.run_impact(cc, d, quiet=True, threads=1)
        w, u = time.perf_counter() - t0, time.process_time() - c0
    print(json.dumps({"bench": "sph", "orientation_deg": a.sph_orientation, "spacing_mm": cc["target"]["spacing_mm"],
                      "n": s["n_particles"], "steps": s["n_steps"], "threads": 1, "wall_s": w, "cpu_s": u}),
          flush=True)
    mw, mc = statistics.median(walls), statistics.median(cpus)
    print(json.dumps({"bench": "rigid-plastic-summary", "cases": len(walls), "rtol": a.rtol,
                      "median_wall_s": mw, "median_cpu_s": mc, "sph_wall_s": w, "sph_cpu_s": u,
                      "ratio_sph_over_rp_wall": w / mw, "ratio_sph_over_rp_cpu": u / mc}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
