"""Names across the Fortran boundary (docs/architecture.md): the core defines the
history columns, the body-state slots, the frame columns of erosion-sph and the
solid's parameters once; Python reads them and has a name for every one of them,
and nothing more."""

import dataclasses
import math

import numpy as np
import pytest

from erosion import core
from erosion.impact import driver as impact
from erosion.model import solid


def test_every_record_of_the_core_has_its_names():
    hist, body, frame = core.names("history"), core.names("body"), core.names("frame")
    for names in (hist, body, frame):
        assert names and len(set(names)) == len(names)
        assert all(n.isidentifier() for n in names)  # usable as attributes: solid.HIST.contacts
    assert solid.HIST_NAMES == hist and solid.BODY_NAMES == body and solid.FRAME_NAMES == frame
    assert [getattr(solid.HIST, n) for n in hist] == list(range(len(hist)))
    with pytest.raises(core.CoreError, match="unknown record 'nosuch'"):
        core.names("nosuch")


def test_the_history_holds_the_body_state_in_its_order():
    """history_row copies the body's state into the columns xc .. contacts in one slice."""
    h, b = list(solid.HIST_NAMES), list(solid.BODY_NAMES)
    k = h.index(b[0])
    assert h[k:k + len(b)] == b


def test_the_core_fills_exactly_the_named_columns_and_slots():
    """An advance returns one history column per name and keeps one body slot per name;
    the named columns hold what their names say."""
    cfg = solid.SolidConfig(strength=0)
    from erosion.model.lattice import target_block

    st = target_block(cfg, 1e-3, 0.5e-3, 0.1e-3)
    body = solid.Body(points=np.array([[-1e-4, 1e-4], [0.0, 0.0]]), normals=np.array([[0.0, 0.0], [-1.0, -1.0]]),
                      h=1.2e-4, mass=1e-3, inertia=1e-9)
    B = solid.BODY
    body.state[[B.xc, B.yc]] = [0.0, 5e-3]
    body.state[[B.vx, B.vy]] = [3.0, -2.0]
    body.state[B.omega] = 7.0
    assert body.state.shape == (len(solid.BODY_NAMES),)
    h = solid.advance(cfg, st, 3, body=body)
    assert h.shape == (3, len(solid.HIST_NAMES))
    H = solid.HIST
    assert h[-1, H.time] == pytest.approx(st.time) and np.all(h[:, H.dt] > 0)
    assert h[-1, H.xc] == body.state[B.xc] and h[-1, H.vx] == 3.0 and h[-1, H.vy] == -2.0
    assert h[-1, H.theta] == pytest.approx(7.0 * st.time) and h[-1, H.omega] == 7.0
    assert np.all(h[:, H.contacts] == 0) and body.state[B.contacts] == 0  # far from the target


def test_a_body_state_of_the_wrong_size_is_refused():
    cfg = solid.SolidConfig()
    from erosion.model.lattice import target_block

    st = target_block(cfg, 1e-3, 0.5e-3, 0.1e-3)
    body = solid.Body(points=np.zeros((2, 1)), normals=np.zeros((2, 1)), h=1e-4, mass=1.0, inertia=1.0,
                      state=np.zeros(len(solid.BODY_NAMES) + 1))
    with pytest.raises(core.CoreError, match="bstate must have"):
        solid.advance(cfg, st, 1, body=body)


def test_every_frame_column_of_erosion_sph_is_read_back_by_name():
    """impact.post reads each column of erosion-sph's frame files into a state array,
    by the core's names: no column without an entry and no entry without a column."""
    assert set(impact.POST_FIELDS) == set(solid.FRAME_NAMES)
    st = solid.SolidState(x=np.zeros((2, 3)), v=np.zeros((2, 3)), mass=np.ones(3), rho=np.ones(3), h=np.ones(3),
                          itype=np.ones(3))
    for attr, k in impact.POST_FIELDS.values():
        a = getattr(st, attr)
        assert (a if k is None else a[k]).shape == (3,)


