"""The total-Lagrangian SPH of the notched bar (erosion_verification.tlsph, docs/damage.md): its
pairs, its deformation gradient exact for affine motions, its forces the gradient of a stored
energy, its hourglass control zero on affine motions and restoring on a particle mode, the core's
pair sums equal to the numpy ones, the bar's energy balance, and its crack: the pairs cut across
failed particles, and the bar that breaks in its notch when they are cut and not when they are
kept."""

import numpy as np
import pytest

from erosion import core
from erosion_verification import fcore, febar, tlsph


def _body(nx=9, ny=7, d=1.0e-3, h_factor=1.5, jitter=0.0, backend="fortran", seed=1):
    col, row = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    X = np.stack([(col + 0.5) * d, (row + 0.5) * d]).astype(float)
    if jitter:
        X = X + jitter * d * np.random.default_rng(seed).uniform(-1.0, 1.0, X.shape)
    i, j = tlsph.lattice_pairs(col, row, 2.0 * h_factor)
    return tlsph.TLBody(X, np.full(X.shape[1], d * d), i, j, h_factor * d, backend), col, row


def test_the_lattice_pairs_are_each_pair_within_reach_once():
    body, col, row = _body()
    i, j = body.i, body.j
    assert np.all(i != j)
    key = np.minimum(i, j) * body.n + np.maximum(i, j)
    assert np.unique(key).size == key.size
    dist2 = (col[i] - col[j]) ** 2 + (row[i] - row[j]) ** 2
    assert dist2.max() < 9 and dist2.min() == 1
    # every pair closer than three spacings: a brute-force count on the 9 x 7 lattice
    dc = col[:, None] - col[None, :]
    dr = row[:, None] - row[None, :]
    assert key.size == int(((dc**2 + dr**2 > 0) & (dc**2 + dr**2 < 9)).sum()) // 2


@pytest.mark.parametrize("backend", ["fortran", "numpy"])
def test_the_deformation_gradient_is_exact_for_an_affine_motion_at_every_particle(backend):
    body, _, _ = _body(jitter=0.1, backend=backend)
    A = np.array([[1.3, 0.4], [-0.2, 0.8]])
    x = A @ body.X + np.array([[2.0e-3], [-1.0e-3]])
    F = body.deformation_gradient(x)
    # the surface particles too: the kernel correction (measured 1.2e-15 on either backend: a round-off floor)
    assert np.abs(F - A).max() < 1e-12
    vgrad = body.gradient_sum(A @ body.X) @ body.linv
    assert np.abs(vgrad - A).max() < 1e-12  # measured 1.1e-15


def test_the_forces_are_the_gradient_of_a_stored_energy_and_keep_momentum():
    # psi(F) = mu / 2 |F - I|^2, P = mu (F - I): the forces are -dE/dx, E = sum_i V_i psi(F_i)
    body, _, _ = _body(nx=6, ny=5, jitter=0.1)
    mu = 1.0e9
    rng = np.random.default_rng(3)
    x = body.X + 0.05e-3 * rng.standard_normal(body.X.shape)

    def energy(xx):
        F = body.deformation_gradient(xx)
        return float((body.vol * 0.5 * mu * ((F - np.eye(2)) ** 2).sum(axis=(1, 2))).sum())

    f = body.forces(mu * (body.deformation_gradient(x) - np.eye(2)))
    assert np.abs(f.sum(axis=1)).max() < 1e-12 * np.abs(f).max()  # measured 1.1e-16: a round-off floor
    eps = 1.0e-9
    for k in rng.choice(body.n, 6, replace=False):
        for a in range(2):
            xp, xm = x.copy(), x.copy()
            xp[a, k] += eps
            xm[a, k] -= eps
            dedx = (energy(xp) - energy(xm)) / (2.0 * eps)
            # the central difference: measured 3.4e-9 relative, 1.9e-10 of the largest force: 3x that
            assert f[a, k] == pytest.approx(-dedx, rel=1e-8, abs=6e-10 * np.abs(f).max())


