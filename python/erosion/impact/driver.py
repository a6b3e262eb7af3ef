"""One impact of a rigid angular particle on the target: set-up, run, results.

The data flow: case -> geometry (polygon, boundary points,
normals, mass, inertia, descriptors) + target lattice -> state arrays ->
loop { core advance ; frame ; progress ; checkpoint } -> results.h5 (+ .xdmf)
-> analysis -> summary.json + figures.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__, core
from ..analysis import measures as analysis
from ..plots import animation
from ..io import checkpoint, files as io
from ..geometry import polygon as geometry
from ..model import materials, solid, stepping
from ..case import CaseError, solid_params
from ..errors import MachineError
from ..io.faults import machine_error
from ..model.particle import build_polygon, read_vertices, round_corners  # noqa: F401  (erosion.impact.build_polygon)
from . import flight
from .end import ImpactEnd
from ..io.progress import Progress
from ..model.solidrun import frame_fields

MM = 1.0e-3
def results_part(c: dict) -> str:
    """The part of a resolved case that its results depend on, as text: a checkpoint resumes
    only the same (the limits and the ensemble's amplitudes do not change a run's results)."""
    return json.dumps({k: v for k, v in c.items() if k not in ("limits", "ensemble")}, sort_keys=True)


CHECKPOINT = "checkpoint.ckpt"   # erosion.io.checkpoint; checkpoint.pkl of older versions is never read
LEGACY_CHECKPOINT = "checkpoint.pkl"


@dataclass
class ImpactSetup:
    case: dict
    cfg: solid.SolidConfig
    state: solid.SolidState
    body: solid.Body
    polygon: geometry.Polygon          # body frame: centroid at the origin, as placed at t = 0
    placement: geometry.Placement
    descriptors: object
    d: float
    h: float
    y_contact: float                   # height of the contact range above the top nodes
    thickness: float
    box: tuple
    mass: float                        # per unit thickness
    inertia: float
    spacing: np.ndarray | None = None  # graded target: each node's cell size (None: d everywhere)
    t_start: float = 0.0               # numerics.skip_flight: the time the SPH steps begin at

    @property
    def node_spacing(self):
        """Each node's cell size (n,), or the scalar d of a uniform target."""
        return self.d if self.spacing is None else self.spacing