def test_every_parameter_of_the_core_is_a_field_of_solid_config_and_back():
    """The core's parameter table and Python's SolidConfig: the same names (dim, set from the
    arrays, is Python's only), kinds and defaults."""
    params = core.solid_params()
    names = [p.name for p in params]
    assert len(names) == len(set(names)) >= 30
    fields = {f.name: f for f in dataclasses.fields(solid.SolidConfig)}
    assert set(fields) - {"dim"} == set(names)
    for p in params:
        assert fields[p.name].type is p.kind and fields[p.name].default == p.default, p.name
        assert p.kind in (float, int, bool) and p.words
    assert solid.SolidConfig().values().shape == (len(params),)
    # the defaults of the table are the copper of the paper's case
    c = solid.SolidConfig()
    assert (c.rho0, c.jc_a, c.strength, c.art_stress) == (8960.0, 90.0e6, 1, False)


@pytest.mark.parametrize("key, value, message", [
    ("nosuch", 1.0, "solid: unknown parameter 'nosuch'"),
    ("cfl", 0.0, "solid: cfl = 0.0000000: must be in (0, 1]"),
    ("cfl", 1.5, "must be in (0, 1]"),
    ("skf", 4.0, "solid: skf = 4.0000000: must be 1 (cubic), 2 (gauss) or 3 (quintic)"),
    ("skf", 1.5, "must be 1 (cubic), 2 (gauss) or 3 (quintic)"),
    ("form", 3.0, "solid: form = 3.0000000: must be an integer from 1 to 2"),
    ("eos", 0.0, "eos = 0.0000000: must be 1 (mie-gruneisen) or 2 (linear)"),
    ("strength", 3.0, "strength = 3.0000000: must be 0 (elastic), 1 (johnson-cook) or 2 (perfectly-plastic)"),
    ("damage", 2.0, "damage = 2.0000000: must be 0 (none) or 1 (johnson-cook)"),
    ("art_stress", 2.0, "must be 0 or 1"),
    ("rho0", 0.0, "rho0 = 0.0000000: must be > 0"),
    ("alpha", -1.0, "alpha = -1.0000000: must be >= 0"),
    ("xsph_eps", 1.1, "must be in [0, 1]"),
    ("beta_tq", math.nan, "beta_tq = NaN"),
    ("jc_d3", math.inf, "must be finite"),
])
def test_the_core_checks_every_parameter_by_name(key, value, message):
    with pytest.raises(core.CoreInputError) as exc:
        core.check_solid_param(key, value)
    assert message in str(exc.value)


def test_every_default_passes_the_core_check():
    for p in core.solid_params():
        core.check_solid_param(p.name, float(p.default))


def test_advance_refuses_a_bad_value_with_its_name():
    cfg = solid.SolidConfig(form=3)
    from erosion.model.lattice import target_block

    st = target_block(solid.SolidConfig(), 1e-3, 0.5e-3, 0.1e-3)
    with pytest.raises(core.CoreInputError, match="solid: form = 3.0000000: must be an integer from 1 to 2"):
        solid.advance(cfg, st, 1)


def test_the_laws_are_named_by_the_core():
    """The case files' law names are the core's: the switch values of its parameter table and
    its contact laws; a name the core does not know is refused by the case."""
    from erosion import case

    assert solid.STRENGTH == {"elastic": 0, "johnson-cook": 1, "perfectly-plastic": 2}
    assert solid.EOS == {"mie-gruneisen": 1, "linear": 2}
    assert solid.DAMAGE == {"none": 0, "johnson-cook": 1}
    assert solid.KERNEL == {"cubic": 1, "gauss": 2, "quintic": 3}
    assert solid.CONTACT == {"radial": 1, "paper": 2} and core.names("contact") == ("radial", "paper")
    for key, names in (("target.strength", solid.STRENGTH), ("numerics.kernel", solid.KERNEL),
                       ("contact.model", solid.CONTACT)):
        for name in names:
            case.apply_set(case.load("default"), key, name)
        with pytest.raises(case.CaseError, match=f"{key} = 'nosuch': allowed values are {', '.join(names)}"):
            case.apply_set(case.load("default"), key, "nosuch")