def test_a_uniform_stress_gives_no_force_inside_the_body():
    # inside: the particle's neighbours' neighbourhoods are whole (two kernel supports, 6 spacings,
    # from the edges); nearer the edges the forces stand for the traction a uniform stress needs there
    body, col, row = _body(nx=17, ny=17)
    P = np.broadcast_to(np.array([[2.0e8, 3.0e7], [3.0e7, -1.0e8]]), (body.n, 2, 2)).copy()
    f = body.forces(P)
    inner = (col >= 6) & (col <= 10) & (row >= 6) & (row <= 10)
    assert np.abs(f[:, inner]).max() < 1e-12 * np.abs(f).max()  # measured 1.4e-16: a round-off floor
    assert np.abs(f[:, ~inner]).max() > 1e-3 * np.abs(f).max()  # the traction at the edges


def test_the_hourglass_penalty_is_zero_on_affine_motions_and_resists_a_particle_mode():
    body, col, row = _body(nx=10, ny=10)
    A = np.array([[1.2, 0.3], [0.1, 0.9]])
    x = A @ body.X
    f, energy = body.hourglass(x, body.deformation_gradient(x), 1.0e11)
    # measured 2.6e-16 of the scale and 2.3e-25 J: round-off, the bounds a floor
    assert np.abs(f).max() < 1e-12 * 1.0e11 * 1e-3 and energy < 1e-20
    # a checkerboard mode: every other particle moved the same way
    u = np.zeros_like(body.X)
    u[0] = 0.02e-3 * np.where((col + row) % 2 == 0, 1.0, -1.0)
    x = body.X + u
    f, energy = body.hourglass(x, body.deformation_gradient(x), 1.0e11)
    assert energy > 0 and float((f * u).sum()) < 0  # it pushes the mode back


def test_the_cores_pair_sums_are_the_numpy_ones():
    bf, _, _ = _body(jitter=0.2, backend="fortran")
    bn, _, _ = _body(jitter=0.2, backend="numpy")
    rng = np.random.default_rng(5)
    x = bf.X + 0.05e-3 * rng.standard_normal(bf.X.shape)
    P = rng.standard_normal((bf.n, 2, 2)) * 1e8
    # measured 2.5e-16, 6.7e-16, 3.6e-16, 2.2e-16 and 4.4e-16: round-off, the bounds a floor
    assert np.abs(bf.linv - bn.linv).max() < 1e-12 * np.abs(bn.linv).max()
    F = bn.deformation_gradient(x)
    assert np.abs(bf.deformation_gradient(x) - F).max() < 1e-13
    fn = bn.forces(P)
    assert np.abs(bf.forces(P) - fn).max() < 1e-12 * np.abs(fn).max()
    (hf, ef), (hn, en) = bf.hourglass(x, F, 1e11), bn.hourglass(x, F, 1e11)
    assert np.abs(hf - hn).max() < 1e-12 * np.abs(hn).max() and ef == pytest.approx(en, rel=1e-12)


def test_the_core_names_a_bad_pair_index_and_a_bad_sum():
    body, _, _ = _body()
    a = body._f
    with pytest.raises(core.CoreError, match="1..n"):
        fcore.tl_pairs(1, a["pi"] * 0, a["pj"], a["dX"], a["g"], a["vol"], a["x"], a["b"], a["coef"])
    with pytest.raises(core.CoreError, match="which must be"):
        fcore.tl_pairs(4, a["pi"], a["pj"], a["dX"], a["g"], a["vol"], a["x"], a["b"], a["coef"])
    with pytest.raises(ValueError, match="backend"):
        _body(backend="c")


