"""What a finished impact run writes: results.h5 (+ .xdmf), summary.json and the figures
(write_results), and a finished run measured again with this version's definitions (remeasure)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from .. import __version__, core
from ..analysis import measures as analysis
from ..io import files as io
from ..model import solid
from ..case import CaseError
from .prepare import setup


def write_results(run) -> dict:
    """results.h5 (+ .xdmf), summary.json and figures of a finished run (an ImpactRun of
    erosion.impact.driver)."""
    s, out = run.s, run.out
    t1 = time.perf_counter()
    hist = run.history()
    res = analysis.impact_summary(s, run.frames, hist)
    run.timing["analysis"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    w = io.ResultsWriter(out / "results.h5", s.case["name"], s.case)
    try:
        for step, t, fields, _ in run.frames:
            w.add_frame(step, t, fields)
        w.add_group("body", {**hist, "vertices_body_frame": s.polygon.vertices,
                             "frame_body_state": io.body_states(run.frames)},
                    attrs={"mass_per_thickness": s.mass, "inertia_per_thickness": s.inertia,
                           "thickness": s.thickness,
                           "columns_frame_body_state": " ".join(solid.BODY_NAMES)})
        prof = res.pop("_profile")
        w.add_group("crater", {"x": prof[0], "y": prof[1], "y_floor": prof[2]})
        w.add_group("contact", {"t_first": s.state.tcon[0], "t_last": s.state.tcon[1],
                                "penetration": s.state.tcon[2]},
                    attrs={"about": "per target node: first and last time in contact (-1: never), "
                                    "deepest penetration as a fraction of the contact range h_ik"})
        w.close()
    except BaseException:
        w.abort()
        raise
    summary = {"case": s.case["name"], "erosion_version": __version__, "summary_version": analysis.SUMMARY_VERSION,
               "model": "sph", "n_particles": int(s.state.n),
               "n_steps": int(s.state.step), "t_start": s.t_start, "t_end": s.state.time, "wall_time_s": run.wall,
               "threads": core.threads(), "stop_reason": run.stop_reason,
               "particle_steps_per_s": s.state.n * s.state.step / run.wall if run.wall > 0 else None,
               "skipped_flight_s": float(sum(d for _, d in run.skipped_flight)),
               "skipped_flights": len(run.skipped_flight)}
    summary.update(res)
    summary["timing"] = run.timing
    run.timing["output"] = time.perf_counter() - t1
    io.write_json(out / "summary.json", summary)
    if s.case["output"]["gif"] is not None:
        from ..plots import impact as plots

        t1 = time.perf_counter()
        plots.impact_figures(out, s, run.frames, hist, prof, summary, gif=s.case["output"]["gif"], anim=run.anim)
        if s.cfg.damage:
            from ..plots.chip import chip_figure

            chip_figure(out / "chip.png", s, run.frames, summary)
        run.timing["figures"] = time.perf_counter() - t1
        io.write_json(out / "summary.json", summary)  # again, with the figures' time
    if run.checkpoint_path.exists():
        run.checkpoint_path.unlink()
    if isinstance(run.frames, io.FrameStore):
        run.frames.clear()
    if run.anim is not None:
        run.anim.clear()
    return summary


#: summary.json keys that belong to the run itself, not to the measures: remeasure keeps them
RUN_KEYS = ("case", "erosion_version", "model", "n_particles", "n_steps", "t_start", "t_end", "wall_time_s",
            "threads", "stop_reason", "particle_steps_per_s", "timing", "skipped_flight_s", "skipped_flights")


def remeasure(folder, figures: bool = True) -> dict:
    """Measure a finished impact run again with this version's definitions (analysis.SUMMARY_VERSION),
    from its results.h5: its first and last frames, the body history and the contact record,
    which is all the summary reads. summary.json is rewritten with the run's own keys (RUN_KEYS)
    kept, summary_version raised and `remeasured` = {erosion_version, from_summary_version};
    results.h5's /crater profile is rewritten if it differs, and crater_profile.png drawn again
    where there is one (figures). Nothing is simulated, and the run's answers do not change:
    only the definitions of the measures do (tests/unit/test_remeasure.py: a remeasured run's
    summary is the fresh run's). Returns the new summary. Only json and numeric arrays are read
    from the folder."""
    import os
    import shutil

    import h5py

    from ..case import resolve

    d = Path(folder)
    res_path, sum_path = d / "results.h5", d / "summary.json"
    for p in (res_path, sum_path):
        if not p.is_file():
            raise CaseError(f"remeasure {str(d)!r}: no {p.name}: not a finished impact run")
    from ..io.readers import read_json

    old = read_json(sum_path, "summary")
    if old.get("model", "sph") != "sph":
        raise CaseError(f"remeasure {str(d)!r}: a {old.get('model')!r} run; only SPH impact runs are remeasured "
                        "(a rigid-plastic run takes seconds: run it again)")
    with h5py.File(res_path, "r") as f:
        if "case_json" not in f.attrs or "frames" not in f or "body" not in f or "contact" not in f:
            raise CaseError(f"remeasure {str(res_path)!r}: not the results of an impact run (needs the case, "
                            "/frames, /body and /contact)")
        c = json.loads(f.attrs["case_json"])
        names = sorted(f["frames"])
        bstates = np.asarray(f["body/frame_body_state"][...], dtype=float)
        frames = []
        for k in (0, len(names) - 1):
            g = f["frames"][names[k]]
            fields = {}
            for name, ds in g.items():
                a = ds[...]
                if name in ("x", "v") and a.ndim == 2:
                    a = np.ascontiguousarray(a[:, :2].T)
                fields[name] = a
            frames.append(io.FrameRecord(int(g.attrs["step"]), float(g.attrs["time"]), fields, bstates[k]))
        hist = {name: np.asarray(f["body"][name][...]) for name in solid.HIST_NAMES}
        tcon = np.stack([np.asarray(f["contact"][k][...], dtype=float) for k in ("t_first", "t_last", "penetration")])
        crater_old = {k: np.asarray(f["crater"][k][...]) for k in f["crater"]} if "crater" in f else {}
    c["output"]["gif"] = bool(c["output"].get("gif"))  # a sweep's run stores None (no figures)
    s = setup(resolve(c))
    if frames[-1].fields["x"].shape[1] != s.state.n or tcon.shape[1] != s.state.n:
        raise CaseError(f"remeasure {str(res_path)!r}: its frames have {frames[-1].fields['x'].shape[1]} nodes, "
                        f"its case sets up {s.state.n}: the file is not of this case or this version")
    s.state.tcon[...] = tcon
    s.body.state[...] = frames[-1].body
    res = analysis.impact_summary(s, frames, hist)
    prof = res.pop("_profile")
    summary = {k: old[k] for k in RUN_KEYS if k in old}
    summary["summary_version"] = analysis.SUMMARY_VERSION
    summary["remeasured"] = {"erosion_version": __version__, "from_summary_version": old.get("summary_version", 1)}
    summary.update(res)
    crater = {"x": prof[0], "y": prof[1], "y_floor": prof[2]}
    if set(crater_old) != set(crater) or any(not np.array_equal(crater_old[k], v, equal_nan=True)
                                             for k, v in crater.items()):
        tmp = res_path.with_name(res_path.name + ".remeasure.tmp")
        shutil.copyfile(res_path, tmp)
        try:
            with h5py.File(tmp, "r+") as f:
                if "crater" in f:
                    del f["crater"]
                g = f.create_group("crater")
                for k, v in crater.items():
                    g.create_dataset(k, data=np.asarray(v))
            os.replace(tmp, res_path)
        finally:
            if tmp.exists():
                tmp.unlink()
    io.write_json(sum_path, summary)
    if figures and (d / "crater_profile.png").is_file():
        from ..plots.impact import crater_figure

        crater_figure(d / "crater_profile.png", prof[0], prof[1], s.d, frames[-1].fields["x"], summary, yf=prof[2])
    return summary
