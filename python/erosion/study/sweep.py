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

The study's parts: erosion.study.expand (the values and the cases), .worker (one case),
.pool (the worker processes, Dask), .table (the tables) and .sweepcli (the command line's
parser and checks); this module runs a study (:func:`run_study`), and holds ``main`` and
:func:`sweep`. Their public names are importable from here too.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

from .. import case as casemod
from ..errors import EXIT_MACHINE, MachineError
from ..io import files as io
from ..io.faults import machine_error
from ..io.lock import FolderLock
from ..io.studytable import COLUMNS, read_table  # noqa: F401  (erosion.sweep.COLUMNS, .read_table)
from . import sweepcli
from .expand import (ALIASES, MAX_CASES, MAX_VALUES, PARTICLES, StudyCase, SweepError,  # noqa: F401
                     _label_value, _particle_sets, build_cases, parse_values)
from .pool import RETRIES, check_scheduler, run_dask, run_pool  # noqa: F401
from .sweepcli import build_parser, check_counts  # noqa: F401
from .table import RP_SUFFIX, _fmt, _order, at_nominal, row, write_ensemble, write_table  # noqa: F401
from .worker import finished, run_one  # noqa: F401


class StudyProgress:
    """One line for the whole study: cases done, failed, elapsed and left.

    With ``work`` (label -> the work of each case to run per unit of simulated time,
    work_rate) the time left is the elapsed time over the work of the cases finished here,
    times the work of those not finished: a case of a finer level of a refinement counts for
    what it costs (8 x for a halving), not as one case. Without it, each case counts the same."""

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
        # the order by the predicted node-steps; the time left by the work per simulated time
        # alone: the rigid-plastic model's simulated time ranks the cases, but it is no measure of
        # an SPH run's (it follows the flight further, and at times 30 x further than its median)
        work = {sc.label: predicted_work(sc.case) for sc in todo}
        prog.work = {sc.label: work_rate(sc.case) for sc in todo}
        prog.t0 = time.perf_counter()  # the predictions above are not the runs' time
        if workers > 1 or scheduler:
            todo = longest_first(todo, work)
        args = [(sc.case, str(out / "cases" / sc.label), threads, sc.digest) for sc in todo]
        if scheduler:
            run_dask(run_one, scheduler, todo, args, collect, workers)
        elif workers == 1:
            for sc, a in zip(todo, args):
                _check_stop()
                collect(sc, run_one(*a))
        else:
            run_pool(run_one, todo, args, collect, workers)
    write_table(out, list(rows.values()) + list(extra_rows))
    table = [rows[k] for k in sorted(rows)]
    several = any(sc.realisation > 0 for sc in cases)
    if several:
        write_ensemble(out, table + list(extra_rows))
    if figures and any(r["status"] == "done" for r in table):
        from ..plots import study as sweep_plots

        # every figure places a realisation at its case's nominal orientation, angle and speed; the
        # mechanism map shows every realisation, the other case figures each case's first
        nominal = [at_nominal(r) for r in table]
        sweep_plots.study_figures(out, [r for r in nominal if r.get("realisation", 0) == 0],
                                  realisations=nominal if several else None)
        if several:
            from ..plots import ensemble as ensemble_plots

            ensemble_plots.ensemble_figure(out, read_table(out / "ensemble.csv"))
    return sorted(table + list(extra_rows), key=_order)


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


def work_rate(case: dict) -> float:
    """The node-steps per second of simulated time of an SPH run of the case: the node count of
    the target (the uniform block's, an upper bound for a graded one) over its time step
    (impact.guards.estimate)."""
    from ..impact import guards

    e = guards.estimate(case)
    return float(e["nodes"]) / float(e["dt"])


def predicted_work(case: dict, t_pred: float | None = None) -> float:
    """The node-steps an SPH run of the case is predicted to take: work_rate times the
    predicted simulated time (predicted_time). inf where the prediction fails."""
    t = predicted_time(case) if t_pred is None else t_pred
    if not math.isfinite(t):
        return math.inf
    return work_rate(case) * t


def longest_first(todo: list, work: dict | None = None) -> list:
    """The cases in the order they are handed to the workers: the most predicted work first
    (predicted_work, or ``work``: label -> work; ties in case order), so that a long case does
    not start last and run on alone. Each case runs on its own, so the order changes the
    study's wall time, not a result."""
    pred = [predicted_work(sc.case) if work is None else work[sc.label] for sc in todo]
    return [sc for _, _, sc in sorted(zip((-p for p in pred), range(len(todo)), todo), key=lambda t: (t[0], t[1]))]


def _StudyLock(out: Path) -> FolderLock:
    """OUT/.sweep.lock: one study process per folder at a time (erosion.io.lock)."""
    return FolderLock(out / ".sweep.lock", "sweep")


_STOP = {"requested": False}


def _sigterm(signum, frame):
    _STOP["requested"] = True
    raise KeyboardInterrupt


def _check_stop():
    if _STOP["requested"]:
        raise KeyboardInterrupt


def main(argv=None) -> int:
    import signal
    import threading

    argv = sys.argv[1:] if argv is None else list(argv)
    _STOP["requested"] = False
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _sigterm)  # SIGTERM stops a study as Ctrl-C does
    args = build_parser().parse_args(sweepcli._join_negative_values(argv))
    try:
        cases, out = sweepcli.cases_of(args)
        if not args.list and not args.figures_only and sweepcli.check_cases(cases, out, args):
            return 0  # --dry-run
        if args.list:
            for sc in cases:
                print(f"{sc.case_id:4d}  {sc.label}")
            return 0
        if args.figures_only:
            return sweepcli.redraw(out)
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
    return sweepcli.report(table, out, time.perf_counter() - t0)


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