def test_the_pairs_by_particle_list_each_pair_once_at_each_of_its_particles():
    body, _, _ = _body(nx=5, ny=4)
    ptr, ent = tlsph.pairs_by_particle(body.n, body.i, body.j)
    assert ptr.dtype == ent.dtype == np.int32 and ptr[0] == 1 and ptr[-1] == 2 * body.i.size + 1
    k1 = np.arange(1, body.i.size + 1)
    assert np.array_equal(np.sort(ent), np.sort(np.concatenate([k1, -k1])))  # +k and -k once each
    for a in range(body.n):
        mine = ent[ptr[a] - 1:ptr[a + 1] - 1]
        k = np.abs(mine) - 1
        assert np.all(np.where(mine > 0, body.i[k], body.j[k]) == a)  # each entry a pair of particle a
        assert np.all(np.diff(np.where(mine > 0, 0, body.i.size) + k) > 0)  # first side, then second, by k


def _fused_call_args(body):
    fa = tlsph._fused_args(body, 1.0e9, 0.0)
    n = body.n
    x, v = np.asfortranarray(body.X), np.zeros((2, n), order="F")
    F = np.asfortranarray(np.broadcast_to(np.eye(2)[:, :, None], (2, 2, n)))
    return fa, [*fa["pairs"], fa["dX"], x, v, F,
                np.zeros((2, 2, n), order="F"), fa["linv"], np.zeros((4, n)).T, np.zeros(n), np.zeros(n),
                fa["stiff"], fa["damp"], False, fa["work"]]


def test_the_cores_fused_step_names_a_bad_list():
    body, _, _ = _body()
    fa, args = _fused_call_args(body)
    fint, fhg, energy = fcore.tl_step_forces(*args)
    assert np.abs(fint).max() == 0 and np.abs(fhg).max() == 0 and energy == 0  # at rest, unstressed
    args[3] = fa["pairs"][3] * 0
    with pytest.raises(core.CoreError, match="names no pair"):
        fcore.tl_step_forces(*args)
    args[3], args[2] = fa["pairs"][3], fa["pairs"][2][::-1].copy()
    with pytest.raises(core.CoreError, match="list by particle"):
        fcore.tl_step_forces(*args)
    with pytest.raises(ValueError, match="backend 'c'"):
        tlsph.run_tl_bar(1.0e-4, backend="c")


@pytest.mark.parametrize("rate_law", ["plastic", "implicit", "total"])
def test_the_fused_step_is_the_numpy_material_law_to_round_off(rate_law):
    """The core's fused step (backend "fused", the default) against the core's pair sums with the
    numpy material law (febar.MaterialPoints): the notched bar at 0.1 mm to 6 us, yielded across its
    notch (951 steps; measured: every field the same to 2.7e-12 of its largest, every energy to 8.8e-14,
    the time exactly; round-off, the bounds 3x the fields' and a floor of 1e-12 for the energies)."""
    kw = dict(notch="mapped", rate_law=rate_law, fields=True, until="time", max_time=6.0e-6)
    fused, ref = (tlsph.run_tl_bar(1.0e-4, backend=b, **kw) for b in ("fused", "fortran"))
    assert fused["steps"] == ref["steps"] and fused["time"] == pytest.approx(ref["time"], rel=1e-12)
    for k in ("work", "kinetic", "internal", "hourglass_energy"):
        assert fused["energy"][k] == pytest.approx(ref["energy"][k], rel=1e-12)
    for k in ("eps_p", "damage", "p", "tau", "x"):
        a, b = fused["fields"][k], ref["fields"][k]
        assert np.abs(a - b).max() <= 8e-12 * np.abs(b).max()
    assert fused["neck"]["mean"] > 0.1  # the bar has yielded: the law was exercised


def _mirror_images(X, i):
    """Particle i and its images under the bar's two mirrors (the bar's axis, and its mid length:
    the grips move at 0 and `speed`, which is the same bar seen moving at speed / 2), found in the
    reference positions X."""
    lo, hi = X.min(axis=1), X.max(axis=1)
    out = set()
    for flip in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
        centre, f = 0.5 * (lo + hi), np.array(flip, dtype=float)
        image = centre + f * (X[:, i] - centre)
        dist = np.hypot(*(X - image[:, None]))
        j = int(np.argmin(dist))
        assert dist[j] < 1e-6 * (hi - lo).min()  # the lattice is symmetric: every image is a particle
        out.add(j)
    return out


