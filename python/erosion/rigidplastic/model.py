"""The rigid-plastic model of one impact: a second, independent model of the same case.

After Hutchings (1977, square plates) and Papini & Spelt (2000, angular
particles); derivation, choices and the comparison with the SPH in
docs/rigid-plastic.md.

* The particle is a rigid polygon (plane strain, per unit thickness: mass
  m = rho A, moment of inertia I = rho J about the centroid, from
  :mod:`erosion.geometry.polygon`), state (x, y, vx, vy, theta, omega).
* The target is rigid-perfectly plastic with flow pressure P (the dynamic
  hardness), held by columns on a uniform grid (no material beyond the
  target's length): column x has been swept from lo(x) to hi(x), material is
  y < 0 outside that interval (:class:`Surface`). After every accepted step
  the region the outline swept (its end position and its vertices' paths) is
  removed.
* An element ds of the outline that lies in the material (as the step's
  start left it) and moves into it (u . n > 0, u = v + omega x r, n the
  outward normal) carries the traction -P n ds, and, with a friction
  coefficient mu, -mu P t ds against the slip (t the tangent in the
  direction of the slip). Per edge these integrals are exact: u . n is
  linear along an edge, u . t is constant, the surface is piecewise linear.
* m dv/dt = sum of the tractions, I domega/dt = sum of r x traction; an
  embedded Runge-Kutta 5(4) pair (Dormand & Prince 1980) with error control
  integrates it; the run ends when no element is active and the particle can
  no longer touch the surface in free flight (or comes to rest in it).
* Energy: the kinetic energy lost equals P times the swept crater area plus
  the friction work (per unit thickness), up to the integration error.

The parts: erosion.rigidplastic.surface (the target's columns), .contact (the tractions) and
.integrate (simulate: the integrator, numpy or compiled); this module sets a case up, runs it
and writes its summary. Every name of the parts is importable from here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..geometry import polygon as geometry
from ..io import files as io
from ..model import materials
from ..case import CaseError
from .contact import Tractions, _below, tractions, world_vertices  # noqa: F401
from .integrate import (CORNER_FRACTION, ENGINES, HIST, _A, _B4, _B5, _C, _E, _STOPS, Result,  # noqa: F401
                        _deepest, _hermite, _path_vertices, _simulate_fortran, _sweep, simulate)
from .surface import Surface

MM = 1.0e-3

#: Tabor's constraint factor: hardness = C x flow stress in fully plastic indentation (Tabor 1951)
TABOR_FACTOR = 3.0
#: Tabor's representative strain of an indentation by a pyramid (Tabor 1951: 0.08 for Vickers)
REPRESENTATIVE_STRAIN = 0.08
#: representative strain rate of these impacts [1/s]: speed / crater size, 1e4 (the 5 mm
#: validation particle) to 1e6 (the 400 um study particles); the geometric mean
REPRESENTATIVE_RATE = 1.0e5


def flow_pressure_estimate(material: str) -> float:
    """A priori flow pressure P [Pa] of a target material: Tabor's 3 x flow stress.

    P = 3 (A + B eps_r^n)(1 + C ln(rate_r / rate_0)) with the material's
    Johnson-Cook constants (Johnson & Cook 1983), eps_r = 0.08 (Tabor's
    representative strain of an indentation, Tabor 1951), rate_r = 1e5 1/s,
    at the reference temperature (no thermal softening). For OFHC copper
    this is 863 MPa.
    """
    m = materials.target(material)
    if m.get("strength") != "johnson-cook":
        raise CaseError(f"target.material = {material!r}: no Johnson-Cook data to estimate the flow pressure; "
                        "set rigid_plastic.flow_pressure")
    sigma = (m["jc_a"] + m["jc_b"] * REPRESENTATIVE_STRAIN ** m["jc_n"]) * \
        (1.0 + m["jc_c"] * math.log(REPRESENTATIVE_RATE / m["eps_rate_0"]))
    return TABOR_FACTOR * sigma


# ---------------------------------------------------------------- a case
@dataclass
class Setup:
    case: dict
    verts: np.ndarray            # body frame, CCW
    state0: np.ndarray
    mass: float                  # per unit thickness
    inertia: float
    thickness: float
    P: float
    mu: float
    descriptors: object
    x_range: tuple
    grid: float


def setup(case: dict) -> Setup:
    """The particle placed as the SPH places it (same vertex, x and velocity), over a flat surface y = 0."""
    from ..model.particle import build_polygon

    p, im, t, rp = case["particle"], case["impact"], case["target"], case["rigid_plastic"]
    poly = build_polygon(p)
    gap = im["gap_mm"] * MM
    try:
        pl = geometry.place(poly, im["orientation_deg"], im["angle_deg"], im["speed"], gap,
                            reference_vertex=p["reference_vertex"])
    except geometry.GeometryError as exc:
        raise CaseError(f"particle/impact: {exc}") from None
    desc = pl.descriptors()
    shift = np.array([im["x_mm"] * MM - desc.point[0], 0.0])
    length = t["length_mm"] * MM
    if not (-length / 2 < im["x_mm"] * MM < length / 2):
        raise CaseError(f"impact.x_mm = {im['x_mm']}: the impacting vertex must start above the target "
                        f"(x from {-length / 2 / MM:.3f} to {length / 2 / MM:.3f} mm)")
    centroid = pl.centroid + shift
    density = p["density"] or materials.particle_density(p["material"])
    mp = geometry.mass_properties(pl.polygon, density, 1.0)
    P = rp["flow_pressure"] or flow_pressure_estimate(t["material"])
    dmax = poly.feret_diameters[1]
    grid = rp["grid_mm"] * MM or dmax / 2000.0
    state0 = np.array([centroid[0], centroid[1], pl.velocity[0], pl.velocity[1], 0.0, im["omega"]])
    return Setup(case, np.asarray(pl.vertices) - pl.centroid, state0, mp.mass, mp.moment_of_inertia,
                 p["thickness_mm"] * MM, float(P), case["contact"]["friction"], desc, (-length / 2, length / 2),
                 grid)


def run(s: Setup, engine: str = "fortran") -> Result:
    surf = Surface(s.x_range[0], s.x_range[1], s.grid)
    return simulate(s.verts, s.state0, s.mass, s.inertia, s.P, surf, mu=s.mu, rtol=s.case["rigid_plastic"]["rtol"],
                    engine=engine)


def summary(s: Setup, r: Result) -> dict:
    """summary.json of a rigid-plastic run: the SPH's keys where they mean the same (SI units)."""
    from ..analysis import measures as analysis

    b0, b = s.state0, r.state
    v_i, v_r = math.hypot(b0[2], b0[3]), math.hypot(b[2], b[3])
    e_i = 0.5 * s.mass * v_i**2 + 0.5 * s.inertia * b0[5] ** 2
    e_r = 0.5 * s.mass * v_r**2 + 0.5 * s.inertia * b[5] ** 2
    direction = 1.0 if b0[2] >= 0 else -1.0
    surf = r.surface
    m = analysis.crater_measures(surf.x, surf.s, surf.dx)
    m["crater_area"] = surf.swept_area()
    h = r.hist
    hits = analysis.vertex_impacts(h["corners"], h["time"])
    eps = analysis.contact_episodes(h["contact_length"], h["time"], min_gap=5e-6)
    plastic = s.P * m["crater_area"]  # the swept area
    bt = s.thickness
    out = {
        "case": s.case["name"], "erosion_version": __version__, "summary_version": analysis.SUMMARY_VERSION,
        "model": "rigid-plastic",
        "flow_pressure": s.P, "friction": s.mu,
        "n_steps": r.n_steps, "n_rejected_steps": r.n_rejected, "t_end": float(h["time"][-1]),
        "wall_time_s": r.wall, "stop_reason": r.stop_reason, "grid_spacing": surf.dx,
        "rebound_speed": float(v_r),
        "rebound_angle_deg": float(np.degrees(np.arctan2(b[3], direction * b[2]))),
        "rebound_omega": float(direction * b[5]),
        "rebound_velocity": [float(b[2]), float(b[3])],
        "energy_loss": float(1.0 - e_r / e_i),
        "particle_energy_initial_per_thickness": float(e_i),
        "particle_energy_final_per_thickness": float(e_r),
        "plastic_work_per_thickness": float(plastic),
        "friction_work_per_thickness": r.friction_work,
        "energy_balance_error": float((e_i - e_r - plastic - r.friction_work) / e_i),
        "crater_depth": float(max(m["crater_depth"], -r.deepest)),
        "crater_length": m["crater_length"], "crater_area": m["crater_area"],
        "crater_volume": m["crater_area"] * bt, "craters": m["craters"],
        "overhang_area": surf.overhang_area(),
        "swept_area_integral": r.cut_area,
        "contact_episodes": len(hits),
        "impacts": hits,
        "contact_intervals": [[float(a), float(c)] for a, c in eps],
        "rake_angle_deg": float(s.descriptors.rake_deg), "angularity_deg": float(s.descriptors.angularity_deg),
        "offset_angle_deg": float(s.descriptors.offset_deg), "impacting_vertex": int(s.descriptors.vertex),
        "particle_mass": float(s.mass * bt), "particle_inertia": float(s.inertia * bt), "thickness": bt,
    }
    out["mechanism"] = classify(out, radius=float(np.hypot(s.verts[:, 0], s.verts[:, 1]).max()), speed=v_i)
    return out


