"""Parameter studies: one impact per combination of the swept values.

    python -m erosion.sweep --particle A,B,C --orientation -180:180:30 --out runs/study

runs the paper's study (3 particles x 12 orientations at 100 m/s and 30 deg,
the built-in case ``study``). Any case key can be swept with
``--vary TABLE.KEY=VALUES``; VALUES is START:STOP:STEP (STOP left out, like
Python's range), a comma list, or one value. Cases run in parallel processes
(``--workers`` x ``--threads`` <= the cores), or on a Dask distributed cluster
(``--scheduler ADDRESS``, or ``--scheduler local`` for a local one). Every
case writes its own folder under OUT/cases; a case whose summary.json is there
(for the same resolved case) is skipped, so a killed study resumes where it
stopped. A failed case is reported in the table and does not stop the others.
The table (OUT/sweep.csv, OUT/sweep.h5) has a row per case; the figures are
drawn from the case folders.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io as _io
import json
import math
import os
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import case as casemod
from ..io import files as io
from ..errors import EXIT_MACHINE, MachineError
from ..io.faults import machine_error
from ..io.lock import FolderLock
from ..sets import parse_sets as _parse_sets  # the --set KEY=VALUE of python -m erosion.run
from ..sets import set_option
from ..io.studytable import COLUMNS, read_table  # noqa: F401  (erosion.sweep.COLUMNS, .read_table)

PARTICLES = {"A": ("particle_A", "quartz"), "B": ("particle_B", "sic"), "C": ("particle_C", "alumina")}
ALIASES = {"orientation": "impact.orientation_deg", "angle": "impact.angle_deg", "speed": "impact.speed",
           "particle": "particle"}

class SweepError(ValueError):
    """A bad sweep argument (reported without a traceback)."""


MAX_VALUES = 100_000   # values of one swept key
MAX_CASES = 10_000     # cases of a study unless --max-cases says more (docs/limits.md)


# ---------------------------------------------------------------- values
def parse_values(key: str, spec: str) -> list:
    """START:STOP:STEP (STOP excluded), a comma list, or one value."""
    spec = str(spec).strip()
    if key == "particle":
        return [p.strip() for p in spec.split(",") if p.strip()]
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise SweepError(f"{key} = {spec!r}: a range is START:STOP:STEP")
        try:
            a, b, s = (float(p) for p in parts)
        except ValueError:
            raise SweepError(f"{key} = {spec!r}: START, STOP and STEP must be numbers") from None
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(s)) or s == 0 or (b - a) / s <= 0:
            raise SweepError(f"{key} = {spec!r}: STEP must be non-zero and lead from START towards STOP")
        n = int(math.ceil((b - a) / s - 1e-9))
        if n > MAX_VALUES:
            raise SweepError(f"{key} = {spec!r}: a range of {n:,} values; at most {MAX_VALUES:,} per key")
        return [_clean(a + k * s) for k in range(n)]
    out = []
    for p in spec.split(","):
        p = p.strip()
        if not p:
            continue
        try:
            out.append(_clean(float(p)))
        except ValueError:
            out.append(p)
    if not out:
        raise SweepError(f"{key}: no values in {spec!r}")
    return out


def _clean(v: float):
    r = round(v, 9)
    return int(r) if r == int(r) and abs(r) < 1e15 else r


def _particle_sets(value: str) -> dict:
    if value.upper() in PARTICLES:
        shape, material = PARTICLES[value.upper()]
        return {"particle.shape": shape, "particle.material": material}
    return {"particle.shape": value}


def _label_value(v) -> str:
    s = str(v)
    return s.replace("-", "m").replace(".", "p").replace("/", "_")


@dataclass
class StudyCase:
    case_id: int
    label: str
    values: dict           # swept key -> value
    case: dict             # the resolved case
    digest: str = ""
    realisation: int = 0   # the realisation of the case (--realisations; 0 with one)
    nominal: dict | None = None  # a realisation's impact values before the perturbation

    def __post_init__(self):
        # the SPH's digest leaves out what only the rigid-plastic model reads (a study made before
        # that table existed resumes; --set rigid_plastic.* does not redo the SPH cases), the
        # ensemble's amplitudes (a realisation's case holds the values drawn with them), and
        # numerics.flow_stress_rate = "previous", what every version before the key ran (so a
        # study made before it resumes)
        sph = {k: v for k, v in self.case.items() if k not in ("rigid_plastic", "ensemble")}
        if sph.get("numerics", {}).get("flow_stress_rate") == "previous":
            sph["numerics"] = {k: v for k, v in sph["numerics"].items() if k != "flow_stress_rate"}
        self.digest = hashlib.sha256(json.dumps(sph, sort_keys=True).encode()).hexdigest()[:16]
        rp = {k: v for k, v in self.case.items() if k != "ensemble"}
        self.digest_rp = hashlib.sha256(json.dumps(rp, sort_keys=True).encode()).hexdigest()[:16] + "-rp"

    @property
    def key(self) -> tuple:
        return (self.case_id, self.realisation)


def build_cases(base: dict, vary: dict, sets: dict | None = None, realisations: int = 1, seed: int = 0) -> list:
    """The cartesian product of the swept values (the first key varies slowest); with
    realisations N > 1, N realisations of each (erosion.study.ensemble), labelled _rK."""
    import itertools

    from . import ensemble

    keys = list(vary)
    combos = list(itertools.product(*(vary[k] for k in keys))) if keys else [()]
    out = []
    for i, combo in enumerate(combos):
        c = casemod.apply_sets(base, sets or {})
        parts, swept = [], {}
        for k, v in zip(keys, combo):
            if k == "particle":
                swept.update(_particle_sets(str(v)))
                parts.append(str(v))
            else:
                swept[k] = v
                parts.append(f"{k.split('.')[-1].replace('_deg', '')}{_label_value(v)}")
        try:
            c = casemod.apply_sets(c, swept)  # together: a shape and its keys may be swept at once
        except casemod.CaseError as exc:
            what = ", ".join(f"--particle {v}" if k == "particle" else f"{k} = {v!r}" for k, v in zip(keys, combo))
            hint = " (or A, B, C)" if "particle" in keys else ""
            raise SweepError(f"{what}: {exc}{hint}") from None
        c["name"] = f"{base['name']}_{i:03d}"
        label = f"{i:03d}_" + "_".join(parts) if parts else f"{i:03d}"
        values = dict(zip(keys, combo))
        if realisations <= 1:
            ensemble.check_unused(c, "a sweep with one realisation")
            out.append(StudyCase(i, label, values, c))
            continue
        key = ensemble.key_of(values)
        for k in range(realisations):
            ck, nominal = ensemble.realisation(c, seed, key, k)
            out.append(StudyCase(i, f"{label}_r{k:03d}", values, ck, realisation=k, nominal=nominal))
    return out


# ---------------------------------------------------------------- one case (runs in a worker)
def run_one(case: dict, folder: str, threads: int, digest: str, model: str = "sph") -> dict:
    """Run one impact into folder; never raises: a failure comes back as a row."""
    t0 = time.perf_counter()
    try:
        from .. import core
        from ..impact import driver as impact

        core.set_threads(int(threads))
        d = Path(folder)
        d.mkdir(parents=True, exist_ok=True)
        io.write_json(d / "case.json", {"digest": digest, "case": case})
        c = json.loads(json.dumps(case))
        if model == "rigid-plastic":
            from ..rigidplastic import model as rigidplastic

            summary = rigidplastic.run_case(c, d, figures=False)
            summary["status"] = "done"
            return summary
        c["output"]["gif"] = None  # the study draws its own figures
        _drop_another_cases_checkpoint(d, c)
        resume = (d / impact.CHECKPOINT).exists()
        summary = impact.run_impact(c, d, quiet=True, resume=resume)
        summary["status"] = "done"
        return summary
    except BaseException as exc:  # noqa: BLE001 - a case's failure is data
        from ..impact.driver import Interrupted

        if isinstance(exc, KeyboardInterrupt):
            raise
        if isinstance(exc, Interrupted):  # Ctrl-C / SIGTERM: its checkpoint is written; stop the study
            raise KeyboardInterrupt(str(exc)) from None
        msg = f"{type(exc).__name__}: {exc}"
        try:
            io.write_text(Path(folder) / "error.txt", msg + "\n\n" + traceback.format_exc())
        except Exception:
            pass
        return {"status": "failed", "error": msg, "wall_time_s": time.perf_counter() - t0}


def _drop_another_cases_checkpoint(d: Path, case: dict) -> None:
    """A checkpoint in a case's folder that holds another case (one an earlier study left
    for another case of that label) cannot be resumed: it and its frames are removed, and
    the case starts afresh. One that cannot be read is left for the run to report."""
    import shutil

    from ..impact import driver as impact
    from ..io import checkpoint

    ckpt = d / impact.CHECKPOINT
    if not ckpt.exists():
        return
    try:
        meta, _ = checkpoint.read(ckpt)
        other = impact.results_part(meta["case"])
    except Exception:  # noqa: BLE001 - damaged or planted: the run refuses it with its reason
        return
    if other != impact.results_part(io._jsonable(case)):
        ckpt.unlink(missing_ok=True)
        shutil.rmtree(d / "frames.partial", ignore_errors=True)


def finished(sc: StudyCase, folder: Path, digest: str | None = None) -> dict | None:
    """The summary of a case already done for the same resolved case, with the summary
    definitions of this version (analysis.SUMMARY_VERSION), else None."""
    from ..analysis.measures import SUMMARY_VERSION

    try:
        meta = json.loads((folder / "case.json").read_text())
        if meta.get("digest") != (digest or sc.digest):
            return None
        s = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if s.get("summary_version", 1) != SUMMARY_VERSION:
        return None  # measured with other definitions: run again
    s["status"] = "done"
    return s


def row(sc: StudyCase, s: dict, model: str = "sph") -> dict:
    c = sc.case
    r = {"case_id": sc.case_id, "realisation": sc.realisation,
         "label": sc.label if model == "sph" else sc.label + RP_SUFFIX,
         "status": s.get("status", "failed"), "model": model,
         "particle": c["particle"]["shape"], "material": c["particle"]["material"],
         "orientation_deg": c["impact"]["orientation_deg"], "angle_deg": c["impact"]["angle_deg"],
         "speed": c["impact"]["speed"], "spacing_mm": c["target"]["spacing_mm"], "error": s.get("error", "")}
    if r["status"] == "done":
        from .ensemble import erosion_ratios

        s = {**s, **erosion_ratios(s, c)}
    for name, _, _ in COLUMNS:
        if name not in r:
            r[name] = s.get(name, float("nan") if name != "mechanism" else "")
    for k in sc.values:
        if k not in ("particle", *ALIASES.values()) and k.replace(".", "_") not in r:
            r[k.replace(".", "_")] = sc.values[k]
    for k, v in (sc.nominal or {}).items():  # a realisation: its values before the perturbation
        r["nominal_" + k] = v
    return r


# ---------------------------------------------------------------- the table
def write_table(out: Path, rows: list, name: str = "sweep") -> None:
    """OUT/NAME.csv and OUT/NAME.h5: a row per run."""
    cols = [c for c, _, _ in COLUMNS] + sorted({k for r in rows for k in r} - {c for c, _, _ in COLUMNS})
    rows = sorted(rows, key=_order)
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c, "")) for c in cols])
    io.write_text(out / f"{name}.csv", buf.getvalue())
    import h5py

    units = {c: u for c, u, _ in COLUMNS}
    about = {c: a for c, _, a in COLUMNS}
    with io.atomic_path(out / f"{name}.h5") as tmp:
        with h5py.File(tmp, "w") as f:
            g = f.create_group("table")
            g.attrs["rows"] = len(rows)
            for c in cols:
                vals = [r.get(c, "") for r in rows]
                if all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                       for v in vals):
                    data = np.array(vals, dtype=float if any(isinstance(v, float) for v in vals) else np.int64)
                else:
                    data = np.array([str(v) for v in vals], dtype=h5py.string_dtype())
                ds = g.create_dataset(c, data=data)
                ds.attrs["unit"] = units.get(c, "")
                ds.attrs["about"] = about.get(c, "swept value")


def _order(r: dict) -> tuple:
    return (r["case_id"], r.get("realisation", 0), r.get("model", "sph") != "sph")


def _fmt(v):
    if isinstance(v, float):
        return "" if v != v else repr(v)
    return v


# ---------------------------------------------------------------- running
class StudyProgress:
    """One line for the whole study: cases done, failed, elapsed and left.

    With ``work`` (label -> the predicted work of each case to run, predicted_work) the
    time left is the elapsed time over the work of the cases finished here, times the work
    of those not finished: a finer level of a refinement, or a case of long contact, counts
    for what it costs, not as one case. Without it, each case counts the same."""

    def __init__(self, total: int, quiet: bool = False, stream=None, work: dict | None = None):
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.done = self.failed = self.skipped = 0
        self.work = dict(work or {})
        self.work_done = 0.0

    def finished(self, label: str) -> None:
        """Count the work of case ``label`` (run here) as done."""
        self.work_done += self.work.pop(label, 0.0)

    def left_s(self) -> float:
        """The time left, in seconds (nan before the first case run here has finished)."""
        n = self.done + self.failed
        el = time.perf_counter() - self.t0
        ran = n - self.skipped
        if self.work and self.work_done > 0:
            return el / self.work_done * sum(self.work.values())
        if self.work_done > 0 and not self.work:
            return 0.0
        return (el / ran) * (self.total - n) if ran > 0 else float("nan")

    def update(self, label: str = "", status: str = "") -> None:
        if label:
            self.finished(label)
        if self.quiet:
            return
        n = self.done + self.failed
        el = time.perf_counter() - self.t0
        left = self.left_s()
        bar = "#" * int(round(24 * n / max(self.total, 1)))
        left_s = f"{left / 60:.1f} min" if left == left else "?"
        self.stream.write(f"sweep [{bar:<24s}] {n}/{self.total} cases ({self.failed} failed, "
                          f"{self.skipped} kept) {el / 60:.1f} min, left ~{left_s}"
                          + (f"  {label}: {status}" if label else "") + "\n")
        self.stream.flush()


def run_study(cases: list, out, workers: int | None = None, threads: int = 1, scheduler: str | None = None,
              quiet: bool = False, figures: bool = True, stop_after: int | None = None, model: str = "sph") -> list:
    """Run (or resume) the study; returns the table rows. stop_after: run at most
    this many new cases, then stop (for tests of resuming). model: sph, rigid-plastic
    or both (a row per case and model)."""
    out = Path(out)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    with _StudyLock(out):
        rp_rows = _run_rigid_plastic(cases, out, quiet) if model in ("rigid-plastic", "both") else []
        if model == "rigid-plastic":
            write_table(out, rp_rows)
            if figures:
                from ..plots import rigidplastic as rigidplastic_plots

                rigidplastic_plots.sweep_figures(out, rp_rows)
            return rp_rows
        table = _run_study(cases, out, workers, threads, scheduler, quiet, figures, stop_after, rp_rows)
        if figures and rp_rows:
            from ..plots import rigidplastic as rigidplastic_plots

            rigidplastic_plots.sweep_figures(out, table)
        return table


RP_SUFFIX = "_rp"


def _run_rigid_plastic(cases, out, quiet) -> list:
    """The rigid-plastic rows, run here one after the other (a fraction of a second each)."""
    rows = []
    t0 = time.perf_counter()
    for sc in cases:
        folder = out / "cases" / (sc.label + RP_SUFFIX)
        digest = sc.digest_rp
        s = finished(sc, folder, digest)
        if s is None:
            s = run_one(sc.case, str(folder), 1, digest, model="rigid-plastic")
        rows.append(row(sc, s, "rigid-plastic"))
    if not quiet:
        nf = sum(r["status"] != "done" for r in rows)
        print(f"sweep: {len(rows)} rigid-plastic case(s) ({nf} failed) in {time.perf_counter() - t0:.1f} s",
              file=sys.stderr)
    return rows


def _run_study(cases, out, workers, threads, scheduler, quiet, figures, stop_after, extra_rows=()):
    io.write_json(out / "study.json", {"cases": [{"case_id": sc.case_id, "realisation": sc.realisation,
                                                  "label": sc.label, "values": sc.values, "digest": sc.digest}
                                                 for sc in cases]})
    prog = StudyProgress(len(cases), quiet)
    rows, todo = {}, []
    for sc in cases:
        s = finished(sc, out / "cases" / sc.label)
        if s is not None:
            rows[sc.key] = row(sc, s)
            prog.done += 1
            prog.skipped += 1
        else:
            todo.append(sc)
    if not quiet and prog.skipped:
        print(f"sweep: {prog.skipped} finished case(s) kept, {len(todo)} to run", file=sys.stderr)
    if stop_after is not None:
        todo = todo[:stop_after]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if workers is None:
        workers = max(1, cores // max(threads, 1))

    def collect(sc, s):
        rows[sc.key] = row(sc, s)
        if s.get("status") == "done":
            prog.done += 1
        else:
            prog.failed += 1
        prog.update(sc.label, s.get("status", "?") if s.get("status") == "done" else s.get("error", "failed"))
        write_table(out, list(rows.values()) + list(extra_rows))
        _check_stop()

    if todo:
        work = {sc.label: predicted_work(sc.case) for sc in todo}
        prog.work = finite_work(work)
        prog.t0 = time.perf_counter()  # the predictions above are not the runs' time
        if workers > 1 or scheduler:
            todo = longest_first(todo, work)
        args = [(sc.case, str(out / "cases" / sc.label), threads, sc.digest) for sc in todo]
        if scheduler:
            _run_dask(scheduler, todo, args, collect, workers, threads)
        elif workers == 1:
            for sc, a in zip(todo, args):
                _check_stop()
                collect(sc, run_one(*a))
        else:
            _run_pool(todo, args, collect, workers)
    write_table(out, list(rows.values()) + list(extra_rows))
    table = [rows[k] for k in sorted(rows)]
    several = any(sc.realisation > 0 for sc in cases)
    if several:
        write_ensemble(out, table + list(extra_rows))
    if figures and any(r["status"] == "done" for r in table):
        from ..plots import study as sweep_plots

        # the morphology and the other case figures show each case's first realisation
        sweep_plots.study_figures(out, [r for r in table if r.get("realisation", 0) == 0])
        if several:
            from ..plots import ensemble as ensemble_plots

            ensemble_plots.ensemble_figure(out, read_table(out / "ensemble.csv"))
    return sorted(table + list(extra_rows), key=_order)


def write_ensemble(out: Path, rows: list) -> list:
    """OUT/ensemble.csv: a row per case and model with the statistics of its realisations
    (erosion.study.ensemble.summarise: means, standard deviations and 95 % intervals,
    probabilities with Wilson intervals)."""
    from . import ensemble

    groups: dict = {}
    for r in rows:
        groups.setdefault((r["case_id"], r.get("model", "sph")), []).append(r)
    head = ("case_id", "model", "particle", "material", "spacing_mm")
    table = []
    for (cid, model), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] != "sph")):
        first = rs[0]
        rec = {k: first.get(k, "") for k in head}
        rec["label"] = str(first["label"]).rsplit("_r", 1)[0] if model == "sph" else first["label"]
        for k in ("orientation_deg", "angle_deg", "speed"):
            rec[k] = first.get("nominal_" + k, first.get(k, ""))
        rec.update(ensemble.summarise(rs))
        table.append(rec)
    cols = list(dict.fromkeys(k for t in table for k in t))
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for t in table:
        w.writerow([_fmt(t.get(c, "")) for c in cols])
    io.write_text(out / "ensemble.csv", buf.getvalue())
    return table


def predicted_time(case: dict) -> float:
    """The simulated time [s] the rigid-plastic model takes for the case to end (contact and
    the free flight until clear): a cheap predictor of an SPH run's length (about 0.1 s a case).
    inf where the model cannot run the case (it is then started first)."""
    try:
        from ..rigidplastic import model as rigidplastic

        rs = rigidplastic.setup(case)
        return float(rigidplastic.summary(rs, rigidplastic.run(rs, "fortran"))["t_end"])
    except Exception:  # noqa: BLE001 - only an order: the SPH run reports its own errors
        return math.inf


def predicted_work(case: dict, t_pred: float | None = None) -> float:
    """The node-steps an SPH run of the case is predicted to take: the node count of the
    target (the uniform block's, an upper bound for a graded one) times the predicted simulated
    time (predicted_time) over the time step (impact.guards.estimate). inf where the prediction
    fails."""
    from ..impact import guards

    t = predicted_time(case) if t_pred is None else t_pred
    if not math.isfinite(t):
        return math.inf
    e = guards.estimate(case)
    return float(e["nodes"]) * t / float(e["dt"])


def finite_work(work: dict) -> dict:
    """The predicted work with each case it could not predict (inf) given the largest finite
    one (all 1 where none is finite): what the progress line weights the cases by."""
    fin = [w for w in work.values() if math.isfinite(w)]
    top = max(fin) if fin else 1.0
    return {k: (w if math.isfinite(w) else top) for k, w in work.items()}


def longest_first(todo: list, work: dict | None = None) -> list:
    """The cases in the order they are handed to the workers: the most predicted work first
    (predicted_work, or ``work``: label -> work; ties in case order), so that a long case does
    not start last and run on alone. Each case runs on its own, so the order changes the
    study's wall time, not a result."""
    pred = [predicted_work(sc.case) if work is None else work[sc.label] for sc in todo]
    return [sc for _, _, sc in sorted(zip((-p for p in pred), range(len(todo)), todo), key=lambda t: (t[0], t[1]))]


#: a case whose worker dies (killed, out of memory, a lost Dask worker) is run this many times
#: more before its row says failed; in a process pool, counted in processes of its own only
#: (docs/sweep.md)
RETRIES = 1


def _run_pool(todo, args, collect, workers):
    """The cases in spawned worker processes, at most ``workers`` at a time.

    A worker that dies breaks a concurrent.futures pool, and every case in flight in it
    has then lost its process, whichever of them killed it: each of them is run again alone,
    in a pool of its own, where a death is its own, and is a failed row (naming the exit: its
    signal or status) once its own process has died RETRIES + 1 times. A loss in the shared
    pool is not counted against a case, so a case beside one that kills its worker is never
    failed for it. The cases not yet started go on in a new shared pool."""
    items, lost = list(zip(todo, args)), []
    while items:  # a new pool after each break
        items, broken = _pool_round(items, collect, workers, alone=False)
        lost += broken
    for attempt in range(RETRIES + 1):
        for sc, _, why in lost:
            print(f"sweep: {sc.label}: its worker process {why}; it runs again in a process of its own",
                  file=sys.stderr)
        items, lost = [(sc, a) for sc, a, _ in lost], []
        while items:
            items, broken = _pool_round(items, collect, workers, alone=True)
            lost += broken
    for sc, _, why in lost:
        collect(sc, {"status": "failed", "error": f"worker lost {RETRIES + 1} times in a process of its own: its "
                                                  f"process {why} (killed, or out of memory); run the same command "
                                                  "again to retry it"})


def _pool_round(items, collect, workers, alone):
    """Run (case, args) items in spawned processes, at most ``workers`` at a time: in one
    shared pool, or (alone) each in a pool of one process. Returns the items not started
    (the shared pool broke) and the (case, args, how its process ended) of the cases lost."""
    import concurrent.futures as cf
    import multiprocessing as mp
    from concurrent.futures.process import BrokenProcessPool

    def new_pool(n):  # spawn: a forked child of a process that already ran OpenMP may hang
        return cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"))

    shared = None if alone else new_pool(workers)
    flight, pools, lost, broken = {}, ([] if alone else [shared]), [], False
    try:
        while flight or (items and not broken):
            while items and not broken and len(flight) < workers:
                sc, a = items.pop(0)
                ex = shared or new_pool(1)
                if alone:
                    pools.append(ex)
                try:
                    f = ex.submit(run_one, *a)
                except BrokenProcessPool:  # broke before one of its futures said so
                    items.insert(0, (sc, a))
                    broken = True
                    break
                flight[f] = (sc, a, ex, list((getattr(ex, "_processes", None) or {}).values()))
            if not flight:
                break
            done, _ = cf.wait(flight, return_when=cf.FIRST_COMPLETED)
            for f in done:
                sc, a, ex, procs = flight.pop(f)
                try:
                    s = f.result()
                except BrokenProcessPool:  # the process died: the case is lost, not failed
                    broken = not alone
                    lost.append((sc, a, _process_end(procs)))
                    continue
                except Exception as exc:  # noqa: BLE001 - a case's failure is data
                    s = {"status": "failed", "error": f"worker: {type(exc).__name__}: {exc}"}
                finally:
                    if alone:
                        ex.shutdown(wait=False)
                collect(sc, s)
    except BaseException:
        # Ctrl-C / SIGTERM (or the study's own table cannot be written): drop the queued cases;
        # the running ones get SIGTERM, write their checkpoint and stop (the next run resumes them)
        for ex in pools:
            for p in list((getattr(ex, "_processes", None) or {}).values()):
                if p.is_alive():
                    p.terminate()
            ex.shutdown(wait=True, cancel_futures=True)
        raise
    for ex in pools:
        ex.shutdown(wait=True)
    return items, lost


def _process_end(procs) -> str:
    """How the worker processes of a broken pool ended, in words."""
    import signal as _signal

    codes = []
    for p in procs:
        p.join(timeout=5)
        if p.exitcode:
            codes.append(p.exitcode)
    # the pool ends its other workers with SIGTERM: the one that died first ended otherwise
    codes.sort(key=lambda c: c == -_signal.SIGTERM)
    if not codes:
        return "died"
    if codes[0] > 0:
        return f"ended with exit status {codes[0]}"
    try:
        return f"was killed by signal {-codes[0]} ({_signal.Signals(-codes[0]).name})"
    except ValueError:
        return f"was killed by signal {-codes[0]}"


def _StudyLock(out: Path) -> FolderLock:
    """OUT/.sweep.lock: one study process per folder at a time (erosion.io.lock)."""
    return FolderLock(out / ".sweep.lock", "sweep")


def check_scheduler(address: str) -> None:
    """--scheduler: 'local', 'local:N' or tcp://HOST:PORT (also tls://, ws://, wss://, or HOST:PORT),
    and a scheduler that answers there; checked before the study writes anything."""
    import importlib.util
    import socket
    from urllib.parse import urlsplit

    allowed = "allowed: local, local:N (N >= 1 workers), tcp://HOST:PORT, tls://HOST:PORT, HOST:PORT"
    if importlib.util.find_spec("distributed") is None:
        raise SweepError("--scheduler needs dask[distributed]: pip install 'erosion[sweep]'")
    if address == "local":
        return
    if address.startswith("local:"):
        n = address.split(":", 1)[1]
        if not n.isdigit() or int(n) < 1:
            raise SweepError(f"--scheduler {address!r}: N of local:N must be a whole number >= 1; {allowed}")
        return
    url = urlsplit(address if "://" in address else "tcp://" + address)
    try:
        port = url.port
    except ValueError:
        port = None
    if url.scheme not in ("tcp", "tls", "ws", "wss") or not url.hostname or port is None or url.path not in ("", "/"):
        raise SweepError(f"--scheduler {address!r}: not a scheduler address; {allowed}")
    try:
        socket.create_connection((url.hostname, port), timeout=5).close()
    except OSError as exc:
        raise SweepError(f"--scheduler {address!r}: no scheduler answers at {url.hostname}:{port} "
                         f"({exc.strerror or exc})") from None


def _run_dask(scheduler, todo, args, collect, workers, threads):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError("--scheduler needs dask[distributed]: pip install 'erosion[sweep]'") from None
    cluster = None
    if scheduler == "local" or scheduler.startswith("local:"):
        import dask

        n = int(scheduler.split(":", 1)[1]) if ":" in scheduler else workers
        # a task whose worker dies is run RETRIES times more, then fails (KilledWorker); one task
        # at a time on each worker, so that a worker's death counts against the case it ran only
        with dask.config.set({"distributed.scheduler.allowed-failures": RETRIES,
                              "distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        futs = {client.submit(run_one, *a, pure=False, key=f"erosion-{sc.label}-{sc.digest}"): sc
                for sc, a in zip(todo, args)}
        for f in as_completed(list(futs)):
            sc = futs[f]
            try:
                s = f.result()
            except Exception as exc:
                lost = type(exc).__name__ == "KilledWorker"  # every worker that ran it died
                s = {"status": "failed", "error": ("dask: worker lost: its process died (killed, or out of memory) "
                                                   "each time the case ran; run the same command again to retry "
                                                   "it. " if lost else "dask: ") + f"{type(exc).__name__}: {exc}"}
            collect(sc, s)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m erosion.sweep",
        description="Run a parameter study of impacts (default: the paper's orientation sweep of case 'study').",
        epilog="Ranges are START:STOP:STEP with STOP left out (-180:180:30 is 12 values); comma lists also work. "
               "Example: python -m erosion.sweep --particle A,B,C --orientation -180:180:30 --out runs/study")
    p.add_argument("case", nargs="?", default="study", help="base case: built-in name or .toml file (default: study)")
    p.add_argument("--particle", default=None, help="A, B, C (the paper's stand-ins) or shape names, comma list")
    p.add_argument("--orientation", default=None, help="initial orientation theta_i [deg] (default -180:180:30 when no other "
                   "key but the particle is swept)")
    p.add_argument("--angle", default=None, help="impact angle alpha_i [deg]")
    p.add_argument("--speed", default=None, help="impact speed [m/s]")
    p.add_argument("--vary", action="append", metavar="KEY=VALUES", help="sweep any case key (repeatable)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key for every case")
    p.add_argument("--out", default=None, help="study folder (default: runs/sweep-CASE)")
    p.add_argument("--workers", type=int, default=None, help="parallel cases (default: cores / threads)")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads per case (default 1)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address (tcp://host:8786), or 'local[:N]' for a local Dask cluster")
    p.add_argument("--model", default="sph", choices=("sph", "rigid-plastic", "both"),
                   help="the SPH (default), the rigid-plastic model, or both (two rows per case)")
    p.add_argument("--realisations", type=int, default=1, metavar="N",
                   help="run each case N times with its orientation, impact point and speed perturbed by the "
                        "[ensemble] amplitudes; OUT/ensemble.csv then gives means, 95 %% intervals and "
                        "probabilities (default 1: the case as given)")
    p.add_argument("--seed", type=int, default=0, help="seed of the realisations (default 0)")
    p.add_argument("--list", action="store_true", help="print the cases and exit")
    p.add_argument("--dry-run", action="store_true", help="check every case, print the estimate and exit")
    p.add_argument("--max-cases", type=int, default=MAX_CASES, help=f"refuse a larger study (default {MAX_CASES})")
    p.add_argument("--max-memory-gib", type=float, default=None, metavar="GIB",
                   help="memory limit of each case (the key limits.memory_gib, default 4)")
    p.add_argument("--figures-only", action="store_true", help="redraw the figures from OUT and exit")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def _join_negative_values(argv: list) -> list:
    """--orientation -180:180:30 -> --orientation=-180:180:30 (argparse takes -1... for an option)."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if (tok.startswith("--") and "=" not in tok and len(nxt) > 1 and nxt[0] == "-"
                and (nxt[1].isdigit() or nxt[1] == ".")):
            out.append(f"{tok}={nxt}")
            i += 2
        else:
            out.append(tok)
            i += 1
    return out


#: set by SIGTERM: the study stops at the next case boundary even when the handler's
#: KeyboardInterrupt was lost (raised inside a callback the interpreter ignores exceptions
#: from, such as a weakref's during garbage collection)
_STOP = {"requested": False}


def _sigterm(signum, frame):
    _STOP["requested"] = True
    raise KeyboardInterrupt


def _check_stop():
    if _STOP["requested"]:
        raise KeyboardInterrupt


def check_counts(args, error=SweepError) -> None:
    """--threads, --workers and --seed of a study's command line (the sweep's, the curve's)."""
    if args.threads < 1:
        raise error(f"--threads {args.threads}: must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise error(f"--workers {args.workers}: must be >= 1")
    if args.seed < 0:
        raise error(f"--seed {args.seed}: must be >= 0")


def main(argv=None) -> int:
    import signal

    argv = sys.argv[1:] if argv is None else list(argv)
    import threading

    _STOP["requested"] = False
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _sigterm)  # SIGTERM stops a study as Ctrl-C does
    args = build_parser().parse_args(_join_negative_values(argv))
    try:
        check_counts(args)
        if args.max_cases < 1:
            raise SweepError(f"--max-cases {args.max_cases}: must be >= 1")
        if args.realisations < 1:
            raise SweepError(f"--realisations {args.realisations}: must be >= 1")
        base = casemod.load(args.case)
        vary = {}
        for name in ("particle", "angle", "speed", "orientation"):
            spec = getattr(args, name)
            if spec is not None:
                vary[ALIASES[name]] = parse_values(name, spec)
        for item in args.vary or []:
            if "=" not in item:
                raise SweepError(f"--vary {item!r}: use TABLE.KEY=VALUES")
            k, spec = item.split("=", 1)
            k = ALIASES.get(k.strip(), k.strip())
            vary[k] = parse_values(k, spec)
        if not any(k != "particle" for k in vary):  # the paper's orientation sweep by default
            vary["impact.orientation_deg"] = parse_values("orientation", "-180:180:30")
        sets = _parse_sets(args.set)
        if args.max_memory_gib is not None:
            set_option(sets, "limits.memory_gib", args.max_memory_gib, "--max-memory-gib")
        count = math.prod(len(v) for v in vary.values()) * args.realisations
        if count > args.max_cases:
            raise SweepError(f"the study has {count:,} cases, more than --max-cases {args.max_cases:,}; "
                             "raise it or sweep fewer values")
        cases = build_cases(base, vary, sets, args.realisations, args.seed)
        from ..rigidplastic import model as rigidplastic

        for sc in cases[:1]:
            rigidplastic.check_keys(sc.case, args.model, [*sets, *(k for k in vary if k != "particle")])
        out = Path(args.out or os.path.join("runs", f"sweep-{base['name']}"))
        if args.scheduler:
            check_scheduler(args.scheduler)
        if not args.list and not args.figures_only:  # everything that can be checked, before anything is written
            from ..impact.guards import check_case, check_output_dir, describe

            check_output_dir(out)
            est = []
            for sc in cases:
                try:
                    est.append(check_case(sc.case, args.threads))
                except casemod.CaseError as exc:
                    raise SweepError(f"case {sc.label}: {exc}") from None
            if args.dry_run:
                total = sum(e["time_s"] for e in est)
                big = max(est, key=lambda e: e["memory_bytes"])
                print(f"{len(cases)} cases (nothing is run); the largest:\n{describe(big)}\n"
                      f"all cases: at most about {total / 3600:.3g} h of 1-case time")
                return 0
        if args.list:
            for sc in cases:
                print(f"{sc.case_id:4d}  {sc.label}")
            return 0
        if args.figures_only:
            from ..plots import study as sweep_plots

            if not (out / "sweep.csv").is_file():
                raise SweepError(f"--figures-only: no {out / 'sweep.csv'}; run the study first")
            table = read_table(out / "sweep.csv")
            sph = [r for r in table if r.get("model", "sph") in ("sph", "")]
            if sph:
                sweep_plots.study_figures(out, sph)
            if len(sph) < len(table):
                from ..plots import rigidplastic as rigidplastic_plots

                rigidplastic_plots.sweep_figures(out, table)
            print(f"figures in {out}")
            return 0
        t0 = time.perf_counter()
        table = run_study(cases, out, workers=args.workers, threads=args.threads, scheduler=args.scheduler,
                          quiet=args.quiet, figures=not args.no_figures, model=args.model)
    except (SweepError, casemod.CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except MachineError as exc:  # a full disk, a folder gone, another sweep in the folder
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_MACHINE
    except OSError as exc:  # one that no writer named (a folder made): still the machine's
        print(f"error: {machine_error(exc, exc.filename or args.out or '.')}", file=sys.stderr)
        return EXIT_MACHINE
    except KeyboardInterrupt:
        print("interrupted: finished cases are kept; run the same command again to resume", file=sys.stderr)
        return 130
    nf = sum(r["status"] != "done" for r in table)
    print(f"{len(table)} cases ({nf} failed) in {(time.perf_counter() - t0) / 60:.1f} min; "
          f"table {out / 'sweep.csv'} and {out / 'sweep.h5'}")
    for r in table:
        if r["status"] == "done":
            print(f"  {r['label']:31s} rake {r['rake_angle_deg']:7.2f}  omega {r['rebound_omega']:10.0f}  "
                  f"loss {r['energy_loss']:.3f}  depth {r['crater_depth'] * 1e6:6.1f} um  {r['mechanism']}")
        else:
            print(f"  {r['label']:31s} FAILED: {r['error']}")
    return 1 if nf else 0


def sweep(case="study", vary: dict | None = None, sets: dict | None = None, out=None, workers: int | None = None,
          threads: int = 1, figures: bool = True, progress: bool = True, realisations: int = 1, seed: int = 0):
    """Run (or resume) a study: one impact per combination of ``vary``'s values, and
    return its :class:`erosion.results.Study` (``erosion.sweep``, docs/api.md).

    ``vary`` maps a case key (``impact.orientation_deg``) or ``particle`` (A, B, C)
    to a list of values; ``sets`` applies to every case, as ``--set`` does.
    With no ``vary``, the paper's orientation sweep -180..180 step 30. ``realisations`` N > 1
    runs each case N times, perturbed (``--realisations``, ``--seed``); the study's
    ``ensemble`` then holds their statistics."""
    from ..results import Study

    base = casemod.load_case(case)
    vary = {ALIASES.get(k, k): list(v) for k, v in (vary or {}).items()}
    if not any(k != "particle" for k in vary):
        vary["impact.orientation_deg"] = parse_values("orientation", "-180:180:30")
    if realisations < 1:
        raise SweepError(f"realisations = {realisations!r}: must be >= 1")
    cases = build_cases(base, vary, casemod.flatten_overrides(sets or {}), realisations, seed)
    out = Path(out) if out is not None else Path("runs") / f"sweep-{base['name']}"
    run_study(cases, out, workers=workers, threads=threads, quiet=not progress, figures=figures)
    return Study(out)


if __name__ == "__main__":
    sys.exit(main())
