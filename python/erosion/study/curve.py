"""The erosion curve: the erosion ratio against the impact angle, averaged over the
orientations that grains arrive with, with 95 % intervals.

    python -m erosion.curve --particle B --angles 15,20,30,45,60,75,90 --orientations 24 --out runs/curve

For each particle, model and impact angle the case (default ``study``) runs
``--orientations`` N times. The initial orientations are a stratified sample of the
full turn: run k of N draws its orientation uniformly in [-180 + 360 k / N,
-180 + 360 (k + 1) / N) deg; each run's impact point and speed are also perturbed by the
case's ``[ensemble]`` amplitudes (erosion.study.ensemble). All draws come from the
``--seed``. The impacting vertex starts at ``impact.x_mm cos(alpha) / cos(alpha_case)``,
so that at every angle the crater lies where it lies at the case's own angle (at 90 deg
under the target's centre).

Per particle, model and angle the curve gives the mean of each result over the runs
with its 95 % interval (Student's t), and the probabilities of each mechanism, of the
backward sense of rotation and of a chip shed, with Wilson intervals
(erosion.study.ensemble.summarise). From the curve: the angle of the maximum and
E(90) / E(max), with percentile-bootstrap intervals (each angle's runs resampled).

Files in OUT: ``curve.csv`` (a row per particle, model and angle), ``curve.json`` (the
settings, the derived quantities, the cost), ``curve.png``, the SPH runs as a study
(``sweep.csv``, ``cases/``: the runs, resumable: a run whose results are there is kept)
and the rigid-plastic runs in ``rigid_plastic_runs.csv``.
"""

from __future__ import annotations

import argparse
import csv
import io as _io
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import case as casemod
from ..errors import EXIT_MACHINE, MachineError
from ..io.faults import machine_error
from ..io import files as io
from ..sets import parse_sets
from . import ensemble, stats
from . import sweep as sweepmod

DEFAULT_ANGLES = (15.0, 20.0, 30.0, 45.0, 60.0, 75.0, 90.0)
MODELS = ("sph", "rigid-plastic", "both")
MAX_RUNS = 1_000_000
#: the key columns of curve.csv, then the statistics of erosion.study.ensemble.summarise
HEAD = ("particle", "model", "angle_deg", "n", "n_failed", "erosion_ratio_mean", "erosion_ratio_ci_low",
        "erosion_ratio_ci_high", "erosion_ratio_sd")


class CurveError(ValueError):
    """A bad curve argument (reported without a traceback)."""


@dataclass
class Curve:
    """The result of ``erosion.curve``: ``rows`` (curve.csv as dicts: a row per particle,
    model and angle), ``summary`` (curve.json) and ``dir``."""

    dir: Path
    rows: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    def select(self, particle: str, model: str = "sph") -> list:
        """The rows of one particle and model, by angle."""
        return sorted((r for r in self.rows if r["particle"] == particle and r["model"] == model),
                      key=lambda r: r["angle_deg"])


# ---------------------------------------------------------------- the runs
def check_arguments(particles, angles, orientations: int, model: str) -> None:
    if model not in MODELS:
        raise CurveError(f"--model {model!r}: allowed values are {', '.join(MODELS)}")
    if not particles:
        raise CurveError("--particle: no particle given (A, B, C or a shape name)")
    if not angles:
        raise CurveError("--angles: no angle given")
    for a in angles:
        if not (isinstance(a, (int, float)) and math.isfinite(a) and 0 < a <= 90):
            raise CurveError(f"--angles: {a!r} is not an impact angle; each must be in (0, 90] deg")
    if len(set(angles)) != len(angles):
        raise CurveError(f"--angles: {', '.join(str(a) for a in angles)} repeats an angle")
    if not isinstance(orientations, int) or isinstance(orientations, bool) or orientations < 1:
        raise CurveError(f"--orientations {orientations!r}: must be a whole number >= 1")


