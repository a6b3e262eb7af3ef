"""The rigid-plastic model (erosion.rigidplastic.model) against exact solutions, and its place in the tools."""

import functools
import json
import math

import numpy as np
import pytest

from erosion import case as casemod
from erosion.geometry import polygon as geometry
from erosion.model import materials
from erosion.rigidplastic import model as rp
from erosion.case import CaseError

P = 1.0e9
RHO = 7850.0
V = 50.0


def _body(verts):
    poly = geometry.Polygon(verts)
    mp = geometry.mass_properties(poly, RHO, 1.0)
    return np.asarray(poly.vertices) - poly.centroid, mp.mass, mp.moment_of_inertia


@pytest.fixture(params=rp.ENGINES)
def engine(request):
    """The exact-solution tests run on both engines: the compiled kernel (default) and the numpy reference."""
    return request.param


def _run(verts, state0, mass, inertia, x_range, dx, engine="fortran", **kw):
    surf = rp.Surface(x_range[0], x_range[1], dx)
    return rp.simulate(verts, np.asarray(state0, dtype=float), mass, inertia, P, surf, engine=engine, **kw), surf


def _kinetic(mass, inertia, st):
    rot = 0.0 if math.isinf(inertia) else 0.5 * inertia * st[5] ** 2
    return 0.5 * mass * (st[2] ** 2 + st[3] ** 2) + rot


def test_flat_face_normal_incidence_penetrates_m_v2_over_2_p_w(engine):
    w = 1.0e-3
    verts, m, inertia = _body([[-w / 2, -w / 2], [w / 2, -w / 2], [w / 2, w / 2], [-w / 2, w / 2]])
    r, surf = _run(verts, [0.0, w / 2 + 1e-6, 0.0, -V, 0.0, 0.0], m, inertia, (-2e-3, 2e-3), w / 2000, engine)
    exact = m * V**2 / (2 * P * w)
    assert r.stop_reason == "the particle came to rest in the target"
    # the integrator's position error is rtol x size per step (1.4e-10 m here): measured 4.95e-5 on either
    # engine (docs/rigid-plastic.md, Exact solutions: 5e-5), the bound 2x that
    assert -r.deepest == pytest.approx(exact, rel=1e-4)
    assert abs(r.state[5]) * w < 1e-12 * V  # no rotation: measured 0, the bound a round-off floor
    e0 = 0.5 * m * V**2
    # measured 3.2e-10 (docs/verification.md, Measured errors): 3x that
    assert e0 - _kinetic(m, inertia, r.state) == pytest.approx(P * r.cut_area, rel=1e-9)
    # the grid puts the crater's vertical walls on nodes: the area is w + dx wide (measured 4.5e-4
    # against the bound's 1e-3)
    assert P * surf.swept_area() == pytest.approx(e0, rel=2 * surf.dx / w)


@pytest.mark.parametrize("beta_deg", [20.0, 45.0])
def test_symmetric_wedge_corner_down(beta_deg, engine):
    beta = math.radians(beta_deg)
    a = 1e-3
    verts, m, inertia = _body([[0, -a], [a * math.tan(beta), 0], [0, a], [-a * math.tan(beta), 0]])
    y0 = -verts[:, 1].min() + 1e-6
    r, surf = _run(verts, [0.0, y0, 0.0, -V, 0.0, 0.0], m, inertia, (-3e-3, 3e-3), 2 * a / 2000, engine)
    exact = V * math.sqrt(m / (2 * P * math.tan(beta)))
    # measured on either engine at 20 and 45 deg (docs/verification.md, Measured errors; docs/rigid-plastic.md:
    # 1e-6): the depth 1.07e-6; omega 7.3e-12 of V / a, the drift 2.4e-13 a and the mirror 3.3e-11 of the
    # depth (round-off); the area 6.6e-6. The bounds 3x those, the drift's a round-off floor
    assert -r.deepest == pytest.approx(exact, rel=3e-6)
    assert abs(r.state[5]) * a < 2e-11 * V and abs(r.state[0]) < 1e-12 * a  # no rotation, no drift
    # a symmetric crater: the profile mirrored about x = 0 is the profile
    s = surf.s
    assert np.abs(s - s[::-1]).max() < 1e-10 * exact
    assert P * surf.swept_area() == pytest.approx(0.5 * m * V**2, rel=2e-5)
    assert surf.swept_area() == pytest.approx(exact**2 * math.tan(beta), rel=2e-5)


