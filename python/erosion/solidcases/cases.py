"""Built-in verification cases of the solid target: elastic-wave, rings, punch.

Each writes results.h5 (+ .xdmf), summary.json and PNG figures into its
output directory and returns its summary. Reference numbers: docs/definitions.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import __version__, core
from ..io import files as io
from ..model import solid
from ..model.lattice import target_block  # noqa: F401  (erosion.verification.target_block)
from ..model.solidrun import SolidRun


def _override(cfg: solid.SolidConfig, over: dict) -> solid.SolidConfig:
    """Apply --set overrides to a configuration after the case has built it (type-checked)."""
    fields = solid.SolidConfig.__dataclass_fields__
    for k, v in over.items():
        if k not in fields or k == "dim":
            raise ValueError(f"unknown key {k!r}")
        cur = getattr(cfg, k)
        if isinstance(cur, bool):
            if not isinstance(v, bool):
                raise ValueError(f"{k} = {v!r}: must be true or false")
        elif isinstance(cur, int):
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f"{k} = {v!r}: must be an integer")
        else:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{k} = {v!r}: must be a number")
            v = float(v)
        setattr(cfg, k, v)
    return cfg


def _finish(out: Path, name: str, run: SolidRun, summary: dict, resolved: dict) -> dict:
    w = io.ResultsWriter(out / "results.h5", name, resolved)
    try:
        for step, time, fields, _ in run.frames:
            w.add_frame(step, time, fields)
        hist = run.history()
        w.add_group("history", hist)
        w.close()
    except BaseException:
        w.abort()
        raise
    base = {"case": name, "erosion_version": __version__, "n_particles": int(run.state.n),
            "n_steps": int(run.state.step), "t_end": run.state.time, "wall_time_s": run.wall,
            "threads": core.threads(),
            "particle_steps_per_s": run.state.n * run.state.step / run.wall if run.wall > 0 else None}
    base.update(summary)
    io.write_json(out / "summary.json", base)
    return base


# ------------------------------------------------------------ elastic wave
def elastic_wave(out, n: int = 2000, d: float = 1.0e-4, dv: float = 2.0, h_over_d: float = 2.0,
                 material: str = "ofhc-copper", quiet: bool = False, figures: bool = True,
                 max_steps: int | None = None, **over) -> dict:
    """Uniaxial-strain wave in a copper column (1D): two halves meet at relative speed dv.

    Two compressive fronts run outwards from the middle at c_L = sqrt((K + 4G/3)/rho0),
    leaving sigma_xx = -rho0 c_L dv/2 and v = 0 behind them.
    """
    out = Path(out)
    cfg = _override(solid.SolidConfig.from_material(material, dim=1), over)
    L = n * d
    x = ((np.arange(n) + 0.5) * d)[None, :]
    v = np.where(x < L / 2, 0.5 * dv, -0.5 * dv)
    st = solid.SolidState(x=x, v=v, mass=np.full(n, cfg.rho0 * d), rho=np.full(n, cfg.rho0),
                          h=np.full(n, h_over_d * d), itype=np.ones(n), t_ref=cfg.t_ref)
    c_l = cfg.longitudinal_speed
    t_end = 0.3 * L / c_l  # fronts travel 0.3 L: far from the free ends
    e0 = st.kinetic_energy() + st.internal_energy()
    run = SolidRun(cfg, st, t_end=t_end, n_frames=12, chunk=40, label="elastic-wave", quiet=quiet,
                   max_steps=max_steps).run()
    plateau = -cfg.rho0 * c_l * 0.5 * dv
    times, fronts, behind = [], [], []
    for step, t, f, _ in run.frames[1:]:
        xs, sig = f["x"][0], -f["p"] + f["stress"][:, 0]
        m = xs > L / 2
        xr, sr = xs[m], sig[m]
        idx = np.where(sr < 0.5 * plateau)[0]
        if idx.size == 0 or idx.max() + 1 >= xr.size:
            continue
        i = idx.max()
        front = xr[i] + (0.5 * plateau - sr[i]) * (xr[i + 1] - xr[i]) / (sr[i + 1] - sr[i]) - L / 2
        times.append(t)
        fronts.append(front)
        mb = (xr - L / 2 > 0.2 * front) & (xr - L / 2 < 0.7 * front)
        behind.append(sr[mb].mean())
    speed = float(np.polyfit(times, fronts, 1)[0]) if len(times) >= 2 else float("nan")
    hist = run.history()
    etot = hist["target_kinetic"] + hist["target_internal"]
    summary = {"c_longitudinal": c_l, "wave_speed": speed, "wave_speed_error": speed / c_l - 1.0,
               "stress_expected": plateau,
               "stress_behind_front": float(np.mean(behind[len(behind) // 2:])) if behind else float("nan"),
               "stress_error": float(np.mean(behind[len(behind) // 2:]) / plateau - 1.0) if behind else float("nan"),
               "energy_drift_max": float(np.max(np.abs(etot / e0 - 1.0))), "h_over_d": h_over_d, "dv": dv}
    resolved = {"case": "elastic-wave", "material": material, "n": n, "d": d, "dv": dv, "h_over_d": h_over_d,
                "t_end": t_end,
                "solid": cfg.as_dict()}
    out.mkdir(parents=True, exist_ok=True)
    summary = _finish(out, "elastic-wave", run, summary, resolved)
    if figures:
        from . import plots

        plots.elastic_wave(out / "elastic_wave.png", run, L, plateau, c_l)
    return summary


# ------------------------------------------------------------ colliding rings
def ring_positions(cx: float, r_in: float, r_out: float, dx: float) -> np.ndarray:
    g = np.arange(-r_out, r_out + dx / 2, dx)
    gx, gy = np.meshgrid(g, g, indexing="ij")
    r = np.hypot(gx, gy)
    m = (r >= r_in) & (r <= r_out)
    return np.stack([gx[m] + cx, gy[m]])


def rings(out, dx: float = 1.0e-3, art_stress: bool = True, t_end: float = 4.0e-4, quiet: bool = False,
          figures: bool = True, max_steps: int | None = None, **over) -> dict:
    """Colliding rubber rings (Gray, Monaghan & Swift 2001; docs/definitions.md)."""
    out = Path(out)
    e_mod, nu, rho0 = 1.0e7, 0.3975, 1.0
    k_mod = e_mod / (3 * (1 - 2 * nu))
    g_mod = e_mod / (2 * (1 + nu))
    c0 = float(np.sqrt(k_mod / rho0))
    a = ring_positions(-0.041, 0.03, 0.04, dx)
    b = ring_positions(0.041, 0.03, 0.04, dx)
    x = np.concatenate([a, b], axis=1)
    n, na = x.shape[1], a.shape[1]
    vx = np.concatenate([np.full(na, 0.059 * c0), np.full(n - na, -0.059 * c0)])
    cfg = _override(solid.SolidConfig(dim=2, eos=2, rho0=rho0, c0=c0, shear_modulus=g_mod, strength=0,
                                      art_stress=art_stress, as_eps=0.3, as_n=4.0, as_dp=dx), over)
    st = solid.SolidState(x=x, v=np.stack([vx, np.zeros(n)]), mass=np.full(n, rho0 * dx * dx),
                          rho=np.full(n, rho0), h=np.full(n, 1.5 * dx), itype=np.ones(n))
    e0 = st.kinetic_energy()
    p0 = np.sum(st.mass * st.v, axis=1)
    run = SolidRun(cfg, st, t_end=t_end, n_frames=8, chunk=100, label="rings", quiet=quiet,
                   max_steps=max_steps).run()
    hist = run.history()
    etot = hist["target_kinetic"] + hist["target_internal"]
    p1 = np.sum(st.mass * st.v, axis=1)
    left = np.arange(n) < na
    # Whole rings: every particle keeps a neighbour within 1.5 dx (no fragments).
    from ..analysis.measures import connected_components

    lab = connected_components(st.x, 1.6 * dx)
    ncomp = len(set(lab))
    # The two largest connected bodies, whatever particles they hold: are they apart, moving apart?
    vals, counts = np.unique(lab, return_counts=True)
    big = vals[np.argsort(counts)[::-1][:2]]
    if big.size == 2:
        a_, b_ = (lab == big[0]), (lab == big[1])
        if st.x[0][a_].mean() > st.x[0][b_].mean():
            a_, b_ = b_, a_
        gap = float(st.x[0][b_].min() - st.x[0][a_].max())
        moving_apart = float(np.mean(st.v[0][b_]) - np.mean(st.v[0][a_])) > 0.0
        exchanged = int(np.sum(a_ & ~left) + np.sum(b_ & left))
    else:
        gap, moving_apart, exchanged = float("nan"), False, 0
    summary = {"art_stress": art_stress, "approach_speed_each": 0.059 * c0, "c0": c0,
               "momentum_initial": p0, "momentum_final": p1,
               "momentum_change_max": float(np.max(np.abs(p1 - p0))),
               "momentum_scale": float(np.sum(st.mass) * 0.059 * c0),
               "energy_change_max": float(np.max(np.abs(etot / e0 - 1.0))),
               "rebound_speed_left": float(-np.mean(st.v[0][left])),
               "gap_final": gap, "separated": bool(gap > 0.0 and moving_apart),
               "fragments": ncomp, "particles_exchanged": exchanged}
    resolved = {"case": "rings" if cfg.art_stress else "rings-no-artificial-stress", "dx": dx, "t_end": t_end,
                "art_stress": cfg.art_stress, "solid": cfg.as_dict()}
    out.mkdir(parents=True, exist_ok=True)
    name = "rings" if cfg.art_stress else "rings-no-artificial-stress"
    summary = _finish(out, name, run, summary, resolved)
    if figures:
        from . import plots

        plots.rings(out / "rings.png", run)
    return summary


# ------------------------------------------------------------ flat punch
def rectangle_body(width: float, height: float, spacing: float, h: float, y_bottom: float,
                   speed: float, density: float = 7850.0) -> solid.Body:
    """A rigid rectangle (flat punch) with boundary points along its outline, moving down."""
    from ..geometry import polygon as geometry

    verts = np.array([[-width / 2, 0.0], [width / 2, 0.0], [width / 2, height], [-width / 2, height]])
    poly = geometry.Polygon.from_vertices(verts)
    pts, nrm = geometry.boundary_points(poly, spacing)[:2]
    c = np.asarray(poly.centroid)
    body = solid.Body(points=(pts - c).T, normals=nrm.T, h=h, mass=density * poly.area,
                      inertia=density * poly.polar_moment, mode=2)
    body.state[[solid.BODY.xc, solid.BODY.yc]] = [c[0], y_bottom + c[1]]
    body.state[solid.BODY.vy] = -speed
    return body


def punch(out, width: float = 1.0e-3, d: float = 0.05e-3, speed: float = 4.0, depth_ratio: float = 0.1,
          material: str = "ofhc-copper", yield_stress: float | None = None, quiet: bool = False,
          figures: bool = True, max_steps: int | None = None, **over) -> dict:
    """A rigid flat punch pressed into the target (plane strain).

    Perfectly plastic copper (sigma_y = JC A unless yield_stress is given); the
    mean contact pressure is compared with the rigid-plastic value (2 + pi) k,
    k = sigma_y / sqrt(3) (Prandtl). The punch speed ramps up over the first
    fifth of the run to limit the impact wave.
    """
    out = Path(out)
    cfg = _override(solid.SolidConfig.from_material(material, strength=2), over)
    if yield_stress is not None:
        cfg.jc_a = float(yield_stress)
    length, depth = 8 * width, 4 * width
    st = target_block(cfg, length, depth, d)
    h = 1.2 * d
    # The contact acts within h_ik = h of the nodes: the punch face starts at
    # y_top + h, touching the top row (y_top = -d/2); penetration is measured from there.
    y_touch = float(st.x[1].max()) + h
    body = rectangle_body(width, 2 * width, d, h, y_bottom=y_touch, speed=0.0)
    t_end = depth_ratio * width / speed / 0.9
    ramp = 0.2 * t_end
    k_shear = cfg.jc_a / np.sqrt(3.0)
    p_ref = (2 + np.pi) * k_shear

    def drive(r):
        body.state[solid.BODY.vy] = -speed * min(1.0, r.state.time / ramp)
        return False

    box = (-length, length, -2 * depth, depth)
    run = SolidRun(cfg, st, body=body, t_end=t_end, n_frames=10, chunk=25, box=box, label="punch", quiet=quiet,
                   max_steps=max_steps)
    run.run(stop=drive)
    hist = run.history()
    pen = y_touch - (hist["yc"] - width)  # the centroid is width above the face
    pressure = hist["fy"] / width  # the target pushes the punch up
    sel = (pen > 0.5 * depth_ratio * width) & (pen <= depth_ratio * width)
    p_mean = float(np.mean(pressure[sel])) if np.any(sel) else float("nan")
    # pile-up: the highest rise of the top surface beside the punch (above its initial top row)
    beside = (st.itype > 0) & (np.abs(st.x[0]) > 0.5 * width)
    pile = float(st.x[1][beside].max() - (y_touch - h))
    summary = {"yield_stress": cfg.jc_a, "k": k_shear, "prandtl_pressure": p_ref,
               "mean_contact_pressure": p_mean, "pressure_ratio": p_mean / p_ref,
               "penetration_final": float(pen[-1]), "pile_up_height": pile,
               "max_plastic_strain": float(st.eps_p.max()),
               "plastic_nodes": int(np.sum(st.eps_p > 1e-4))}
    resolved = {"case": "punch", "material": material, "width": width, "d": d, "speed": speed,
                "depth_ratio": depth_ratio, "yield_stress": cfg.jc_a, "t_end": t_end, "solid": cfg.as_dict()}
    out.mkdir(parents=True, exist_ok=True)
    summary = _finish(out, "punch", run, summary, resolved)
    if figures:
        from . import plots

        outline = body.outline_world()
        for field, label, fname in (("eps_p", "equivalent plastic strain", "punch_plastic_strain.png"),
                                    ("von_mises", "von Mises stress (Pa)", "punch_von_mises.png"),
                                    ("p", "pressure (Pa)", "punch_pressure.png")):
            vals = getattr(st, field) if field != "von_mises" else st.von_mises()
            plots.target_field(out / fname, st.x, vals, label, f"flat punch, penetration {pen[-1] * 1e3:.3f} mm",
                               outline=outline)
        plots.punch_pressure(out / "punch_pressure_history.png", pen / width, pressure / p_ref)
    return summary