def classify(r: dict, radius: float, speed: float) -> str:
    """Mechanism of a rigid-plastic impact, from the rotation (Hutchings 1977, square plates).

    There are no lips and no chips in this model (docs/rigid-plastic.md), so the
    SPH's rules (analysis.classify) reduce to the sense of rotation:
    prying-off (backward, rebound angle > 90 deg), cutting-II (backward: the
    particle machines), cutting-I (forward: it rolls over and indents),
    ploughing (no rotation, |omega| R < 1e-3 V, or at rest in the target).
    """
    w = r["rebound_omega"]
    if abs(w) * radius < 1e-3 * speed or r["rebound_speed"] < 1e-3 * speed:
        return "ploughing"
    if w > 0 and r["rebound_angle_deg"] > 90:
        return "prying-off"
    return "cutting-II" if w > 0 else "cutting-I"


#: the case keys the rigid-plastic model reads (besides [particle], [impact] and [rigid_plastic])
READS = ("target.material", "target.length_mm", "contact.friction")
#: keys of [particle] and [impact] only the SPH reads
SPH_ONLY = ("particle.boundary_spacing_mm", "particle.corner_radius_mm")
MODELS = ("sph", "rigid-plastic")


def check_keys(case: dict, model: str, sets=()) -> None:
    """A key the chosen model would ignore is an error.

    model "sph": [rigid_plastic] must keep its defaults; "rigid-plastic": a --set
    key (sets) must be one it reads (a case file may hold SPH keys: the same file
    runs both models); "both": anything goes.
    """
    from ..case import SCHEMA

    if model not in (*MODELS, "both"):
        raise CaseError(f"--model {model!r}: allowed values are {', '.join(MODELS)}" + ("" if not sets else ", both"))
    if model == "sph":
        for k, spec in SCHEMA["rigid_plastic"].items():
            if case["rigid_plastic"][k] != spec[1]:
                raise CaseError(f"rigid_plastic.{k} = {case['rigid_plastic'][k]!r} is read by the rigid-plastic "
                                "model only: run with --model rigid-plastic (or both), or remove the key")
    elif model == "rigid-plastic":
        for k in sets:
            t = k.split(".")[0]
            if k in SPH_ONLY or (t not in ("particle", "impact", "rigid_plastic", "ensemble", "name", "description")
                                 and k not in READS):
                raise CaseError(f"--set {k}: the rigid-plastic model does not read this key (it reads [particle], "
                                f"[impact], [rigid_plastic], {', '.join(READS)})")