def setup(case: dict) -> ImpactSetup:
    """Target lattice, rigid body and solver configuration of a resolved case."""
    from .guards import check_case
    from ..model.lattice import target_block

    check_case(case)  # sanity and resources before anything of the run's size is allocated
    t, p, im, nu, ct = case["target"], case["particle"], case["impact"], case["numerics"], case["contact"]
    d = t["spacing_mm"] * MM
    h = t["h_factor"] * d
    strength = solid.STRENGTH[t["strength"]]
    damage = solid.DAMAGE[t.get("damage", "none")]
    if damage and strength == 0:
        raise CaseError("target.damage = 'johnson-cook' needs a plastic target: target.strength = 'elastic' "
                        "has no plastic strain (use johnson-cook or perfectly-plastic)")
    if t.get("damage_length_mm", 0.0) > 0.0 and t.get("damage_spacing_mm", 0.0) > 0.0:
        raise CaseError(f"target.damage_length_mm = {t['damage_length_mm']!r} (the nonlocal damage) and "
                        f"target.damage_spacing_mm = {t['damage_spacing_mm']!r} (eps_f scaled by the spacing) "
                        "exclude each other: set one of them to 0")
    try:  # the core's parameters of the case's keys (case.SOLID_KEYS), the rest the material's
        cfg = solid.SolidConfig.from_material(t["material"], dim=2, **solid_params(case))
    except ValueError as exc:
        raise CaseError(f"target.damage = {t['damage']!r}: {exc}") from None
    length, depth = t["length_mm"] * MM, t["depth_mm"] * MM
    graded = t["grading"] == "graded"
    if graded:  # built once the particle is placed (the fine zone follows it); its top row is fine
        st, y_top = None, -0.5 * d
    else:
        st = target_block(cfg, length, depth, d, h_over_d=t["h_factor"], fixed_layers=t["fixed_layers"],
                          fixed_sides=t["fixed_sides"])
        y_top = float(st.x[1].max())
    poly = build_polygon(p)
    # the contact distance: h_ik (the paper's; h_ik = h on the top nodes), or a number of local spacings
    crange = 1.0 if ct["range"] == "h" else ct["range_spacings"] / t["h_factor"]
    y_contact = y_top + crange * h  # boundary points interact with nodes within crange h_ik
    gap = im["gap_mm"] * MM
    try:
        pl = geometry.place(poly, im["orientation_deg"], im["angle_deg"], im["speed"], y_contact + gap,
                            reference_vertex=p["reference_vertex"])
    except geometry.GeometryError as exc:
        raise CaseError(f"particle/impact: {exc}") from None
    desc = pl.descriptors()
    shift = im["x_mm"] * MM - desc.point[0]
    verts = pl.vertices + np.array([shift, 0.0])
    centroid = pl.centroid + np.array([shift, 0.0])
    placed = geometry.Polygon.from_vertices(verts)
    if verts[:, 1].min() < y_contact - 1e-12:
        raise CaseError("the particle starts inside the target's contact range: increase impact.gap_mm")
    density = p["density"] or materials.particle_density(p["material"])
    spacing = (p["boundary_spacing_mm"] or t["spacing_mm"] * min(1.0, crange * t["h_factor"])) * MM
    # rounded corners (particle.corner_radius_mm): the outline, its mass, inertia and centroid and the
    # boundary points follow the fillets; the descriptors, the placement and the corner tags the sharp corners
    outline, reach = round_corners(placed, p, spacing)
    bp = geometry.boundary_points(outline, spacing)
    mp = geometry.mass_properties(outline, density, 1.0)  # per unit thickness
    if outline is not placed:
        centroid = np.array(mp.centroid)
    spacing = None
    if graded:
        st, spacing = graded_target(t, cfg, d, im["x_mm"] * MM, pl.velocity, mp.mass,
                                    (float(verts[:, 0].min()), float(verts[:, 0].max())))
    # each boundary point within h of a vertex is tagged with it (1-based): impacts are told
    # apart by the corner that touches (analysis.vertex_impacts)
    dist = np.linalg.norm(bp.points[:, None, :] - verts[None, :, :], axis=2)
    near = np.argmin(dist, axis=1)
    # (a rounded corner: within h of its arc, i.e. of the sharp vertex plus the arc's tangent length)
    corners = np.where(dist[np.arange(near.size), near] <= (h + reach[near]) * (1 + 1e-9), near + 1, 0)
    body = solid.Body(points=(bp.points - centroid).T, normals=bp.normals.T, h=h, mass=mp.mass,
                      corners=corners, inertia=mp.moment_of_inertia, mode=1, chi=ct["chi"], mu=ct["friction"],
                      model=solid.CONTACT[ct["model"]], range=crange)
    B = solid.BODY
    body.state[[B.xc, B.yc]] = centroid
    body.state[[B.vx, B.vy]] = pl.velocity
    body.state[B.omega] = im["omega"]
    box = (-3 * length, 3 * length, -3 * depth - length, 3 * length)
    body_frame = geometry.Polygon.from_vertices(outline.vertices - centroid)
    t_start = 0.0
    if nu["skip_flight"]:
        t_start = flight_to(body_frame.vertices, body.state, y_contact + d, nu["t_end"])
        body.state[[B.xc, B.yc]] += t_start * body.state[[B.vx, B.vy]]
        body.state[B.theta] += t_start * body.state[B.omega]
        st.clock[1] = t_start
    return ImpactSetup(case, cfg, st, body, body_frame, pl, desc, d, h, y_contact, p["thickness_mm"] * MM, box,
                       mp.mass, mp.moment_of_inertia, spacing, t_start)


