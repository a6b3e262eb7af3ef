"""Time per step of the total-Lagrangian SPH bar by its three backends, side by side in one run.

The bar is erosion_verification.tlsph's plain bar (no notches, the middle band
30 K warmer, smooth "mapped" lattice) at the spacing ``--spacing-mm``, run for
``--steps`` steps from rest, by the backends "fused" (each step two calls of the
core, sph_tlsph's tl_step_forces and tl_step_update; at 1 thread and at
``--threads``), "fortran" (the compiled pair sums, the material law febar.MaterialPoints)
and "numpy" (``--no-numpy`` leaves it out). The variants take turns,
``--repeats`` times. Each run prints one JSON line {"bench": "tlsph",
"backend", "threads", "spacing_mm", "particles", "pairs", "steps", "wall_s",
"cpu_s", "ms_per_step", "internal_energy_J_per_m" (the same to round-off in
every variant: a check that they ran the same bar)}; the last line
{"bench": "tlsph-summary", ...} gives each variant's median ms per step and the
ratios of the medians to the fused step's at 1 thread (wall and CPU). On a
shared machine quote the medians and say what else was running.
Usage: python benchmarks/bench_tlsph.py [--spacing-mm 0.0125] [--steps 300] [--repeats 3] [--threads 2]
       [--no-numpy]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from erosion.model import materials
from erosion_verification import tlsph


def one(d_mm: float, steps: int, backend: str, threads: int) -> dict:
    # about that many steps: the first step's dt, from the initial sound speeds (the steps that run
    # are counted, and the time per step is from them)
    m = materials.target("ofhc-copper")
    cl = math.sqrt(m["c0"] ** 2 + 4.0 * m["shear_modulus"] / (3.0 * m["rho0"]))
    dt = 0.3 * d_mm * 1e-3 / (cl * math.sqrt(1.0 + tlsph.ALPHA))
    t0, c0 = time.perf_counter(), time.process_time()
    r = tlsph.run_tl_bar(d_mm * 1e-3, max_time=dt * steps, notch_radius=0.0, warm_k=30.0, notch="mapped",
                         backend=backend, threads=threads, until="time")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"bench": "tlsph", "backend": backend, "threads": threads, "spacing_mm": d_mm, "particles": r["nodes"],
            "pairs": r["pairs"], "steps": r["steps"], "wall_s": wall, "cpu_s": cpu,
            "ms_per_step": 1e3 * wall / r["steps"], "internal_energy_J_per_m": r["energy"]["internal"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--spacing-mm", type=float, default=0.0125)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=2, help="the fused step's second thread count")
    p.add_argument("--no-numpy", action="store_true", help="leave the numpy backend out")
    a = p.parse_args(argv)
    variants = [("fused", 1), ("fused", a.threads), ("fortran", 1)] + ([] if a.no_numpy else [("numpy", 1)])
    variants = list(dict.fromkeys(variants))
    runs = {v: [] for v in variants}
    for _ in range(a.repeats):
        for backend, th in variants:
            r = one(a.spacing_mm, a.steps, backend, th)
            runs[(backend, th)].append(r)
            print(json.dumps(r), flush=True)
    med = {v: statistics.median(r["ms_per_step"] for r in rs) for v, rs in runs.items()}
    cpu = {v: statistics.median(1e3 * r["cpu_s"] / r["steps"] for r in rs) for v, rs in runs.items()}
    base = ("fused", 1)
    out = {"bench": "tlsph-summary", "spacing_mm": a.spacing_mm, "steps": a.steps, "repeats": a.repeats,
           "particles": runs[base][0]["particles"], "pairs": runs[base][0]["pairs"]}
    for (backend, th) in variants:
        key = f"{backend}_{th}t"
        out[f"{key}_ms_per_step"] = med[(backend, th)]
        out[f"{key}_cpu_ms_per_step"] = cpu[(backend, th)]
        out[f"{key}_over_fused_1t"] = med[(backend, th)] / med[base]
        out[f"{key}_cpu_over_fused_1t"] = cpu[(backend, th)] / cpu[base]
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