@pytest.mark.parametrize("field, value, message", [
    ("model", 3, "body: model = 3: must be 1 (radial) or 2 (paper)"),
    ("chi", 1.0, "body: chi = 1.0000000: must be in [0, 1)"),
    ("mu", -0.1, "body: mu = -0.10000000: must be >= 0"),
    ("range", 0.0, "body: range = 0.0000000: must be > 0"),
    ("mode", 5, "body: mode = 5: must be 0 (none), 1 (free) or 2 (prescribed)"),
])
def test_the_core_checks_the_contact_switches_and_constants(field, value, message):
    """The core refuses a contact model it does not have (it used to run any model but 2 as
    radial), and a chi, mu or contact range outside its range."""
    from erosion.model.lattice import target_block

    cfg = solid.SolidConfig()
    st = target_block(cfg, 1e-3, 0.5e-3, 0.1e-3)
    body = solid.Body(points=np.array([[-1e-4, 1e-4], [0.0, 0.0]]), normals=np.array([[0.0, 0.0], [-1.0, -1.0]]),
                      h=1.2e-4, mass=1e-3, inertia=1e-9)
    setattr(body, field, value)
    with pytest.raises(core.CoreInputError) as exc:
        solid.advance(cfg, st, 1, body=body)
    assert message in str(exc.value)


def test_every_parameter_of_the_fluid_table_is_a_field_of_fluid_config_and_back():
    from erosion.book import fluid

    params = core.params("fluid")
    fields = {f.name: f for f in dataclasses.fields(fluid.FluidConfig)}
    assert set(fields) - {"dim"} == {p.name for p in params} and len(params) >= 30
    for p in params:
        assert fields[p.name].type is p.kind and fields[p.name].default == p.default, p.name
        core.check_param("fluid", p.name, float(p.default))
    # the Python default of nnps was 2 and the core's 1; there is one default now
    assert fluid.FluidConfig().nnps == 2 and fluid.FluidConfig().summation_density is True
    with pytest.raises(core.CoreInputError, match=r"fluid: nnps = 3.0000000: must be 1 \(direct\) or 2 \(cells\)"):
        core.check_param("fluid", "nnps", 3)
    with pytest.raises(core.CoreInputError, match=r"fluid: gamma = 1.0000000: must be > 1"):
        fluid.FluidConfig(gamma=1.0).validate()
    with pytest.raises(core.CoreInputError, match="fluid: unknown parameter 'nosuch'"):
        core.check_param("fluid", "nosuch", 1)
    with pytest.raises(core.CoreError, match="unknown table 'gas'"):
        core.params("gas")


def test_an_erosion_sph_fluid_deck_is_read_by_name(tmp_path, erosion_sph):
    """The &fluid group is set key by key through the core's table: several items on a line,
    comments, an empty group; an unknown key or a bad value is an error naming it."""
    import subprocess

    from erosion.book.fluidrun import write_deck

    deck = write_deck("shocktube-book", tmp_path / "deck", max_steps=2)
    text = deck.read_text()
    start, end = text.index("&fluid"), text.index("/", text.index("&fluid"))
    body = [ln.strip() for ln in text[start + len("&fluid"):end].splitlines() if ln.strip()]
    deck.write_text(text[:start] + "&fluid ! the book's switches\n  " + ", ".join(body) + "\n" + text[end:])
    r = subprocess.run([str(erosion_sph), str(deck)], cwd=deck.parent, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    for item, message in (("bogus = 1", "fluid: unknown parameter 'bogus'"),
                          ("skf = 9", "fluid: skf = 9.0000000: must be 1 (cubic), 2 (gauss) or 3 (quintic)"),
                          ("gamma = abc", "fluid: gamma = abc: not a number")):
        deck.write_text(text[:start] + "&fluid\n  " + item + "\n" + text[end:])
        r = subprocess.run([str(erosion_sph), str(deck)], cwd=deck.parent, capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 1 and message in r.stderr, r.stderr