def test_the_fused_step_fails_the_same_particle_at_the_same_step():
    """The same to the first failed particle (3,230 steps), up to the bar's mirrors. With the
    previous step's rate in the flow stress ("plastic", the default) a yielding particle can
    alternate between plastic and elastic steps (docs/model.md), and round-off decides some of those
    steps: measured, the plastic strains differ by up to 9e-6 of the largest, the energies by 3e-8.
    The particles that fail first are mirror images of each other, reaching eps_f at the same step,
    and which of them is the most strained is round-off's choice: the two backends may name either.
    The bounds are 3x the largest differences among six runs (both backends, and the grip speed
    changed by 1e-14 to 3e-14: round-off's spread): failure ratio 2.9e-8, work and internal energy
    3.3e-8, plastic strains 9.0e-6 of the largest."""
    kw = dict(notch="mapped", fields=True, until="first", max_time=4.0e-5)
    fused, ref = (tlsph.run_tl_bar(1.0e-4, backend=b, **kw) for b in ("fused", "fortran"))
    ff, fr = fused["first_failure"], ref["first_failure"]
    X = ref["fields"]["X"]
    images = _mirror_images(X, fr["failed_node"])
    assert len(images) == 4  # off both mirror lines: four particles, any of which round-off may fail first
    assert ff["steps"] == fr["steps"] and ff["failed_node"] in images
    assert ff["ratio"] == pytest.approx(fr["ratio"], rel=9e-8)
    for k in ("work", "internal"):
        assert fused["energy"][k] == pytest.approx(ref["energy"][k], rel=1e-7)
    assert np.abs(fused["fields"]["eps_p"] - ref["fields"]["eps_p"]).max() <= 2.7e-5 * ref["fields"]["eps_p"].max()


def test_the_fused_step_gives_the_same_bar_on_one_thread_and_on_two():
    kw = dict(d=1.0e-4, max_time=2.3e-5, notch="mapped", until="time", fields=True, record_every=200)
    one, two = (tlsph.run_tl_bar(threads=t, **kw) for t in (1, 2))
    assert one["failed"] and one["cut_pairs"] > 0  # past the first failures: the crack's cuts too
    assert one["history"] == two["history"] and one["energy"] == two["energy"]
    for k in ("x", "eps_p", "damage", "F"):
        assert np.array_equal(one["fields"][k], two["fields"][k])


def test_the_bar_keeps_its_energy_and_yields_in_its_notch():
    r = tlsph.run_tl_bar(5.0e-5, max_time=4.0e-6, alpha=1.0)
    e = r["energy"]
    balance = e["kinetic"] + e["internal"] - e["kinetic0"] - e["work"] - e["hourglass_work"]
    assert abs(balance) < 1.5e-3 * e["work"]  # measured 5.2e-4 (docs/verification.md, Measured errors): 3x that
    assert not r["failed"] and r["neck"]["mean"] > 0.02
    # the notch's section strains more than the bar's far rows: the largest strain lies near it
    assert abs(r["neck"]["max_zone"]["y_mm"]) < 0.2
    with pytest.raises(ValueError, match="alpha"):
        tlsph.run_tl_bar(5.0e-5, alpha=-1.0)
    with pytest.raises(ValueError, match="until"):
        tlsph.run_tl_bar(5.0e-5, until="break")


def test_a_long_run_reports_its_progress_on_stderr(capsys):
    r = tlsph.run_tl_bar(1.0e-4, max_time=2.0e-7, progress=1e-9)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == r["steps"] and err[-1].startswith(f"tlsph 0.1 mm: t = {r['time'] * 1e6:.3f} us, step "
                                                         f"{r['steps']}, grip force")
    tlsph.run_tl_bar(1.0e-4, max_time=2.0e-7)
    assert capsys.readouterr().err == ""  # none by default
    with pytest.raises(ValueError, match="progress -1"):
        tlsph.run_tl_bar(1.0e-4, progress=-1.0)


