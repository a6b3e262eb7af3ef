"""The case keys that set the core's solid parameters (case.SolidKey) against the core's
table (fortran/solid/sph_solid_params.f90), field by field: names, types, defaults, allowed
values and rules; every parameter of the table set by exactly one source; and a run and an
erosion-sph deck given each key's value (docs/architecture.md, "Adding a solid option")."""

import dataclasses
import math

import pytest

from erosion import case, core
from erosion.impact import driver
from erosion.model import solid

#: case keys whose default is the case's own, not the core's (the core keeps its default for
#: SolidConfig and its verification cases): key -> why
OWN_DEFAULTS = {"numerics.flow_stress_rate": "case files use the implicit rate since version 0.2"}

#: the core's parameters that no case sets: a run takes the core's default
LEFT_AT_CORE_DEFAULT = {"as_n", "grad_corr", "delta"}

#: a resolved case in which every key's value can be carried to the core
BASE = case.load_case("default", **{"target.spacing_mm": 0.4})


def _core_accepts(name, value) -> bool:
    try:
        core.check_solid_param(name, float(value))
    except core.CoreInputError:
        return False
    return True


def _probes(p):
    """Values on and around the ends of a number parameter's rule, in the case's units."""
    ends = [v for v in (p.lo, p.hi) if math.isfinite(v) and abs(v) < 1e300]
    out = {0.0, 0.5, 1.0, 2.0, -1.0}
    for v in ends:
        out |= {v, v - 1e-9 * max(1.0, abs(v)), v + 1e-9 * max(1.0, abs(v)), v - 1, v + 1}
    return sorted(out) if p.kind is float else sorted({int(round(v)) for v in out})


def test_every_solid_key_agrees_with_the_core_table_field_by_field():
    table = {p.name: p for p in core.solid_params()}
    fields = {f.name: f for f in dataclasses.fields(solid.SolidConfig)}
    assert len(case.SOLID_KEYS) >= 15 and "numerics.flow_stress_rate" in case.SOLID_KEYS  # the table is read
    bad = []
    for key, spec in case.SOLID_KEYS.items():
        t, k = key.split(".")
        where = f"{key} (the core's {spec.field!r})"
        p = table.get(spec.field)
        if p is None:
            bad.append(f"{where}: no such parameter in the core's table")
            continue
        typ, default, check, _ = case.SCHEMA[t][k]
        want = str if p.choices else p.kind
        if typ is not want:
            bad.append(f"{where}: type {typ.__name__}, the core's {want.__name__}")
        if p.choices and case.CHOICES.get(key) != p.choices:
            bad.append(f"{where}: allowed values {case.CHOICES.get(key)}, the core's {p.choices}")
        core_default = spec.core_value(default, BASE)
        if key in OWN_DEFAULTS:
            if not _core_accepts(p.name, core_default):
                bad.append(f"{where}: its own default {default!r} is refused by the core")
        elif core_default != p.default or core_default != fields[p.name].default:
            bad.append(f"{where}: default {default!r} ({core_default!r} in the core's units), the core's "
                       f"{p.default!r}")
        if p.choices or p.kind is bool:
            continue
        if check is None or check[0] != p.words:
            bad.append(f"{where}: rule {check and check[0]!r}, the core's {p.words!r}")
            continue
        for v in _probes(p):
            if check[1](v) != _core_accepts(p.name, spec.core_value(v, BASE)):
                bad.append(f"{where}: the case {'accepts' if check[1](v) else 'refuses'} {v!r}, the core not")
    assert not bad, "case keys that disagree with the core's solid table:\n" + "\n".join(bad)


def test_every_core_parameter_is_set_by_exactly_one_source():
    by_field = {}
    for key, spec in case.SOLID_KEYS.items():
        by_field.setdefault(spec.field, []).append(key)
    for name in case.SOLID_DERIVED:
        by_field.setdefault(name, []).append(f"derived ({case.SOLID_DERIVED[name][0]})")
    material = {*solid.MATERIAL_KEYS, "eos", "beta_tq"}
    bad = []
    for p in core.solid_params():
        keys = by_field.get(p.name, [])
        if len(keys) > 1:
            bad.append(f"{p.name!r}: set by {', '.join(keys)}")
        elif not keys and p.name not in material | LEFT_AT_CORE_DEFAULT:
            bad.append(f"{p.name!r}: set by no case key: give it one in case.SCHEMA (a SolidKey), or list it in "
                       "LEFT_AT_CORE_DEFAULT here")
        elif keys and p.name in LEFT_AT_CORE_DEFAULT:
            bad.append(f"{p.name!r}: set by {keys[0]} but listed in LEFT_AT_CORE_DEFAULT")
    assert not bad, "the core's solid parameters (fortran/solid/sph_solid_params.f90):\n" + "\n".join(bad)


def _other_value(key, spec):
    """A value of the key other than its default that the case and the core accept."""
    t, k = key.split(".")
    typ, default, check, _ = case.SCHEMA[t][k]
    if spec.param.choices:
        return next(c for c in spec.param.choices if c != default)
    if typ is bool:
        return not default
    for v in (default * 0.5, default + 1, 0.1, 2, 0.25):
        v = typ(v)
        if v != default and (check is None or check[1](v)):
            return v
    raise AssertionError(key)


def _deck_solid(path) -> dict:
    text = path.read_text()
    group = text[text.index("&solid"):].split("/", 1)[0].splitlines()[1:]
    return dict(tuple(a.strip() for a in line.split("=", 1)) for line in group)


@pytest.mark.parametrize("key", sorted(case.SOLID_KEYS))
def test_each_solid_key_reaches_the_core_and_the_deck(key, tmp_path):
    spec = case.SOLID_KEYS[key]
    value = _other_value(key, spec)
    sets = {key: value}
    if spec.used_when:
        sets[spec.used_when[0]] = spec.used_when[1][0]
    c = case.apply_sets(BASE, sets)
    cfg = driver.setup(c).cfg
    assert getattr(cfg, spec.field) == spec.core_value(value, c) != getattr(driver.setup(BASE).cfg, spec.field)
    if cfg.damage:
        return  # erosion-sph decks do not carry damage
    deck = _deck_solid(driver.write_deck(c, tmp_path / "deck"))
    assert deck[spec.field] == driver._nml(getattr(cfg, spec.field))


def test_a_key_of_no_core_parameter_is_refused_with_its_name():
    with pytest.raises(KeyError, match="'nosuch' is not a parameter of the core's solid table"):
        case.SolidKey("nosuch", "help")
    with pytest.raises(ValueError, match="'damage_length'.* needs a default in the case's units"):
        case.SolidKey("damage_length", "help", to_core=lambda v, c: v)