@functools.lru_cache(maxsize=None)
def _oblique(mirror=1.0, dx_frac=2000, mu=0.0, engine="fortran", dvx=0.0):
    a = 1e-3
    v = np.array([[0, -a], [0.5 * a, -0.1 * a], [0.3 * a, a], [-0.6 * a, 0.2 * a]])
    if mirror < 0:
        v = v[::-1] * np.array([-1.0, 1.0])
    verts, m, inertia = _body(v)
    y0 = -verts[:, 1].min() + 1e-6
    st = [0.0, y0, mirror * (60.0 + dvx), -30.0, 0.0, 0.0]
    r, surf = _run(verts, st, m, inertia, (-4e-3, 4e-3), 2 * a / dx_frac, engine, mu=mu)
    r.radius = float(np.hypot(verts[:, 0], verts[:, 1]).max())
    return r, surf, m, inertia


def test_energy_lost_equals_p_times_the_crater_area(engine):
    r, surf, m, inertia = _oblique(engine=engine)
    assert r.stop_reason.startswith("the particle left the target")
    lost = 0.5 * m * (60.0**2 + 30.0**2) - _kinetic(m, inertia, r.state)
    assert abs(r.state[5]) > 1e3  # it rotates
    # measured (docs/rigid-plastic.md, Exact solutions): the integrator 7.1e-8 (compiled), 1.07e-7 (numpy):
    # 3x that; the swept region on the grid 7.7e-4 and 8.5e-4, the bound 1.2x that
    assert lost == pytest.approx(P * r.cut_area, rel=3e-7)  # the integrator
    assert lost == pytest.approx(P * surf.swept_area(), rel=1e-3)  # the swept region on the grid
    # the grid's share of the difference falls when the grid is refined
    r2, surf2, _, _ = _oblique(dx_frac=500, engine=engine)
    lost2 = 0.5 * m * (60.0**2 + 30.0**2) - _kinetic(m, inertia, r2.state)
    assert abs(lost2 / (P * surf2.swept_area()) - 1) > abs(lost / (P * surf.swept_area()) - 1)


def test_friction_work_closes_the_balance(engine):
    r, surf, m, inertia = _oblique(mu=0.3, engine=engine)
    lost = 0.5 * m * (60.0**2 + 30.0**2) - _kinetic(m, inertia, r.state)
    assert r.friction_work > 0.05 * lost
    # measured (docs/rigid-plastic.md, Exact solutions): 2.9e-7 and 2.8e-7 (compiled, numpy); on the grid 6.0e-4
    # and 6.2e-4: 3x that
    assert lost == pytest.approx(P * r.cut_area + r.friction_work, rel=9e-7)
    assert lost == pytest.approx(P * surf.swept_area() + r.friction_work, rel=1.8e-3)


def test_mirrored_case_gives_the_mirrored_omega(engine):
    """The mirror image is exact but for round-off (summation order, the grid nodes' x), which the
    contact's switching amplifies: a change of 1e-14 in v_x moves omega by up to 2.4e-3 of V / R
    (docs/rigid-plastic.md). So the mirrored run is held to the spread that round-off itself gives the
    case, measured here on four runs with v_x changed by 1e-14 to 4e-14 m/s: the mirror's differences
    are at most 3x that spread (measured, compiled and numpy: omega 7.5e-4 and 3.3e-4 of V / R against
    spreads of 1.35e-3 and 2.4e-3; v_x 5.6e-4 and 7.2e-5 of V against 7.7e-4 and 1.7e-3). A bound fixed
    in advance would hold or fail by round-off's draw on the machine."""
    r, surf, _, _ = _oblique(engine=engine)
    rm, surfm, _, _ = _oblique(mirror=-1.0, engine=engine)
    near = [_oblique(engine=engine, dvx=k * 1e-14) for k in (1, 2, 3, 4)]
    vi = math.hypot(60.0, 30.0)
    assert abs(r.state[5]) * r.radius > 0.3 * vi  # it rotates

    def spread(f):
        return max(abs(f(q[0]) - f(r)) for q in near)

    floor = 1e-12 * vi
    assert abs(rm.state[5] + r.state[5]) * r.radius <= 3 * max(spread(lambda q: q.state[5]) * r.radius, floor)
    assert abs(rm.state[2] + r.state[2]) <= 3 * max(spread(lambda q: q.state[2]), floor)
    assert abs(rm.state[3] - r.state[3]) <= 3 * max(spread(lambda q: q.state[3]), floor)
    area = [q[1].swept_area() for q in near]
    assert abs(surfm.swept_area() - surf.swept_area()) <= 3 * max(max(abs(a - surf.swept_area()) for a in area),
                                                                  1e-12 * surf.swept_area())