def test_the_mapped_bar_fills_the_notched_bar_with_smooth_notches():
    d = 5.0e-5
    X, vol, row, col, itype, v, ny = tlsph.mapped_bar(d, 3, 20.0)
    area = tlsph.WIDTH * (tlsph.LENGTH + 6 * d) - np.pi * tlsph.NOTCH_RADIUS**2
    # the rows sample the notch's arc at their mid height: measured 6.1e-4 short, the bound 3x that
    assert vol.sum() == pytest.approx(area, rel=1.8e-3)
    # each row's outer particles half a row spacing inside the bar's edge at that height
    y = X[1]
    half = 0.5 * tlsph.WIDTH - np.sqrt(np.maximum(tlsph.NOTCH_RADIUS**2 - (y - 0.5 * ny * d) ** 2, 0.0))
    edge = col == col.max()
    assert np.allclose(X[0][edge], half[edge] * (1.0 - 1.0 / (col.max() + 1)), rtol=1e-12)  # measured: exact
    assert set(np.unique(itype)) == {-1, 0, 1} and np.all(v[1][itype == -1] == 20.0) and np.all(v[:, itype == 0] == 0)
    with pytest.raises(ValueError, match="notch"):
        tlsph.run_tl_bar(d, notch="smooth")


def test_a_warm_band_seeds_the_neck_of_a_plain_bar():
    runs = [tlsph.run_tl_bar(1.0e-4, max_time=1.0e-5, notch_radius=0.0, until="time", **kw)
            for kw in ({}, {"warm_k": 30.0, "warm_width": 0.5e-3})]
    cold, warm = (r["neck"]["section_strain"] for r in runs)
    assert warm > 1.05 * cold > 0.03
    with pytest.raises(ValueError, match="warm_k"):
        tlsph.run_tl_bar(1.0e-4, max_time=1.0e-7, warm_k=-1.0)
    with pytest.raises(ValueError, match="warm_width without warm_k"):
        tlsph.run_tl_bar(1.0e-4, max_time=1.0e-7, warm_width=0.5e-3)


def _cut_by(failed, body):
    """The pairs of body cut by failing the particles `failed`, by the module's rule."""
    half = np.stack([0.5 * body.vol / 1.0e-3, np.full(body.n, 0.5e-3)])
    cut = np.zeros(body.i.size, dtype=bool)
    for k in failed:
        cut |= tlsph.crossing_pairs(body.X, half, body.i, body.j, int(k))
    return cut


def test_a_failed_row_cuts_every_pair_across_it_and_a_failed_particle_only_those_through_it():
    body, col, row = _body(nx=12, ny=12)
    i, j = body.i, body.j
    below, above = (np.flatnonzero(row == r) for r in (0, 11))
    # a failed row: every pair from below it to above it, and every pair of its own, is cut; no other
    cut = _cut_by(np.flatnonzero(row == 6), body)
    across = (np.minimum(row[i], row[j]) <= 6) & (np.maximum(row[i], row[j]) >= 6)
    assert np.array_equal(cut, across)
    assert febar.separated(body.n, i[~cut], j[~cut], below, above)
    assert not febar.separated(body.n, i, j, below, above)
    # one failed particle inside: its own pairs and those that pass through its cell, and the body
    # stays whole
    k = int(np.flatnonzero((col == 6) & (row == 6))[0])
    cut = _cut_by([k], body)
    pair = {(min(a, b), max(a, b)) for a, b in zip(i[cut], j[cut])}
    at = {(int(c), int(r)): n for n, (c, r) in enumerate(zip(col, row))}
    assert (at[5, 6], at[7, 6]) in pair and (at[6, 5], at[6, 7]) in pair  # over it, along and across
    assert (at[5, 5], at[7, 7]) in pair  # through it diagonally
    assert (at[5, 7], at[7, 7]) not in pair and (at[5, 5], at[6, 4]) not in pair  # beside it
    assert np.all(cut[(i == k) | (j == k)])
    assert not febar.separated(body.n, i[~cut], j[~cut], below, above)
    # a crack of failed cells that touch only at their corners (a diagonal) closes the body too
    diag = np.flatnonzero(col == row)
    left, right = np.flatnonzero((col == 0) & (row > 0)), np.flatnonzero((col == 11) & (row < 11))
    cut = _cut_by(diag, body)
    assert febar.separated(body.n, i[~cut], j[~cut], left, right)


