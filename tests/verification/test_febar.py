"""The finite-element notched bar (erosion_verification.febar), the second discretisation of the
tensile check of docs/damage.md: its element passes the patch tests, its bar keeps the energy
balance, and it necks and breaks in the notch."""

import numpy as np
import pytest

from erosion_verification import febar


@pytest.fixture(scope="module")
def mesh():
    return febar.notched_mesh(1.0e-3, 3.0e-3, 2.5e-4, 8, 24)


def test_the_mesh_has_no_inverted_triangle_and_covers_the_notched_bar(mesh):
    x, tri, qrow = mesh
    a2, _, _ = febar._geometry(x, tri)
    assert np.all(a2 > 0)
    area = 0.5 * a2.sum()
    # the bar less two half discs; the mesh's straight chords make it a little larger
    exact = 1.0e-3 * 3.0e-3 - np.pi * 2.5e-4**2
    assert 0.0 < area - exact < 0.01 * exact
    mid = 12 * 9 + np.arange(9)  # the middle node row spans the ligament
    assert x[0][mid].max() - x[0][mid].min() == pytest.approx(0.5e-3, rel=1e-12)
    with pytest.raises(ValueError, match="even ny"):
        febar.notched_mesh(1.0e-3, 3.0e-3, 2.5e-4, 8, 25)


def test_a_linear_velocity_field_gives_its_gradient_in_every_triangle(mesh):
    x, tri, _ = mesh
    grad = np.array([[3.0, -1.5], [0.7, 2.0]]) * 1e3
    v = grad @ x + np.array([[4.0], [-2.0]])
    got = febar.velocity_gradient(x, v, tri)
    for k, want in enumerate(grad.ravel()):
        assert np.allclose(got[k], want, rtol=0, atol=1e-9 * np.abs(grad).max())


def test_a_uniform_stress_leaves_no_force_on_the_inner_nodes(mesh):
    x, tri, _ = mesh
    n = x.shape[1]
    _, bx, by = febar._geometry(x, tri)
    nt = tri.shape[0]
    sxx, syy, sxy = np.full(nt, 2.0e8), np.full(nt, -1.0e8), np.full(nt, 5.0e7)
    f = febar.nodal_forces(tri, bx, by, sxx, syy, sxy, n)
    # boundary nodes: those on an edge that only one triangle has
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    boundary = np.unique(uniq[count == 1])
    inner = np.setdiff1d(np.arange(n), boundary)
    scale = 2.0e8 * 1e-3
    assert np.abs(f[:, inner]).max() < 1e-9 * scale
    assert np.abs(f[:, boundary]).max() > 1e-3 * scale  # the traction sigma n on the edges
    assert np.abs(f.sum(axis=1)).max() < 1e-9 * scale  # and they balance


def test_the_notched_bar_necks_and_breaks_in_its_notch_and_keeps_its_energy():
    res = febar.run_fe_bar(8, probe_times=(1.0e-5,), until="separation", fields=True)
    e = res["energy"]
    balance = (e["kinetic"] + e["internal"]) - (e["kinetic0"] + e["work"])
    assert abs(balance) < 0.0035 * e["work"]  # measured 0.12 % at NX = 8 (docs/verification.md): 3x
    assert res["failed"] and "fracture" in res
    # the first failure near the notch's section (within two element rows of it)
    assert abs(res["failed_y0"]) < 2 * 0.5e-3 / 8 + 1e-12
    frac = res["fracture"]
    assert frac["section_failed"] > 0 and frac["force_fraction"] < 0.5
    assert frac["section_strain"] >= res["section_strain"] > res["probes"][0]["section_strain"] > 0.1
    # the notch raises the triaxiality of its section above plane-strain tension's 1/sqrt(3)
    assert frac["triaxiality"] > 0.7
    assert 0.0 < frac["ratio"] < 2.0
    # the section through the failed triangle: the node row next to it, its own ratio
    fs = res["failed_section"]
    assert abs(fs["y0"] - res["failed_y0"]) <= 0.5 * 3.0e-3 / res["ny"] + 1e-12
    assert fs["ratio"] == pytest.approx(fs["section_strain"] / fs["eps_f"])
    assert fs["section_strain"] > 0.1 and 0.0 < fs["triaxiality"] < 2.0
    # the separation: after the fracture, with more of the section failed, and no chain of intact
    # triangles left from grip to grip (the bottom's nodes at y = 0, the top's at the bar's length)
    sep = res["separation"]
    assert sep["time"] > frac["time"] and sep["section_failed"] > frac["section_failed"]
    assert sep["section_strain"] > frac["section_strain"]
    f = res["fields"]
    ok = f["tri"][f["damage"] < 1.0]
    y0 = f["x"][1] - f["x"][1].min()
    assert febar.separated(f["x"].shape[1], ok[:, [0, 1, 2]].ravel(), ok[:, [1, 2, 0]].ravel(),
                           np.flatnonzero(np.abs(y0) < 1e-9), np.flatnonzero(f["x"][1] > f["x"][1].max() - 1e-9))


def test_a_warm_band_seeds_the_neck_of_a_plain_bar():
    runs = [febar.run_fe_bar(4, notch_radius=0.0, damage=False, max_time=4.0e-5, until="first", probe_times=(),
                             **kw) for kw in ({}, {"warm_k": 30.0, "warm_width": 0.5e-3})]
    cold, warm = (r["section_strain"] for r in runs)
    assert warm > 1.05 * cold > 0.3
    with pytest.raises(ValueError, match="warm_k"):
        febar.run_fe_bar(4, notch_radius=0.0, warm_k=-1.0, max_time=1e-7)
    with pytest.raises(ValueError, match="warm_width without warm_k"):
        febar.run_fe_bar(4, notch_radius=0.0, warm_width=0.5e-3, max_time=1e-7)