def flight_to(vertices_body, bstate, level: float, t_max: float) -> float:
    """The time at which the particle, in free flight from bstate (straight line,
    constant spin), first brings its lowest vertex down to y = level (t_max if it
    never does within t_max; 0 if it is there already).

    Conservative: each step moves the time on by the remaining height over the
    fastest rate at which the lowest point can fall, |vy| + |omega| R (R the largest
    vertex radius), so the time found is never past the crossing; the iteration
    stops within 1e-6 of the height it started from.
    """
    B = solid.BODY
    rel = np.asarray(vertices_body, dtype=float)
    xc, yc, vx, vy, th, om = (float(bstate[getattr(B, k)]) for k in ("xc", "yc", "vx", "vy", "theta", "omega"))
    rate = abs(vy) + abs(om) * float(np.hypot(rel[:, 0], rel[:, 1]).max())
    if rate <= 0.0:
        return 0.0

    def above(t):
        return float(geometry.pose(rel, xc + vx * t, yc + vy * t, th + om * t)[:, 1].min()) - level

    t, g = 0.0, above(0.0)
    tol = 1e-6 * max(g, 0.0)
    for _ in range(100000):
        if g <= tol or t >= t_max:
            break
        t = min(t + g / rate, t_max)
        g = above(t)
    return max(t, 0.0)


def graded_target(t: dict, cfg: solid.SolidConfig, d: float, x_vertex: float, velocity, mass: float, extent):
    """The graded target block of a case's [target] table (erosion.model.lattice): (state, local spacing)."""
    from ..model import lattice

    zone, zdepth = lattice.fine_zone(x_vertex, velocity, mass, cfg, d, extent)
    if t["fine_from_mm"] < t["fine_to_mm"]:
        zone = (t["fine_from_mm"] * MM, t["fine_to_mm"] * MM)
    if t["fine_depth_mm"] > 0:
        zdepth = t["fine_depth_mm"] * MM
    try:
        return lattice.graded_block(cfg, t["length_mm"] * MM, t["depth_mm"] * MM, d, zone, zdepth,
                                    levels=t["levels"], band=t["band_layers"], h_over_d=t["h_factor"],
                                    fixed_layers=t["fixed_layers"], fixed_sides=t["fixed_sides"])
    except ValueError as exc:
        raise CaseError(f"target: {exc}") from None


def body_vertices(s: ImpactSetup, bstate) -> np.ndarray:
    """Vertices (N, 2) of the particle at body state bstate."""
    B = solid.BODY
    return geometry.pose(s.polygon.vertices, bstate[B.xc], bstate[B.yc], bstate[B.theta])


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


def write_results(run: ImpactRun) -> dict:
    """results.h5 (+ .xdmf), summary.json and figures of a finished run."""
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


# ---------------------------------------------------------------- decks for erosion-sph
def _nml(v) -> str:
    if isinstance(v, bool):
        return ".true." if v else ".false."
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return "'" + str(v) + "'"