def test_the_components_are_those_of_the_links():
    lab = febar.components(7, np.array([0, 1, 5, 3]), np.array([1, 2, 6, 2]))
    assert list(lab) == [0, 0, 0, 0, 4, 5, 5]
    assert febar.separated(7, np.array([0, 1]), np.array([1, 2]), np.array([0]), np.array([3]))
    assert not febar.separated(7, np.array([0, 1, 2]), np.array([1, 2, 3]), np.array([0]), np.array([3]))


def test_the_notched_bar_breaks_in_its_notch_when_its_pairs_are_cut_and_not_when_they_are_kept():
    runs = {crack: tlsph.run_tl_bar(1.0e-4, max_time=2.47e-5, until="time", notch="mapped", crack=crack,
                                    record_every=1) for crack in ("cut", "keep")}
    cut, keep = runs["cut"], runs["keep"]
    assert cut["first_failure"] == keep["first_failure"]  # the same bar up to the first failure
    frac = cut["fracture"]
    assert "fracture" not in keep and keep["cut_pairs"] == 0
    assert cut["first_failure"]["time"] < frac["time"] < 2.37e-5
    # the crack: in the notch's section (its two middle rows), all of whose particles are failed or
    # cut loose, and the rows further off stay attached
    near = {r["row"]: r for r in frac["rows_near"]}
    mid = frac["crack_section"]["row"]
    assert mid in (17, 18) and near[mid]["loose"] == near[mid]["particles"] and near[mid]["failed"] > 0
    assert all(near[r]["loose"] == 0 for r in near if abs(r - 17.5) > 2)
    # read where its particles were cut loose, the crack's row is the most strained
    assert near[mid]["strain"] == pytest.approx(frac["crack_section"]["section_strain"])
    assert all(near[mid]["strain"] > near[r]["strain"] for r in near if abs(r - 17.5) > 1)
    assert 0.3 < frac["ratio"] < 1.5 and frac["section_strain"] >= cut["first_failure"]["section_strain"]
    # the grip force's fall to half its peak (the finite elements' fracture), read as the rest are
    half = cut["half_force"]
    assert cut["first_failure"]["time"] < half["time"] <= frac["time"]
    assert half["ratio"] == pytest.approx(half["section_strain"] / half["eps_f"])
    assert cut["first_failure"]["section_strain"] <= half["section_strain"] <= frac["section_strain"]
    # a microsecond after the fracture the broken bar carries little of its peak force, the kept one most
    for r, lo, hi in ((cut, -0.2, 0.2), (keep, 0.5, 1.0)):
        h = np.array(r["history"])
        late = h[h[:, 0] > frac["time"] + 1.0e-6, 1].mean() / r["peak_force"]
        assert lo < late < hi
    for r in runs.values():
        e = r["energy"]
        balance = e["kinetic"] + e["internal"] - e["kinetic0"] - e["work"] - e["hourglass_work"]
        # measured 1.41e-3 (cut, 2 us past its fracture) and 1.2e-4 (kept): the bound 1.4x the larger
        assert abs(balance) < 0.002 * e["work"]
    with pytest.raises(ValueError, match="crack"):
        tlsph.run_tl_bar(1.0e-4, crack="open")
    with pytest.raises(ValueError, match="needs crack 'cut'"):
        tlsph.run_tl_bar(1.0e-4, until="fracture", crack="keep")