def test_a_plain_bar_stretches_in_plane_strain_tension_on_the_flow_stress():
    # rate_law "total": every yielding triangle is on its Johnson-Cook flow stress at this step's
    # strain rate; the section is in plane-strain tension, sigma_xx ~ 0 and sigma_zz ~ sigma_yy / 2
    res = febar.run_fe_bar(4, notch_radius=0.0, damage=False, max_time=8.0e-6, until="first", probe_times=(),
                           fields=True, rate_law="total")
    f = res["fields"]
    sec = f["section"]
    tau, p = f["tau"], f["p"]
    vm = np.sqrt(1.5 * (tau[0] ** 2 + tau[1] ** 2 + tau[3] ** 2) + 3.0 * tau[2] ** 2)
    assert f["eps_p"][sec].min() > 0.03
    assert np.median(f["rate"][sec]) > 1.0e3  # yielding at this step, not every other one
    syy, sxx, szz = (tau[1] - p)[sec].mean(), (tau[0] - p)[sec].mean(), (tau[3] - p)[sec].mean()
    # measured: sxx 0.23 % of syy, szz 0.62 % off syy / 2, syy 0.23 % off 2 / sqrt(3) of the mean von
    # Mises stress (docs/verification.md, Measured errors); the bounds 3x those
    assert abs(sxx) < 0.007 * syy
    assert szz == pytest.approx(0.5 * syy, rel=0.02)
    assert syy == pytest.approx(2.0 / np.sqrt(3.0) * vm[sec].mean(), rel=0.007)
    assert res["section_strain"] > 0.05


def test_the_bars_material_point_is_the_products_compiled_one():
    """MaterialPoints returns its stresses and adds its damage through the product's Johnson-Cook
    routines (erosion_verification._core over fortran/material): the return at a given rate is the
    Johnson-Cook flow stress and the radial return, the return at the increment's own rate lands on
    the surface of that rate, the damage increment is deps / eps_f with no damage below a
    triaxiality of -1/3, and a bad rule is refused by the core."""
    from erosion import core
    from erosion.model import materials
    from erosion_verification import fcore

    m = {k: float(v) for k, v in materials.target("ofhc-copper").items() if isinstance(v, (int, float))}
    jc, g, dt = fcore.jc_constants(m), m["shear_modulus"], 1.0e-9
    tau = np.asfortranarray(np.array([[80e6, -20e6, 40e6, -60e6], [1e7, -1e7, 0.0, 0.0],
                                      [300e6, -250e6, 90e6, -50e6]]).T)
    eps_p, rate, temp = np.array([0.0, 0.0, 0.2]), np.array([1e3, 0.0, 0.5]), np.array([298.0, 298.0, 800.0])

    def flow(ep, r, t):
        ts = np.clip((t - m["t_ref"]) / (m["t_melt"] - m["t_ref"]), 0.0, 1.0)
        return ((m["jc_a"] + m["jc_b"] * ep ** m["jc_n"]) * (1 + m["jc_c"] * np.log(np.maximum(r / m["eps_rate_0"], 1)))
                * (1 - ts ** m["jc_m"]))

    vm = lambda t: np.sqrt(1.5 * (t[0] ** 2 + t[1] ** 2 + t[3] ** 2) + 3.0 * t[2] ** 2)  # noqa: E731
    out, deps, sy = fcore.jc_return(fcore.JC_RATE_GIVEN, jc, g, dt, eps_p, rate, temp, tau)
    y = flow(eps_p, rate, temp)
    assert np.allclose(sy, y, rtol=1e-13, atol=0)
    yielding = vm(tau) > y
    assert list(yielding) == [True, False, True]
    assert np.allclose(deps, np.where(yielding, (vm(tau) - y) / (3 * g), 0.0), rtol=1e-12, atol=0)
    assert np.allclose(vm(out), np.where(yielding, y, vm(tau)), rtol=1e-12, atol=0)
    out, deps, sy = fcore.jc_return(fcore.JC_RATE_OWN, jc, g, dt, eps_p, rate, temp, tau)
    k = deps > 0
    assert list(k) == [True, False, True]
    assert np.allclose(vm(tau)[k] - 3 * g * deps[k], flow(eps_p[k] + deps[k], deps[k] / dt, temp[k]), rtol=1e-12)
    with pytest.raises(core.CoreError, match="law must be"):
        fcore.jc_return(2, jc, g, dt, eps_p, rate, temp, tau)
    dc = fcore.jc_damage_constants(m)
    p = np.array([-1e8, 2e8, 0.0])  # triaxialities 1, -2 (below the cut-off), 0 at sigma_eq 1e8
    dd, eps_f = fcore.jc_damage(dc, np.full(3, 0.01), p, np.full(3, 1e8), np.full(3, 1e3), np.full(3, 298.0))
    eta = -p / 1e8
    ef = ((m["jc_d1"] + m["jc_d2"] * np.exp(m["jc_d3"] * eta)) * (1 + m["jc_d4"] * np.log(1e3 / m["eps_rate_0"])))
    assert dd[1] == 0.0 and np.allclose(dd[[0, 2]], 0.01 / ef[[0, 2]], rtol=1e-13)
    assert np.allclose(eps_f[[0, 2]], ef[[0, 2]], rtol=1e-13) and eps_f[1] > 1e300
