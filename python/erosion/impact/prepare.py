"""The set-up of one impact from a resolved case: the target lattice (uniform or graded), the
particle placed above it with its boundary points, mass and descriptors, the solver's
configuration (ImpactSetup), and the free flight to the contact that numerics.skip_flight skips."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import polygon as geometry
from ..model import materials, solid
from ..case import CaseError, solid_params
from ..model.particle import build_polygon, round_corners

MM = 1.0e-3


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
