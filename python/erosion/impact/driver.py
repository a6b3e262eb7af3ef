"""One impact of a rigid angular particle on the target: set-up, run, results.

The data flow: case -> geometry (polygon, boundary points,
normals, mass, inertia, descriptors) + target lattice -> state arrays ->
loop { core advance ; frame ; progress ; checkpoint } -> results.h5 (+ .xdmf)
-> analysis -> summary.json + figures.

The parts: erosion.impact.prepare (the set-up: ImpactSetup, setup, flight_to), .output
(write_results, remeasure) and .deck (the erosion-sph deck: write_deck); this module runs
the impact (ImpactRun, run_impact) and reads an erosion-sph run back (post). Every name of
the parts is importable from here too.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import numpy as np

from .. import __version__, core
from ..analysis import measures as analysis
from ..plots import animation
from ..io import checkpoint, files as io
from ..model import solid, stepping
from ..case import CaseError
from ..errors import MachineError
from ..io.faults import machine_error
from ..model.particle import build_polygon, read_vertices, round_corners  # noqa: F401  (erosion.impact.build_polygon)
from . import flight
from .deck import POST_FIELDS, _case_digest, _nml, case_from_json, write_deck  # noqa: F401
from .end import ImpactEnd
from .output import RUN_KEYS, remeasure, write_results  # noqa: F401
from .prepare import MM, ImpactSetup, body_vertices, flight_to, graded_target, setup  # noqa: F401
from ..io.progress import Progress
from ..model.solidrun import frame_fields


def results_part(c: dict) -> str:
    """The part of a resolved case that its results depend on, as text: a checkpoint resumes
    only the same (the limits and the ensemble's amplitudes do not change a run's results)."""
    return json.dumps({k: v for k, v in c.items() if k not in ("limits", "ensemble")}, sort_keys=True)


CHECKPOINT = "checkpoint.ckpt"   # erosion.io.checkpoint; checkpoint.pkl of older versions is never read
LEGACY_CHECKPOINT = "checkpoint.pkl"


_CONTACTS = solid.HIST.contacts


class Interrupted(Exception):
    pass


#: numerics.skip_return_flight skips a free flight only where it saves at least this many steps
MIN_SKIP_STEPS = 200


class ImpactRun:
    """Runs an ImpactSetup to its end, with frames, checkpoints and signals."""

    def __init__(self, s: ImpactSetup, out: Path, quiet: bool = False):
        self.s, self.out, self.quiet = s, Path(out), quiet
        self.hist: list[np.ndarray] = []
        self.frames = io.FrameStore(self.frames_dir)  # on disk: a run keeps one frame's fields in memory
        self.wall = 0.0
        # wall seconds per phase of this process's share of the run (docs/performance.md#timing-of-a-run)
        self.timing: dict[str, float] = {}
        self.stop_reason = ""
        self._signal = None
        self.interrupt_after_steps = None  # testing: act as if SIGTERM arrived after this step
        self._main = None  # the target's connected body, cached by the stop check (checkpointed)
        self._outline = None  # the particle's outline in pieces, for the stop check
        self.checkpoint_step = None  # the step of the last checkpoint written or read
        self.skipped_flight: list = []  # numerics.skip_return_flight: (from time, duration) of each skip
        # the animation's frames over the contact (not in results.h5)
        self.anim = animation.ContactFrames(self.out / "anim.partial") if s.case["output"]["gif"] else None

    # -- checkpoints (erosion.io.checkpoint: data only, checksummed, tied to the case)
    @property
    def checkpoint_path(self) -> Path:
        return self.out / CHECKPOINT

    @property
    def frames_dir(self) -> Path:
        return self.out / "frames.partial"

    def save_checkpoint(self) -> None:
        st = self.s.state
        fm = self.frames.meta()
        meta = {"erosion_version": __version__, "case": self.s.case, "wall": float(self.wall),
                "frame_steps": [int(a) for a, _, _ in fm], "frame_times": [float(t) for _, t, _ in fm],
                "frame_sha256": self.frames.digests(), "has_main": self._main is not None,
                "anim": self.anim.meta() if self.anim is not None else None,
                "skipped_flight": [[float(a), float(d)] for a, d in self.skipped_flight]}
        hist = np.concatenate(self.hist, axis=0) if self.hist else np.zeros((0, len(solid.HIST_NAMES)))
        arrays = {**{f"state.{k}": a for k, a in st.arrays().items()}, "body": self.s.body.state,
                  "hist": hist, "frame_body": np.array([b for *_, b in fm]).reshape(len(fm), self.s.body.state.size)}
        if self._main is not None:
            arrays["main"] = self._main
        checkpoint.write(self.checkpoint_path, io._jsonable(meta), arrays)
        self.checkpoint_step = int(st.step)

    def load_checkpoint(self) -> None:
        path = self.checkpoint_path
        meta, arrays = checkpoint.read(path)
        st = self.s.state
        checkpoint.require(meta, arrays, path, {"case": dict, "wall": float, "frame_steps": list,
                                                "frame_times": list, "frame_sha256": list, "has_main": bool},
                           {**{f"state.{k}": a for k, a in st.arrays().items()}, "body": self.s.body.state})
        if results_part(meta["case"]) != results_part(io._jsonable(self.s.case)):
            raise CaseError(f"{path}: the checkpoint is of another case; run without --resume "
                            "or into another --out directory")
        nf = len(meta["frame_steps"])
        hist, fb = arrays.get("hist"), arrays.get("frame_body")
        if (hist is None or hist.ndim != 2 or hist.shape[1] != len(solid.HIST_NAMES) or fb is None
                or fb.shape != (nf, self.s.body.state.size) or len(meta["frame_times"]) != nf
                or len(meta["frame_sha256"]) != nf
                or (meta["has_main"] and arrays.get("main", np.zeros(0)).shape != (st.n,))):
            raise CaseError(f"{path}: the checkpoint's history or frame records do not fit this case; "
                            "run without --resume")
        try:
            frames = io.FrameStore(self.frames_dir, list(zip(meta["frame_steps"], meta["frame_times"], fb)),
                                   digests=meta["frame_sha256"])
        except (OSError, ValueError) as e:
            raise CaseError(f"{path}: {e}; run without --resume") from None
        anim = meta.get("anim")
        if self.anim is not None and anim:
            try:
                self.anim = animation.ContactFrames(self.anim.dir, meta=anim)
            except (KeyError, TypeError, ValueError, AttributeError):
                raise CaseError(f"{path}: checkpoint field 'anim' is not an animation record; "
                                "run without --resume") from None
        for k, a in st.arrays().items():
            a[...] = arrays[f"state.{k}"]
        self.s.body.state[...] = arrays["body"]
        self.hist, self.wall, self.frames = [hist], meta["wall"], frames
        self._main = arrays["main"] if meta["has_main"] else None
        skipped = meta.get("skipped_flight", [])
        if not (isinstance(skipped, list) and all(isinstance(x, list) and len(x) == 2
                                                 and all(isinstance(v, (int, float)) for v in x) for x in skipped)):
            raise CaseError(f"{path}: checkpoint field 'skipped_flight' is not a list of [time, duration]; "
                            "run without --resume")
        self.skipped_flight = [(float(a), float(d)) for a, d in skipped]
        self.checkpoint_step = int(st.step)

    def kept(self) -> str:
        """What a run stopped by a fault of the machine leaves to resume from, in words."""
        if self.checkpoint_step is not None and self.checkpoint_path.is_file():
            return (f"the checkpoint of step {self.checkpoint_step} is kept in {self.checkpoint_path}: "
                    "free space (or fix the folder), then run again with --resume")
        return (f"no checkpoint had been written yet (every output.checkpoint_s = "
                f"{self.s.case['output']['checkpoint_s']!r} s): fix the fault and run again")

    def _handler(self, signum, frame):
        self._signal = signum

    # -- stepping
    def history(self) -> dict:
        h = np.concatenate(self.hist, axis=0) if self.hist else np.zeros((0, len(solid.HIST_NAMES)))
        return {name: h[:, k] for k, name in enumerate(solid.HIST_NAMES)}

    def _store(self):
        st = self.s.state
        f = frame_fields(st)
        self.frames.append(st.step, st.time, f, self.s.body.state)

    def _should_stop(self) -> bool:
        """True when the particle has left contact and, in free flight, can never touch again.

        Checked every few chunks once there has been no contact for numerics.quiet_time:
        the free flight (straight line, constant spin) of the outline is followed until
        the whole particle is above the target's connected body plus the contact range;
        if no piece of the outline comes within reach of the nodes under it on the way
        (impact/flight.py), the run ends. Detached chips are ignored.
        """
        s, st = self.s, self.s.state
        # the cadence follows the step count (not calls), so that a resumed run checks
        # at the same steps as an uninterrupted one
        check = st.step // 50
        if check % 5:
            return False
        h = self.history()
        if h["contacts"].size == 0 or not np.any(h["contacts"] > 0):
            return False
        quiet = s.case["numerics"]["quiet_time"]
        recent = h["time"] > st.time - quiet
        if h["time"][0] > st.time - quiet or np.any(h["contacts"][recent] > 0):
            return False
        b, B = s.body.state, solid.BODY
        if b[B.vy] <= 0.0 and b[B.vx] == 0.0:
            return False
        # The connected body is found once after the contact ends and refreshed now and
        # then: chips only drift away, so membership hardly changes in flight.
        if self._main is None or check % 500 == 0:
            self._main = analysis.main_body(st.x, st.itype, s.node_spacing)
        m = self._main
        # a node's reach: its contact distance crange h_ik (h_ik = (h_i + h)/2, h the particle's
        # boundary points'), and half a fine spacing more
        reach = s.body.range * 0.5 * (st.h[m] + s.h) + 0.5 * s.d
        xm, ym = st.x[0][m], st.x[1][m]
        roof = float((ym + reach).max())
        x0 = float((xm - reach).min())
        nb = int(np.ceil((float((xm + reach).max()) - x0) / s.d)) + 1
        profile = (x0, s.d, flight.reach_profile(xm, ym, reach, x0, s.d, nb))
        if self._outline is None:
            self._outline = flight.outline_points(s.polygon.vertices, 2.0 * s.d)
        touch = flight.first_touch(self._outline, b[B.xc], b[B.yc], b[B.theta], b[B.vx], b[B.vy], b[B.omega],
                                   roof, profile)
        if touch is None:
            self.stop_reason = "the particle left the target and cannot touch it again in free flight"
            return True
        if s.case["numerics"]["skip_return_flight"]:
            self._skip_return_flight()
        return False

    def _skip_return_flight(self) -> None:
        """numerics.skip_return_flight: the particle, in free flight after a contact, will come back
        within reach of the target: move it along its flight (straight line, constant spin) to
        two sampling intervals before the first sampled time at which any node (chips included)
        can be within its reach, and the clock with it, instead of stepping the target meanwhile.
        The target, quiet for numerics.quiet_time already, waits as it is. Done only where that
        skips at least MIN_SKIP_STEPS steps of the last step size."""
        s, st = self.s, self.s.state
        b, B = s.body.state, solid.BODY
        movable = st.itype > 0
        reach = s.body.range * 0.5 * (st.h[movable] + s.h) + 0.5 * s.d
        xm, ym = st.x[0][movable], st.x[1][movable]
        x0 = float((xm - reach).min())
        nb = int(np.ceil((float((xm + reach).max()) - x0) / s.d)) + 1
        profile = (x0, s.d, flight.reach_profile(xm, ym, reach, x0, s.d, nb))
        touch = flight.first_touch(self._outline, b[B.xc], b[B.yc], b[B.theta], b[B.vx], b[B.vy], b[B.omega],
                                   float((ym + reach).max()), profile)
        if touch is None:
            return
        t_skip = touch[0] - 2.0 * touch[1]
        if t_skip < MIN_SKIP_STEPS * float(st.clock[2]):
            return
        b[B.xc] += b[B.vx] * t_skip
        b[B.yc] += b[B.vy] * t_skip
        b[B.theta] += b[B.omega] * t_skip
        st.clock[1] += t_skip
        self.skipped_flight.append((float(st.clock[1]) - t_skip, t_skip))

    def run(self, resume: bool = False) -> "ImpactRun":
        s, st = self.s, self.s.state
        nu, outp = s.case["numerics"], s.case["output"]
        self.out.mkdir(parents=True, exist_ok=True)
        if resume:
            if not self.checkpoint_path.is_file():
                if (self.out / LEGACY_CHECKPOINT).exists():
                    raise CaseError(f"--resume: {self.out / LEGACY_CHECKPOINT} is a Python pickle of an older "
                                    "version; it is not read (loading a pickle can run code): run without --resume")
                raise CaseError(f"--resume: no checkpoint in {self.out}")
            self.load_checkpoint()
        else:  # a fresh start: what an interrupted run left here is no longer valid
            self.frames.clear()
            if self.anim is not None:
                self.anim.clear()
            for name in (CHECKPOINT, LEGACY_CHECKPOINT):
                if (self.out / name).exists():
                    (self.out / name).unlink()
        t_end, max_steps = nu["t_end"], nu["max_steps"]
        frame_dt = t_end / outp["frames"]
        if not self.frames:
            self._store()
        next_frame = (len(self.frames)) * frame_dt
        # signals reach only the main thread (a Dask worker runs tasks in threads: no handlers there)
        main = threading.current_thread() is threading.main_thread()
        old = {sig: signal.signal(sig, self._handler) for sig in (signal.SIGINT, signal.SIGTERM)} if main else {}
        prog = Progress(1, label=s.case["name"], quiet=self.quiet)
        end = ImpactEnd(t_end, nu["quiet_time"], s.y_contact, s.polygon.vertices, s.mass)
        t0 = time.perf_counter() - self.wall
        last_ckpt = time.perf_counter()
        chunk = 50

        steps0 = core.step_timers()
        t_between = 0.0

        def advance(k):
            nonlocal t_between
            t1 = time.perf_counter()
            try:
                h = solid.advance(s.cfg, st, k, body=s.body, box=s.box)
                self.timing["step"] = self.timing.get("step", 0.0) + time.perf_counter() - t1
                return h
            except core.CoreError:
                # the state is that of the failed step (a non-finite one, a node out of the box):
                # no checkpoint of it; the last one written between chunks stays as it was
                raise

        def after(h) -> bool:
            t1 = time.perf_counter()
            try:
                return between(h)
            finally:
                self.timing["between_chunks"] = self.timing.get("between_chunks", 0.0) + time.perf_counter() - t1

        def between(h) -> bool:  # between chunks: frames, progress, the stop test, signals, checkpoints
            nonlocal next_frame, last_ckpt
            self.hist.append(h)
            if self.anim is not None:
                self.anim.offer(st.step, st.time, st.x, st.eps_p, s.body.state, bool(np.any(h[:, _CONTACTS] > 0)))
            if st.time >= next_frame - 1e-15:
                self._store()
                next_frame += frame_dt
            if not self.quiet:
                surf = None if self._main is None else float(st.x[1][self._main].max()) + s.h + 0.5 * s.d
                t_est = end.update(st.time, s.body.state, bool(np.any(h[:, _CONTACTS] > 0)), surf)
                prog.update(st.step, st.time, fraction=st.time / t_est)
            if self._should_stop():
                return True
            if self.interrupt_after_steps is not None and st.step >= self.interrupt_after_steps:
                self._signal = signal.SIGTERM
            if self._signal is not None:
                self.wall = time.perf_counter() - t0
                self.save_checkpoint()
                raise Interrupted(f"stopped by signal {self._signal} at step {st.step} (t = {st.time:.4e} s); "
                                  f"checkpoint written: resume with --resume")
            if time.perf_counter() - last_ckpt > outp["checkpoint_s"]:
                self.wall = time.perf_counter() - t0
                self.save_checkpoint()
                last_ckpt = time.perf_counter()
            return False

        try:
            why = stepping.advance_in_chunks(st, advance, t_end, max_steps or None, chunk, after)
            if why == stepping.STEP_LIMIT:
                self.stop_reason = "the step limit (numerics.max_steps)"
            elif why == stepping.END_TIME:
                self.stop_reason = self.stop_reason or "the end time (numerics.t_end)"
        finally:
            for sig, hnd in old.items():
                signal.signal(sig, hnd)
        if self.frames[-1][0] != st.step:
            self._store()
        steps1 = core.step_timers()
        for name, v in steps1.items():
            key = "step_" + name
            self.timing[key] = self.timing.get(key, 0.0) + v - steps0[name]
        self.wall = time.perf_counter() - t0
        prog.close(st.step, st.time)
        return self


def run_impact(case: dict, out, quiet: bool = False, resume: bool = False, threads: int | None = None) -> dict:
    if threads is not None:
        core.set_threads(threads)
    t1 = time.perf_counter()
    s = setup(case)
    r = ImpactRun(s, out, quiet=quiet)
    r.timing["setup"] = time.perf_counter() - t1
    try:
        r.run(resume=resume)
        return write_results(r)
    except MachineError as exc:  # a full disk, a folder gone: what is computed stays resumable
        raise MachineError(f"{exc}; {r.kept()}") from exc
    except OSError as exc:  # one that no writer named (a folder made or emptied)
        raise MachineError(f"{machine_error(exc, exc.filename or r.out)}; {r.kept()}") from exc


def post(deck_dir, out=None, figures: bool = True) -> dict:
    """results.h5, summary.json and figures from the files erosion-sph wrote in deck_dir.

    Every file is checked before it is used (erosion.io.readers): case.json must be the
    case of deck.nml (its SHA-256 is in the deck's first line), and every table must
    have the columns and, per node, the rows of that case; an error names the file
    and the line."""
    from ..io.readers import read_json, read_rows, read_text

    d = Path(deck_dir)
    if not d.is_dir():
        raise CaseError(f"--post {d}: no such directory")
    if not (d / "frames.dat").is_file():
        raise CaseError(f"--post {d}: no frames.dat: run erosion-sph {d / 'deck.nml'} first")
    c = case_from_json(d / "case.json")
    first = read_text(d / "deck.nml", "--post deck").split("\n", 1)[0]
    if f"case-sha256 {_case_digest(c)}" not in first:
        raise CaseError(f"--post {d}: case.json is not the case of deck.nml (the SHA-256 in its first line "
                        "differs): the files are of another case")
    if not figures:
        c["output"]["gif"] = None
    s = setup(c)
    st = s.state
    nb = len(s.body.state)
    idx = read_rows(d / "frames.dat", "--post frames index", 3 + nb)
    if np.any(idx[:, 0] != np.arange(len(idx))):
        raise CaseError(f"--post frames index {str(d / 'frames.dat')!r}: frame numbers must count 0, 1, 2, ...")
    frames = []
    for row in idx:
        a = read_rows(d / f"frame_{int(row[0]):06d}.dat", "--post frame", len(solid.FRAME), nrows=st.n)
        for name, (attr, k) in POST_FIELDS.items():
            col = a[:, getattr(solid.FRAME, name)]
            if k is None:
                getattr(st, attr)[...] = col
            else:
                getattr(st, attr)[k] = col
        st.clock[0:2] = [row[1], row[2]]
        bstate = np.asarray(row[3:3 + nb], dtype=float)
        f = frame_fields(st)
        frames.append(io.FrameRecord(int(row[1]), float(row[2]), {k: np.array(v, copy=True) for k, v in f.items()},
                                     bstate))
    st.tcon[...] = read_rows(d / "contact.dat", "--post contact", 3, nrows=st.n).T
    s.body.state[...] = frames[-1].body
    run = ImpactRun(s, out or d, quiet=True)
    run.frames = frames
    run.hist = [read_rows(d / "history.dat", "--post history", len(solid.HIST_NAMES))]
    run.stop_reason = "erosion-sph: numerics.t_end or numerics.max_steps"
    return write_results(run)