@functools.lru_cache(maxsize=None)
def _nonrotating(alpha_deg, beta_deg=45.0, engine="fortran"):
    """A symmetric wedge (half-angle beta) corner down, I = inf, at alpha to the surface."""
    beta, alpha = math.radians(beta_deg), math.radians(alpha_deg)
    a = 1e-3
    verts, m, _ = _body([[0, -a], [a * math.tan(beta), 0], [0, a], [-a * math.tan(beta), 0]])
    y0 = -verts[:, 1].min() + 1e-7
    st = [0.0, y0, V * math.cos(alpha), -V * math.sin(alpha), 0.0, 0.0]
    r, surf = _run(verts, st, m, math.inf, (-1e-3, 8e-3), 2 * a / 2000, engine)
    r.tip_offset = float(verts[:, 1].min())  # the tip lies this far below the centroid
    return r, surf, m, alpha, beta


def _closed_form(m, alpha, beta):
    """Only the front face cuts (alpha + beta < 90): m x'' = -P d, m y'' = P d tan(beta), d = tip depth.

    d = A sin(w t), w^2 = P tan(beta) / m, A = V sin(alpha) / w;
    x' = V cos(alpha) - V sin(alpha) (1 - cos w t) / tan(beta). The face pushes while
    u . n > 0, i.e. until cos(w t) = c* = cos(beta) sin(alpha - beta) / sin(alpha), or the
    tip surfaces (w t = pi) if c* < -1. Returns (exit velocity, deepest point, crater area).
    """
    k = math.tan(beta)
    w = math.sqrt(P * k / m)
    amp = V * math.sin(alpha) / w
    cs = max(-1.0, math.cos(beta) * math.sin(alpha - beta) / math.sin(alpha))
    vx = V * math.cos(alpha) - V * math.sin(alpha) * (1 - cs) / k
    vy = -V * math.sin(alpha) * cs
    c1, c2 = V * math.cos(alpha) - V * math.sin(alpha) / k, V * math.sin(alpha) / k
    depth_exit = amp * math.sqrt(1 - cs**2)
    # behind the tip: integral of d dx_tip; ahead of it: the triangle the face swept
    area = amp / w * (c1 * (1 - cs) + c2 * (1 - cs**2) / 2) + 0.5 * depth_exit**2 * k
    return np.array([vx, vy]), amp, area, cs


@pytest.mark.parametrize("alpha_deg", [10.0, 20.0])
def test_non_rotating_particle_follows_the_closed_form_path(alpha_deg, engine):
    r, surf, m, alpha, beta = _nonrotating(alpha_deg, engine=engine)
    v_exit, deepest, area, cs = _closed_form(m, alpha, beta)
    assert (cs == -1.0) == (alpha_deg == 10.0)  # 10 deg: the tip surfaces; 20 deg: the face lets go first
    # measured on either engine at 10 and 20 deg (docs/verification.md, Measured errors): the exit velocity
    # 2.0e-6 and 5.9e-6 of V, the depth 1.5e-6 and 1.7e-6, the area 8.0e-5 and 1.34e-4, the path 1.2e-7
    # and 1.9e-7 of the depth; the bounds 3x the larger
    assert r.state[2:4] == pytest.approx(v_exit, abs=1.7e-5 * V)
    assert -r.deepest == pytest.approx(deepest, rel=5e-6)
    assert surf.swept_area() == pytest.approx(area, rel=4e-4)
    assert r.state[5] == 0.0
    # the tip path: d(t) = A sin(w t) while the face cuts
    h = r.hist
    w = math.sqrt(P * math.tan(beta) / m)
    depth = -(h["yc"] + r.tip_offset)
    on = depth > 0
    t_on = (h["yc"][0] + r.tip_offset) / (V * math.sin(alpha))  # free flight to the surface
    on &= h["contact_length"] > 0
    d_exact = deepest * np.sin(w * (h["time"][on] - t_on))
    assert np.abs(depth[on] - d_exact).max() < 5.7e-7 * deepest