def build_runs(base: dict, particles, angles, orientations: int, sets: dict | None = None, seed: int = 0) -> list:
    """The runs of a curve as study cases: case_id numbers a (particle, angle), realisation
    the run k of its N orientations."""
    sets = dict(sets or {})
    out, gid = [], 0
    base_angle = float(base["impact"]["angle_deg"])
    for p in particles:
        for a in angles:
            try:
                c = casemod.apply_sets(base, {**sets, **sweepmod._particle_sets(str(p))})
                x0 = c["impact"]["x_mm"] * math.cos(math.radians(a)) / math.cos(math.radians(base_angle))
                c = casemod.apply_sets(c, {"impact.angle_deg": float(a), "impact.x_mm": x0})
            except casemod.CaseError as exc:
                raise CurveError(f"--particle {p}, angle {a}: {exc} (particles: A, B, C or a shape name)") from None
            key = ensemble.key_of("curve", str(p), float(a))
            nominal = {"angle_deg": float(a), "speed": c["impact"]["speed"]}
            for k in range(orientations):
                rng = ensemble.generator(seed, key, k)
                theta = -180.0 + 360.0 * (k + float(rng.uniform(0.0, 1.0))) / orientations
                ck = casemod.apply_sets(c, {"impact.orientation_deg": theta})
                ck = casemod.apply_sets(ck, ensemble.perturbations(ck, rng, orientation=False))
                ck["name"] = f"{base['name']}_{p}_a{sweepmod._label_value(_short(a))}_o{k:03d}"
                label = f"{p}_a{sweepmod._label_value(_short(a))}_o{k:03d}"
                values = {"particle": str(p), "impact.angle_deg": float(a)}
                out.append(sweepmod.StudyCase(gid, label, values, ck, realisation=k, nominal=nominal))
            gid += 1
    return out


def _short(a: float):
    return int(a) if float(a) == int(a) else a


def run_rigid_plastic(runs: list, quiet: bool = True) -> list:
    """The rigid-plastic runs, here one after the other (about 10 ms each); their summaries
    are rows of the table (no folders)."""
    from ..rigidplastic import model as rigidplastic

    rows, t0 = [], time.perf_counter()
    prog = sweepmod.StudyProgress(len(runs), quiet)
    for i, sc in enumerate(runs):
        try:
            s = rigidplastic.summary(st := rigidplastic.setup(sc.case), rigidplastic.run(st))
            s["status"] = "done"
        except Exception as exc:  # noqa: BLE001 - a run's failure is data
            s = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        rows.append(sweepmod.row(sc, s, "rigid-plastic"))
        if s["status"] == "done":
            prog.done += 1
        else:
            prog.failed += 1
        if not quiet and (time.perf_counter() - t0 > 10 or i + 1 == len(runs)):
            prog.update()
            t0 = time.perf_counter()
    return rows


# ---------------------------------------------------------------- the curve from the runs
def particle_of(r: dict) -> str:
    """The particle as the curve was given it (A, B, C or a shape): its runs' label is
    PARTICLE_aANGLE_oK."""
    return str(r["label"]).rsplit("_a", 1)[0]