def print_summary(s: dict, out) -> None:
    print(f"{s['case']} (rigid-plastic, P = {s['flow_pressure'] / 1e6:.0f} MPa): {s['n_steps']} steps "
          f"({s['n_rejected_steps']} rejected) to t = {s['t_end'] * 1e6:.2f} us, wall {s['wall_time_s']:.2f} s; "
          f"{s['stop_reason']}")
    print(f"  impact: rake {s['rake_angle_deg']:.1f} deg, angularity {s['angularity_deg']:.1f} deg, "
          f"offset {s['offset_angle_deg']:.1f} deg")
    print(f"  rebound: {s['rebound_speed']:.2f} m/s at {s['rebound_angle_deg']:.1f} deg, omega "
          f"{s['rebound_omega']:.0f} rad/s ({'backward' if s['rebound_omega'] > 0 else 'forward'}), energy loss "
          f"{s['energy_loss']:.3f} (balance error {s['energy_balance_error']:.1e})")
    print(f"  crater: depth {s['crater_depth'] * 1e3:.4f} mm, length {s['crater_length'] * 1e3:.3f} mm, area "
          f"{s['crater_area'] * 1e6:.4f} mm^2, impacts {s['contact_episodes']}, mechanism {s['mechanism']}")
    print(f"results in {out}")


def run_case(case: dict, out=None, figures: bool = True, engine: str = "fortran") -> dict:
    """Run a resolved case with the rigid-plastic model; write summary.json, rigid_plastic.npz, figures."""
    s = setup(case)
    r = run(s, engine)
    summ = summary(s, r)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with io.atomic_path(out / "rigid_plastic.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, surface_x=r.surface.x, surface_y=r.surface.s, vertices_body_frame=s.verts,
                         **{f"hist_{k}": v for k, v in r.hist.items()})
        io.write_json(out / "summary.json", summ)
        if figures:
            from ..plots import rigidplastic as rigidplastic_plots

            rigidplastic_plots.case_figures(out, s.verts, r.hist, r.surface.x, r.surface.s, summ)
    return summ