def write_deck(case: dict, deck_dir) -> Path:
    """A deck that ``erosion-sph DIR/deck.nml`` runs to the same result as this case.

    The run goes to numerics.t_end (or numerics.max_steps): the free-flight
    stop of the Python driver is not in the program.
    """
    if case["numerics"]["skip_flight"]:
        raise CaseError("--deck: numerics.skip_flight = true is not supported by erosion-sph decks (the program "
                        "starts at t = 0); set it false (the same run, with the flight stepped)")
    if case["numerics"]["skip_return_flight"]:
        raise CaseError("--deck: numerics.skip_return_flight = true is not supported by erosion-sph decks (the "
                        "program steps every flight); set it false")
    s = setup(case)
    d = Path(deck_dir)
    d.mkdir(parents=True, exist_ok=True)
    st, b = s.state, s.body
    lines = [f"{st.n:d}"]
    for i in range(st.n):
        vals = (st.x[0, i], st.x[1, i], st.v[0, i], st.v[1, i], st.mass[i], st.rho[i], st.e[i], st.h[i])
        lines.append(f"{i + 1} {int(st.itype[i])} " + " ".join(repr(float(a)) for a in vals))
    io.write_text(d / "target.dat", "\n".join(lines) + "\n")
    if np.any(st.gcor):  # a graded target's pair correction (erosion.model.consistency)
        io.write_text(d / "gcor.dat", "\n".join(f"{i + 1} {float(st.gcor[0, i])!r} {float(st.gcor[1, i])!r}"
                                                for i in range(st.n)) + "\n")
    else:
        (d / "gcor.dat").unlink(missing_ok=True)  # none: not one left from an earlier deck
    lines = [f"{b.points.shape[1]:d}"]
    for k in range(b.points.shape[1]):
        lines.append(" ".join(repr(float(a)) for a in (*b.points[:, k], *b.normals[:, k])) + f" {int(b.corners[k])}")
    io.write_text(d / "body.dat", "\n".join(lines) + "\n")
    nu = case["numerics"]
    run = {"mode": "solid", "t_end": nu["t_end"], "max_steps": nu["max_steps"], "n_frames": case["output"]["frames"],
           "chunk": 50}
    if s.cfg.damage:
        raise CaseError("--deck: target.damage = 'johnson-cook' is not supported by erosion-sph decks yet "
                        "(run the case with python -m erosion.run)")
    cfg = {k: v for k, v in s.cfg.as_dict().items()
           if k not in ("dim", "damage", "damage_href", "damage_length") and k not in solid.DAMAGE_KEYS}
    body = {"bmode": int(b.mode), "hb": b.h, "mass_b": b.mass, "inertia": b.inertia, "chi": b.chi, "mu": b.mu,
            "model": int(b.model),
            **{k: b.state[getattr(solid.BODY, k)] for k in ("xc", "yc", "vx", "vy", "theta", "omega")}}
    if b.range != 1.0:
        body["crange"] = b.range
    out = [f"! erosion-sph deck for impact case {case['name']} (erosion {__version__}) case-sha256 {_case_digest(case)}",
           "&run"]
    out += [f"  {k} = {_nml(v)}" for k, v in run.items()]
    out.append("  box = " + ", ".join(repr(float(a)) for a in s.box))
    out += ["/", "&solid"] + [f"  {k} = {_nml(v)}" for k, v in cfg.items()] + ["/", "&body"]
    out += [f"  {k} = {_nml(v)}" for k, v in body.items()] + ["/"]
    io.write_text(d / "deck.nml", "\n".join(out) + "\n")
    io.write_json(d / "case.json", case)
    return d / "deck.nml"


def _case_digest(case: dict) -> str:
    import hashlib

    return hashlib.sha256(json.dumps(io._jsonable(case), sort_keys=True).encode()).hexdigest()


#: erosion-sph's per-node frame columns (the core's FRAME_NAMES) -> (state array, its row or None);
#: tests/unit/test_records.py checks that every column has an entry and every entry a column
POST_FIELDS = {"x": ("x", 0), "y": ("x", 1), "vx": ("v", 0), "vy": ("v", 1), "rho": ("rho", None), "p": ("p", None),
               "e": ("e", None), "tau_xx": ("tau", 0), "tau_yy": ("tau", 1), "tau_xy": ("tau", 2),
               "tau_zz": ("tau", 3), "eps_p": ("eps_p", None), "eps_rate": ("eps_rate", None),
               "temp": ("temp", None)}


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


def case_from_json(path) -> dict:
    from ..case import resolve
    from ..io.readers import read_json

    data = read_json(path, "case record")
    try:
        return resolve(data)
    except CaseError as exc:
        raise CaseError(f"case record {str(path)!r}: {exc}") from None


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