def curve_rows(rows: list) -> list:
    """curve.csv's rows: the statistics of each (particle, model, angle) group of runs."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((particle_of(r), r["model"], float(r.get("nominal_angle_deg", r["angle_deg"]))),
                          []).append(r)
    out = []
    for (p, m, a), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] != "sph", kv[0][2])):
        rec = {"particle": p, "model": m, "angle_deg": a}
        rec.update(ensemble.summarise(rs))
        rec["wall_time_s_mean"] = stats.mean_ci([r.get("wall_time_s", math.nan) for r in rs
                                                 if r.get("status") == "done"])["mean"]
        out.append(rec)
    return out


def derived(rows: list, runs: list, seed: int = 0, n_resamples: int = 2000) -> list:
    """For each particle, model and erosion measure: the angle of the maximum and
    E(90) / E(max) (where 90 deg is on the curve), each with its bootstrap interval."""
    out = []
    keys = sorted({(r["particle"], r["model"]) for r in rows}, key=lambda k: (k[0], k[1] != "sph"))
    for p, m in keys:
        for q in ("erosion_ratio", "erosion_ratio_removed"):
            by_angle = {}
            for r in runs:
                if particle_of(r) == p and r["model"] == m and r.get("status") == "done":
                    by_angle.setdefault(float(r.get("nominal_angle_deg", r["angle_deg"])), []).append(
                        ensemble._num(r.get(q)))
            angles = sorted(by_angle)
            samples = [np.asarray(by_angle[a]) for a in angles]
            if not angles or not all(np.isfinite(s).any() for s in samples):
                continue
            rec = {"particle": p, "model": m, "measure": q,
                   "angle_of_maximum_deg": stats.bootstrap_curve(angles, samples, stats.angle_of_maximum,
                                                                 n_resamples, seed)}
            if any(math.isclose(a, 90.0) for a in angles):
                rec["e90_over_emax"] = stats.bootstrap_curve(angles, samples, stats.ratio_to_maximum(90.0),
                                                             n_resamples, seed)
            out.append(rec)
    return out


def write_csv(path: Path, rows: list, head=HEAD) -> None:
    cols = list(dict.fromkeys([*head, *(k for r in rows for k in r)]))
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for r in rows:
        w.writerow([sweepmod._fmt(r.get(c, "")) for c in cols])
    io.write_text(path, buf.getvalue())


# ---------------------------------------------------------------- the whole
def run_curve(base: dict, particles, angles, orientations: int, model: str = "sph", sets: dict | None = None,
              out=None, workers: int | None = None, threads: int = 1, scheduler: str | None = None, seed: int = 0,
              quiet: bool = False, figures: bool = True) -> Curve:
    check_arguments(list(particles), list(angles), orientations, model)
    out = Path(out) if out is not None else Path("runs") / f"curve-{base['name']}"
    runs = build_runs(base, particles, angles, orientations, sets, seed)
    if len(runs) > MAX_RUNS:
        raise CurveError(f"the curve has {len(runs):,} runs per model, more than {MAX_RUNS:,}")
    t0 = time.perf_counter()
    cost = {}
    rows = []
    out.mkdir(parents=True, exist_ok=True)
    if model in ("rigid-plastic", "both"):
        t = time.perf_counter()
        rp = run_rigid_plastic(runs, quiet)
        cost["rigid_plastic_s"] = time.perf_counter() - t
        sweepmod.write_table(out, rp, name="rigid_plastic_runs")
        rows += rp
    if model in ("sph", "both"):
        t = time.perf_counter()
        rows += sweepmod.run_study(runs, out, workers=workers, threads=threads, scheduler=scheduler, quiet=quiet,
                                   figures=False, model="sph")
        cost["sph_s"] = time.perf_counter() - t
        cost["sph_run_s_total"] = float(sum(r.get("wall_time_s", 0.0) or 0.0 for r in rows
                                            if r["model"] == "sph" and r.get("status") == "done"))
    table = curve_rows(rows)
    write_csv(out / "curve.csv", table)
    summary = {"case": base["name"], "particles": [str(p) for p in particles], "angles_deg": list(angles),
               "orientations": orientations, "model": model, "seed": seed, "sets": dict(sets or {}),
               "confidence_level": stats.LEVEL, "runs": len(rows),
               "failed": sum(r.get("status") != "done" for r in rows),
               "derived": derived(table, rows, seed), "wall_time_s": time.perf_counter() - t0, "cost": cost}
    io.write_json(out / "curve.json", summary)
    if figures:
        from ..plots import curve as curve_plots

        curve_plots.curve_figure(out / "curve.png", table, summary)
    return Curve(out, table, summary)


def curve(case="study", particles=("B",), angles=DEFAULT_ANGLES, orientations: int = 24, model: str = "sph",
          sets: dict | None = None, out=None, workers: int | None = None, threads: int = 1,
          scheduler: str | None = None, seed: int = 0, figures: bool = True, progress: bool = True) -> Curve:
    """The erosion curve of a case (``erosion.curve``, docs/curve.md): its runs, its table
    and its summary (:class:`Curve`). ``sets`` applies to every run, as ``--set`` does."""
    base = casemod.load_case(case)
    return run_curve(base, list(particles), [float(a) for a in angles], orientations, model,
                     casemod.flatten_overrides(sets or {}), out, workers, threads, scheduler, seed,
                     quiet=not progress, figures=figures)


# ---------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m erosion.curve",
        description="The erosion curve: the erosion ratio against the impact angle, averaged over orientation, "
                    "with 95 %% intervals (docs/curve.md).",
        epilog="Example: python -m erosion.curve --model rigid-plastic --particle B --angles 20,45,90 "
               "--orientations 200 --out runs/curve-rp")
    p.add_argument("case", nargs="?", default="study", help="base case: built-in name or .toml file (default: study)")
    p.add_argument("--particle", default="B", help="A, B, C (the study's particles) or shape names, comma list "
                   "(default B)")
    p.add_argument("--angles", default=",".join(str(int(a)) for a in DEFAULT_ANGLES),
                   help="impact angles [deg], comma list, each in (0, 90] (default 15,20,30,45,60,75,90)")
    p.add_argument("--orientations", type=int, default=24, help="runs per angle, their orientations a stratified "
                   "sample of the full turn (default 24)")
    p.add_argument("--model", default="sph", help="sph (default), rigid-plastic or both")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key for every run")
    p.add_argument("--seed", type=int, default=0, help="seed of the orientations and perturbations (default 0)")
    p.add_argument("--out", default=None, help="curve folder (default: runs/curve-CASE)")
    p.add_argument("--workers", type=int, default=None, help="parallel SPH runs (default: cores / threads)")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads per SPH run (default 1)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'local[:N]' (as erosion.sweep)")
    p.add_argument("--no-figures", action="store_true", help="skip curve.png")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def _angles(spec: str) -> list:
    out = []
    for part in str(spec).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            out.append(float(part))
        except ValueError:
            raise CurveError(f"--angles: {part!r} is not a number; give impact angles in (0, 90] deg") from None
    return out


def main(argv=None) -> int:
    import signal
    import threading

    argv = sys.argv[1:] if argv is None else list(argv)
    sweepmod._STOP["requested"] = False
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, sweepmod._sigterm)
    args = build_parser().parse_args(argv)
    try:
        sweepmod.check_counts(args, CurveError)
        particles = [p.strip() for p in args.particle.split(",") if p.strip()]
        angles = _angles(args.angles)
        check_arguments(particles, angles, args.orientations, args.model)
        base = casemod.load(args.case)
        sets = parse_sets(args.set)
        from ..rigidplastic import model as rigidplastic

        rigidplastic.check_keys(casemod.apply_sets(base, sets), args.model, list(sets))
        out = Path(args.out or os.path.join("runs", f"curve-{base['name']}"))
        if args.scheduler:
            sweepmod.check_scheduler(args.scheduler)
        runs = build_runs(base, particles, angles, args.orientations, sets, args.seed)
        if args.model in ("sph", "both"):
            from ..impact.guards import check_case, check_output_dir

            check_output_dir(out)
            for sc in runs:
                try:
                    check_case(sc.case, args.threads)
                except casemod.CaseError as exc:
                    raise CurveError(f"run {sc.label}: {exc}") from None
        res = run_curve(base, particles, angles, args.orientations, args.model, sets, out, args.workers,
                        args.threads, args.scheduler, args.seed, quiet=args.quiet, figures=not args.no_figures)
    except (CurveError, sweepmod.SweepError, casemod.CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (MachineError, OSError) as exc:  # a full disk, a folder gone, another writer in the folder
        err = exc if isinstance(exc, MachineError) else machine_error(exc, exc.filename or args.out or ".")
        print(f"error: {err}", file=sys.stderr)
        return EXIT_MACHINE
    except KeyboardInterrupt:
        print("interrupted: finished runs are kept; run the same command again to resume", file=sys.stderr)
        return 130
    print_curve(res)
    return 1 if res.summary["failed"] else 0


def print_curve(res: Curve) -> None:
    s = res.summary
    print(f"erosion curve of {s['case']}: {s['runs']} runs ({s['failed']} failed) in "
          f"{s['wall_time_s'] / 60:.1f} min; {res.dir / 'curve.csv'}, curve.json, curve.png")
    for r in res.rows:
        rem = ""
        if math.isfinite(r.get("erosion_ratio_removed_mean", math.nan)):
            rem = (f"  removed {r['erosion_ratio_removed_mean']:.3e} [{r['erosion_ratio_removed_ci_low']:.3e}, "
                   f"{r['erosion_ratio_removed_ci_high']:.3e}]")
        print(f"  {r['particle']:>3s} {r['model']:13s} {r['angle_deg']:5.1f} deg  n {r['n']:4d}  E "
              f"{r['erosion_ratio_mean']:.3e} [{r['erosion_ratio_ci_low']:.3e}, {r['erosion_ratio_ci_high']:.3e}]"
              f"{rem}  P(backward) {r['p_backward']:.2f}")
    for d in s["derived"]:
        am = d["angle_of_maximum_deg"]
        line = (f"  {d['particle']} {d['model']} {d['measure']}: maximum at {am['value']:.0f} deg "
                f"[{am['ci_low']:.0f}, {am['ci_high']:.0f}]")
        if "e90_over_emax" in d:
            e = d["e90_over_emax"]
            line += f", E(90)/E(max) {e['value']:.2f} [{e['ci_low']:.2f}, {e['ci_high']:.2f}]"
        print(line)