@pytest.mark.slow
@pytest.mark.xfail(raises=AssertionError, reason="physics check that fails: the plain total-Lagrangian bar's section strain at "
                   "its fracture (the grip force fallen to half its peak) is 0.754 of eps_f at the triaxiality there "
                   "at 0.05 mm, and 0.835, 0.890 and 0.858 at 0.025, 0.0125 and 0.00625 mm (not settled); the finite "
                   "elements give 0.925, 0.912 and 0.904 at NX = 32, 64 and 96; docs/damage.md")
def test_the_plain_bars_section_strain_at_its_fracture_is_eps_f_at_the_measured_triaxiality():
    """The tensile bar's SPH check on the total-Lagrangian bar without notches (its neck seeded by a band 30 K
    warmer), read as the finite elements' is: at the grip force's fall to half its peak, the middle
    section's strain 2/sqrt(3) ln(W0/W) against eps_f at the history averages of the triaxiality, rate
    and temperature there. 0.05 mm: about 20,000 steps."""
    bar = tlsph.run_tl_bar(5.0e-5, notch_radius=0.0, warm_k=30.0, max_time=2.0e-4, until="fracture", notch="mapped")
    half = bar["half_force"]
    assert bar["first_failure"]["time"] < half["time"] <= bar["fracture"]["time"]
    assert half["ratio"] == pytest.approx(1.0, abs=0.10)


def test_the_crack_rules_parameters_change_the_crack_and_are_checked():
    """cell_reach < 1 cuts only the pairs through the middle of a failed particle's cell: fewer pairs
    are cut, and the energy is kept; detach and cell_reach out of range, or with the pairs kept, are
    refused."""
    runs = {c: tlsph.run_tl_bar(1.0e-4, max_time=4.0e-5, until="fracture", notch="mapped", cell_reach=c,
                                record_every=1) for c in (1.0, 0.5)}
    a, b = runs[1.0], runs[0.5]
    assert a["crack_rule"] == {"detach": tlsph.DETACH, "cell_reach": 1.0} and b["crack_rule"]["cell_reach"] == 0.5
    assert a["first_failure"] == b["first_failure"]  # the same bar up to its first failure
    step = a["first_failure"]["steps"]
    ha, hb = np.array(a["history"]), np.array(b["history"])
    # the failed particles are cut loose at the end of their step: the next record has them
    assert ha[step - 1, 3] == hb[step - 1, 3] == 0 and ha[step, 3] >= ha[step, 2] and hb[step, 3] >= hb[step, 2]
    # at 0.1 mm the bar breaks in its notch with whole cells cut; with half cells pairs go on across
    # the failed row, through the gaps between its half cells: its grip force halves, it does not come apart
    assert a["fracture"]["crack_section"]["row"] in (17, 18) and "fracture" not in b
    assert b["half_force"]["time"] > b["first_failure"]["time"] and b["loose"] < a["loose"]
    for r in runs.values():
        e = r["energy"]
        balance = e["kinetic"] + e["internal"] - e["kinetic0"] - e["work"] - e["hourglass_work"]
        # measured 4.3e-4 (cell_reach 1) and 2.3e-4 (0.5) (docs/verification.md, Measured errors): 3x that
        assert abs(balance) < 1.3e-3 * e["work"]
    assert 0 < b["cut_pairs"] < a["cut_pairs"]
    # a cell of half the reach is met by a subset of the pairs, fewer of them
    body, col, row = _body(nx=11, ny=11)
    half = np.full((2, body.n), 0.5e-3)
    k = int(np.flatnonzero((col == 5) & (row == 5))[0])
    full, part = (tlsph.crossing_pairs(body.X, c * half, body.i, body.j, k) for c in (1.0, 0.5))
    assert np.all(full[part]) and 0 < part.sum() < full.sum()
    for kw, match in (({"detach": 0.0}, "detach 0.0"), ({"detach": 1.0}, "detach 1.0"),
                      ({"cell_reach": 0.0}, "cell_reach 0.0"), ({"cell_reach": 1.5}, "cell_reach 1.5"),
                      ({"crack": "keep", "detach": 0.1}, "only with crack 'cut'")):
        with pytest.raises(ValueError, match=match):
            tlsph.run_tl_bar(1.0e-4, **kw)