def test_finnie_without_rotation_agrees_where_the_tip_surfaces_first(engine):
    """Finnie (1960) with I -> inf: the same equations of motion (K = tan(beta), psi = 1), but the cut
    lasts until the tip surfaces or stops moving forward: W = m V^2 / (P K) (sin 2a - (2/K) sin^2 a)
    for tan(a) < K / 2, and the particle leaves at (V cos a - 2 V sin a / K, V sin a)."""
    k = math.tan(math.radians(45.0))
    for alpha_deg in (10.0, 20.0):
        r, surf, m, alpha, beta = _nonrotating(alpha_deg, engine=engine)
        finnie_w = m * V**2 / (P * k) * (math.sin(2 * alpha) - 2 / k * math.sin(alpha) ** 2)
        finnie_v = np.array([V * math.cos(alpha) - 2 * V * math.sin(alpha) / k, V * math.sin(alpha)])
        # measured on either engine (docs/verification.md, Measured errors): at 10 deg the area 8.0e-5, the
        # velocity 2.0e-6 of V; at 20 deg v_y 1.96e-5, the area 1.34e-4; the bounds 3x those
        if alpha_deg == 10.0:  # the tip surfaces while the face still pushes: Finnie's cut exactly
            assert surf.swept_area() == pytest.approx(finnie_w, rel=2.4e-4)
            assert r.state[2:4] == pytest.approx(finnie_v, abs=6e-6 * V)
        else:  # the velocity turns parallel to the face first: contact ends, the particle slides out
            _, _, area, cs = _closed_form(m, alpha, beta)
            assert r.state[3] == pytest.approx(-V * math.sin(alpha) * cs, rel=5.8e-5)
            assert r.state[3] < 0.9 * finnie_v[1] and r.state[2] > finnie_v[0] + 0.03 * V
            assert surf.swept_area() == pytest.approx(area, rel=4e-4)


def test_flow_pressure_is_tabor_3_times_the_johnson_cook_stress():
    m = materials.target("ofhc-copper")
    sigma = (m["jc_a"] + m["jc_b"] * 0.08 ** m["jc_n"]) * (1 + m["jc_c"] * math.log(1e5 / m["eps_rate_0"]))
    assert rp.flow_pressure_estimate("ofhc-copper") == pytest.approx(3 * sigma, rel=1e-12)  # measured: exact
    c = casemod.load("default")
    assert rp.setup(c).P == pytest.approx(3 * sigma, rel=1e-12)
    c = casemod.apply_set(c, "rigid_plastic.flow_pressure", 1.2e9)
    assert rp.setup(c).P == 1.2e9


def test_keys_of_the_other_model_are_errors():
    c = casemod.apply_set(casemod.load("default"), "rigid_plastic.flow_pressure", 1.2e9)
    with pytest.raises(CaseError, match="rigid_plastic.flow_pressure"):
        rp.check_keys(c, "sph")
    rp.check_keys(c, "rigid-plastic", ["rigid_plastic.flow_pressure"])
    rp.check_keys(c, "both")
    with pytest.raises(CaseError, match="numerics.cfl"):
        rp.check_keys(c, "rigid-plastic", ["numerics.cfl"])
    with pytest.raises(CaseError, match="boundary_spacing_mm"):
        rp.check_keys(c, "rigid-plastic", ["particle.boundary_spacing_mm"])


