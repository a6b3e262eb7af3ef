"""Driving a solid run in chunks: frames, history, progress, results.h5."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..io import files as io
from . import solid, stepping
from ..io.progress import Progress


def frame_fields(st: solid.SolidState) -> dict:
    return {"x": st.x, "v": st.v, "rho": st.rho, "p": st.p, "e": st.e, "mass": st.mass, "h": st.h,
            "itype": st.itype, "stress": np.ascontiguousarray(st.tau.T), "von_mises": st.von_mises(),
            "eps_p": st.eps_p, "eps_rate": st.eps_rate, "temperature": st.temp, "damage": st.damage}


class SolidRun:
    """Advance a SolidState to t_end (or a step limit), storing frames and the history.

    ``stop`` is an optional callable(run) -> bool checked between chunks.
    """

    def __init__(self, cfg: solid.SolidConfig, state: solid.SolidState, body: solid.Body | None = None,
                 t_end: float = 1e-3, max_steps: int | None = None, n_frames: int = 20, chunk: int = 50,
                 box=None, label: str = "", quiet: bool = False, dt_fixed: float = 0.0):
        self.cfg, self.state, self.body = cfg, state, body
        self.t_end, self.max_steps, self.n_frames, self.chunk = t_end, max_steps, n_frames, chunk
        self.box, self.label, self.quiet, self.dt_fixed = box, label, quiet, dt_fixed
        self.hist = []
        self.frames = []          # (step, time, fields) kept in memory for analysis
        self.wall = 0.0

    def history(self) -> dict:
        h = np.concatenate(self.hist, axis=0) if self.hist else np.zeros((0, len(solid.HIST_NAMES)))
        return {name: h[:, k] for k, name in enumerate(solid.HIST_NAMES)}

    def run(self, writer: io.ResultsWriter | None = None, stop=None) -> "SolidRun":
        st = self.state
        frame_dt = self.t_end / max(self.n_frames, 1)
        next_frame = st.time
        total = self.max_steps if self.max_steps is not None else None
        prog = Progress(total or 1, label=self.label, quiet=self.quiet)
        t0 = time.perf_counter()
        steps0 = st.step

        def store():
            f = frame_fields(st)
            self.frames.append(io.FrameRecord(st.step, st.time, {k: np.array(a, copy=True) for k, a in f.items()},
                                              None if self.body is None else self.body.state.copy()))
            if writer is not None:
                writer.add_frame(st.step, st.time, f)

        store()
        next_frame += frame_dt

        def after(h) -> bool:
            nonlocal next_frame
            self.hist.append(h)
            if st.time >= next_frame - 1e-15:
                store()
                next_frame += frame_dt
            frac = st.time / self.t_end if self.max_steps is None else (st.step - steps0) / self.max_steps
            prog.update(st.step - steps0, st.time, fraction=frac)
            return stop is not None and bool(stop(self))

        stepping.advance_in_chunks(
            st, lambda k: solid.advance(self.cfg, st, k, body=self.body, box=self.box, dt_fixed=self.dt_fixed),
            self.t_end, None if self.max_steps is None else steps0 + self.max_steps, self.chunk, after)
        if self.frames[-1].step != st.step:
            store()
        self.wall = time.perf_counter() - t0
        prog.close(st.step - steps0, st.time)
        return self
