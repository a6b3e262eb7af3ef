"""One case of a study, as a worker process runs it (:func:`run_one`), and the test of
whether a case folder already holds its finished summary (:func:`finished`)."""

from __future__ import annotations

import json
import time
import traceback
from pathlib import Path

from ..io import files as io
from .expand import StudyCase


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