def test_run_cli_rigid_plastic(tmp_path):
    from erosion.run import main

    out = tmp_path / "rp"
    assert main(["study", "--model", "rigid-plastic", "--out", str(out), "--set", "impact.orientation_deg=30",
                 "--set", "particle.shape=particle_B", "--set", "particle.material=sic"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["model"] == "rigid-plastic"
    assert s["flow_pressure"] == pytest.approx(rp.flow_pressure_estimate("ofhc-copper"))
    for k in ("rebound_speed", "rebound_angle_deg", "rebound_omega", "energy_loss", "crater_depth", "crater_length",
              "crater_area", "contact_episodes", "mechanism"):
        assert k in s
    # measured 1.49e-5 (docs/verification.md, Measured errors): 3x that
    assert abs(s["energy_balance_error"]) < 4.5e-5
    assert s["crater_depth"] > 0 and s["crater_area"] > 0 and 0 < s["energy_loss"] < 1
    for f in ("crater_profile.png", "trajectory.png", "rigid_plastic.npz"):
        assert (out / f).is_file()
    assert main(["default", "--model", "rigid-plastic", "--set", "numerics.cfl=0.2", "--out", str(out)]) == 2
    assert main(["default", "--set", "rigid_plastic.grid_mm=0.01", "--out", str(out)]) == 2
    assert main(["default", "--model", "rigid-plastic", "--max-steps", "3", "--out", str(out)]) == 2


def test_sweep_both_models_two_rows_per_case(tmp_path):
    from erosion.study import sweep

    base = casemod.apply_set(casemod.load("study"), "target.spacing_mm", 0.05)
    base = casemod.apply_set(base, "rigid_plastic.rtol", 1e-4)
    cases = sweep.build_cases(base, {"impact.orientation_deg": [0, 90]})
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=True, model="both")
    assert [(r["case_id"], r["model"]) for r in rows] == [(0, "sph"), (0, "rigid-plastic"), (1, "sph"),
                                                          (1, "rigid-plastic")]
    table = sweep.read_table(tmp_path / "sweep.csv")
    assert [r["model"] for r in table] == ["sph", "rigid-plastic"] * 2
    rp_rows = [r for r in table if r["model"] == "rigid-plastic"]
    assert all(r["flow_pressure"] == pytest.approx(rp.flow_pressure_estimate("ofhc-copper")) for r in rp_rows)
    assert rp_rows[0]["rake_angle_deg"] == pytest.approx(table[0]["rake_angle_deg"])  # the same placement
    assert (tmp_path / "sweep_models.png").is_file() and (tmp_path / "sweep_energy_rake.png").is_file()
    # a rigid-plastic key does not redo the SPH cases; a changed one redoes the rigid-plastic ones
    stamp = (tmp_path / "cases" / cases[0].label / "summary.json").stat().st_mtime_ns
    again = sweep.build_cases(casemod.apply_set(base, "rigid_plastic.rtol", 1e-5), {"impact.orientation_deg": [0, 90]})
    assert sweep.finished(again[0], tmp_path / "cases" / again[0].label) is not None
    assert sweep.finished(again[0], tmp_path / "cases" / (again[0].label + "_rp"), again[0].digest_rp) is None
    assert (tmp_path / "cases" / cases[0].label / "summary.json").stat().st_mtime_ns == stamp
    assert sweep.main(["--orientation", "0", "--model", "rigid-plastic", "--set", "numerics.cfl=0.2",
                       "--out", str(tmp_path / "x")]) == 2
    assert sweep.main(["--orientation", "0", "--set", "rigid_plastic.rtol=1e-5", "--out", str(tmp_path / "x")]) == 2


# ---------------------------------------------------------------- the two engines: the same algorithm
def _study_b(orientation, **sets):
    c = casemod.load("study")
    for k, v in {"particle.shape": "particle_B", "particle.material": "sic",
                 "impact.orientation_deg": float(orientation), **sets}.items():
        c = casemod.apply_set(c, k, v)
    return c


def test_the_engines_compute_the_same_tractions():
    """max_steps = 0 returns the tractions at the given state and surface: the reference engine's state and
    partly swept target after k steps (particle B at 30 deg, friction 0.3) give the same force, torque,
    active length and corners in both engines, to round-off."""
    import copy

    s = rp.setup(_study_b(30.0, **{"contact.friction": 0.3}))
    scale_f = s.P * 2 * float(np.hypot(s.verts[:, 0], s.verts[:, 1]).max())
    touching = 0
    for k in (25, 50, 75, 100):
        surf = rp.Surface(s.x_range[0], s.x_range[1], s.grid)
        r = rp.simulate(s.verts, s.state0, s.mass, s.inertia, s.P, surf, mu=s.mu, rtol=1e-6, max_steps=k,
                        engine="python")
        assert r.stop_reason == f"the step limit ({k} steps)" and r.n_steps == k
        h = {e: rp.simulate(s.verts, r.state, s.mass, s.inertia, s.P, copy.deepcopy(surf), mu=s.mu, rtol=1e-6,
                            max_steps=0, engine=e).hist for e in rp.ENGINES}
        a, b = h["python"], h["fortran"]
        assert a["fx"][0] == r.hist["fx"][-1]  # the last row of the k-step run: the same state and surface
        touching += a["contact_length"][0] > 0
        # measured: the forces 2.5e-14 of the scale, the torque 3.9e-15, the contact length 7.3e-13 (round-off;
        # docs/verification.md, Measured errors): the forces and the torque at a round-off floor, the length 3x
        for key in ("fx", "fy"):
            assert abs(a[key][0] - b[key][0]) < 1e-12 * scale_f
        assert abs(a["torque"][0] - b["torque"][0]) < 1e-12 * scale_f * s.grid * 2000
        assert a["contact_length"][0] == pytest.approx(b["contact_length"][0], rel=2e-12, abs=1e-20)
        assert a["corners"][0] == b["corners"][0]
    assert touching == 4


ENGINE_CASES = {
    "default": lambda: casemod.load("default"),
    "B-180": lambda: _study_b(-180.0),
    "B30": lambda: _study_b(30.0),
    "B120": lambda: _study_b(120.0),
    "B60-friction": lambda: _study_b(60.0, **{"contact.friction": 0.3}),
}


@pytest.mark.parametrize("name", ENGINE_CASES)
def test_the_engines_agree_on_whole_impacts(name):
    """The compiled engine against the reference, whole impacts: the rebound velocity and omega, the crater
    area and depth and the energy loss within about 3x round-off's spread, the same stop, impacts and
    mechanism. (The step sequence branches where the contact switches: a change of up to 5e-14 in the
    initial v_x moves either engine's result, B-180 and B30, 17 runs of each, by up to 1.9e-4 of V in
    the velocity, 2.8e-4 of V / R in omega, 2.6e-4 and 3.7e-4 in the crater's area and depth and 1.1e-4
    in the energy loss, as much as the engines differ; docs/rigid-plastic.md, docs/verification.md.)
    The default case takes the same steps in both and agrees to 8.2e-10 (the rebound angle; the
    bound 3x that)."""
    s = rp.setup(ENGINE_CASES[name]())
    out = {e: (r := rp.run(s, e), rp.summary(s, r)) for e in rp.ENGINES}
    (ra, sa), (rb, sb) = out["python"], out["fortran"]
    vi = math.hypot(s.state0[2], s.state0[3])
    radius = float(np.hypot(s.verts[:, 0], s.verts[:, 1]).max())
    assert np.abs(ra.state[2:4] - rb.state[2:4]).max() < 5.5e-4 * vi
    assert abs(ra.state[5] - rb.state[5]) * radius < 8e-4 * vi
    assert sb["crater_area"] == pytest.approx(sa["crater_area"], rel=7.5e-4)
    assert sb["crater_depth"] == pytest.approx(sa["crater_depth"], rel=1e-3)  # 2.7x the spread
    assert sb["energy_loss"] == pytest.approx(sa["energy_loss"], abs=3e-4)
    for k in ("stop_reason", "contact_episodes", "mechanism"):
        assert sa[k] == sb[k]
    assert abs(sb["energy_balance_error"]) < 1e-3  # measured up to 5.3e-4 (B120): the bound 1.9x that
    if name == "default":
        assert (ra.n_steps, ra.n_rejected) == (rb.n_steps, rb.n_rejected)
        for k in ("rebound_speed", "rebound_angle_deg", "rebound_omega", "energy_loss", "crater_area"):
            assert sb[k] == pytest.approx(sa[k], rel=2.5e-9)


def test_the_engines_agree_without_rotation():
    """I = inf (the closed-form wedge at 20 deg): the same exit velocity and crater in both engines."""
    ra, surfa, *_ = _nonrotating(20.0, engine="python")
    rb, surfb, *_ = _nonrotating(20.0, engine="fortran")
    # measured: the same to the last bit; the bounds a round-off floor
    assert np.abs(ra.state[2:4] - rb.state[2:4]).max() < 1e-12 * V
    assert ra.state[5] == rb.state[5] == 0.0
    assert surfb.swept_area() == pytest.approx(surfa.swept_area(), rel=1e-12)
    assert rb.deepest == pytest.approx(ra.deepest, rel=1e-12)


def test_engine_errors():
    verts, m, inertia = _body([[0, 0], [1e-3, 0], [0, 1e-3]])
    for e in rp.ENGINES:
        with pytest.raises(CaseError, match="does not move"):
            _run(verts, [0.0, 1e-3, 0.0, 0.0, 0.0, 0.0], m, inertia, (-2e-3, 2e-3), 1e-6, e)
    with pytest.raises(CaseError, match="engine = 'c'"):
        _run(verts, [0.0, 1e-3, 0.0, -1.0, 0.0, 0.0], m, inertia, (-2e-3, 2e-3), 1e-6, "c")
    many = [[1e-3 * math.cos(a), 1e-3 * math.sin(a)] for a in np.linspace(0, 2 * math.pi, 70, endpoint=False)]
    verts, m, inertia = _body(many)
    with pytest.raises(CaseError, match="nv <= 63"):
        _run(verts, [0.0, 2e-3, 0.0, -1.0, 0.0, 0.0], m, inertia, (-2e-3, 2e-3), 1e-6)


def test_dense_rigid_plastic_sweep_draws_a_mechanism_strip(tmp_path):
    """More than rigidplastic_plots.DENSE orientations: the mechanism map is a strip of normal width
    (sweep_plots.mechanisms would draw a marker and a number per case, 0.6 inch apart)."""
    import struct

    from erosion.plots import rigidplastic as rigidplastic_plots
    from erosion.study import sweep

    base = casemod.apply_set(casemod.load("study"), "particle.shape", "particle_B")
    values = list(range(-180, 180, 5))
    assert len(values) > rigidplastic_plots.DENSE
    cases = sweep.build_cases(base, {"impact.orientation_deg": values})
    rows = sweep.run_study(cases, tmp_path, quiet=True, figures=True, model="rigid-plastic")
    assert len(rows) == len(values) and all(r["status"] == "done" for r in rows)
    for name in ("sweep_models.png", "sweep_energy_rake.png", "sweep_mechanisms.png"):
        head = (tmp_path / name).read_bytes()[:24]
        width = struct.unpack(">I", head[16:20])[0]
        assert head[:8] == b"\x89PNG\r\n\x1a\n" and width < 2000
    for f in ("summary.json", "case.json", "rigid_plastic.npz"):  # what each case writes, as before
        assert (tmp_path / "cases" / (cases[0].label + "_rp") / f).is_file()


def test_a_graze_of_round_off_length_is_no_impact():
    """The default case with the grid halved and rtol 1e-7: the rear corner passes the crater's edge at
    34.5 us, touching the material over 1e-21 m for one step; that counted as a third impact (of zero
    duration) before active parts shorter than 1e-9 of the size were left out of the corner count."""
    c = casemod.load("default")
    for k, v in {"rigid_plastic.grid_mm": 0.0024, "rigid_plastic.rtol": 1e-7}.items():
        c = casemod.apply_set(c, k, v)
    s = rp.setup(c)
    r = rp.run(s)
    h = r.hist
    late = h["time"] > 30e-6
    # on this machine the rear corner grazes the edge by 1e-21 m for one step here (whether it does is
    # round-off's draw, so it is printed, not asserted); a graze of round-off length is no contact
    print("late contact length", h["contact_length"][late].max())
    assert h["contact_length"][late].max() < 1e-15
    assert not h["corners"][late].any()
    summ = rp.summary(s, r)
    assert [i["vertices"] for i in summ["impacts"]] == [[0], [3]]
