"""Impact case files (TOML): schema, strict validation, defaults.

Every key has a unit in its name where it is not SI (``_mm``, ``_deg``).
Unknown keys, wrong types and out-of-range values are errors that name the
key and what is allowed. ``resolve`` returns the full case with every
default filled in; it is written into the results.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib


from .errors import CaseError  # noqa: F401  (erosion.case.CaseError: the name to catch)


# key: (type, default, check, help). type is float, int, bool, str, or "vertices".
_POS = ("> 0", lambda v: v > 0)
_NONNEG = (">= 0", lambda v: v >= 0)
SCHEMA = {
    "particle": {
        "shape": (str, "rhombus", None, "square | rhombus | triangle | regular_polygon | particle_A | particle_B | "
                  "particle_C | polygon (then vertices_mm or vertices_file)"),
        "side_mm": (float, 5.46, _POS, "side of square, rhombus, triangle [mm]"),
        "acute_angle_deg": (float, 60.0, ("in (0, 90]", lambda v: 0 < v <= 90), "acute angle of the rhombus [deg]"),
        "n_sides": (int, 6, (">= 3", lambda v: v >= 3), "sides of regular_polygon"),
        "circumradius_mm": (float, 1.0, _POS, "circumradius of regular_polygon [mm]"),
        "size_mm": (float, 0.0, _NONNEG, "size (max Feret diameter) of particle_A/B/C; 0 = the library's [mm]"),
        "vertices_mm": ("vertices", None, None, "corner vertices [[x, y], ...] of shape = polygon [mm]"),
        "vertices_file": (str, "", None, "CSV (x,y per line) or JSON ([[x, y], ...]) vertex file [mm]"),
        "material": (str, "steel", None, "rigid particle material of the library (its density)"),
        "density": (float, 0.0, _NONNEG, "density [kg/m^3]; 0 = the material's"),
        "thickness_mm": (float, 6.0, _POS, "thickness B [mm] (scales masses and volumes only)"),
        "boundary_spacing_mm": (float, 0.0, _NONNEG, "boundary point spacing [mm]; 0 = the target spacing (with "
                                "contact.range = spacing: the contact distance, if smaller)"),
        "reference_vertex": (int, 0, _NONNEG, "vertex that defines the orientation line (centroid -> vertex)"),
        "corner_radius_mm": (float, 0.0, _NONNEG, "tip radius of every corner [mm]: each corner becomes an arc "
                             "tangent to its two edges (mass, inertia and boundary points follow it; the "
                             "impact descriptors use the sharp corners); 0 = sharp"),
    },
    "impact": {
        "speed": (float, 85.0, _POS, "centroid speed V_i [m/s]"),
        "angle_deg": (float, 50.0, ("in (0, 180)", lambda v: 0 < v < 180), "impact angle alpha_i to the surface [deg]"),
        "orientation_deg": (float, 50.0, ("in [-360, 360]", lambda v: -360 <= v <= 360),
                            "initial orientation theta_i [deg], CCW from the downward vertical"),
        "omega": (float, 0.0, None, "initial angular velocity [rad/s], CCW positive"),
        "gap_mm": (float, 0.02, _NONNEG, "clearance between the lowest vertex and the contact range [mm]"),
        "x_mm": (float, -2.0, None, "x of the impacting vertex at the start [mm] (target centre at 0)"),
    },
    "target": {
        "material": (str, "ofhc-copper", None, "target material of the library"),
        "length_mm": (float, 16.0, _POS, "length L [mm]"),
        "depth_mm": (float, 5.0, _POS, "depth H [mm]"),
        "spacing_mm": (float, 0.1, _POS, "node spacing d_ini [mm]"),
        "h_factor": (float, 1.2, ("in [1, 2]", lambda v: 1 <= v <= 2), "smoothing length h / d_ini"),
        "fixed_layers": (int, 3, (">= 1", lambda v: v >= 1), "fixed node layers at the bottom (and sides)"),
        "fixed_sides": (bool, True, None, "hold the side layers fixed (else free sides)"),
        "strength": (str, "johnson-cook", None, "johnson-cook | perfectly-plastic | elastic"),
        "grading": (str, "uniform", None, "uniform (spacing d everywhere) | graded (d only in a surface zone, "
                    "coarser in 2:1 steps with depth and to the sides; docs/model.md)"),
        "fine_from_mm": (float, 0.0, None, "graded: x where the fine zone starts [mm]; from = to = 0: derived "
                         "from the impact"),
        "fine_to_mm": (float, 0.0, None, "graded: x where the fine zone ends [mm]"),
        "fine_depth_mm": (float, 0.0, _NONNEG, "graded: depth of the fine zone [mm]; 0 = derived from the impact"),
        "levels": (int, 0, _NONNEG, "graded: number of spacings d, 2d, 4d, ...; 0 = the most with the "
                   "coarsest <= min(L, H)/6 (at most 6)"),
        "band_layers": (int, 6, (">= 2", lambda v: v >= 2), "graded: each level's band is more than this many "
                        "of its own spacings thick"),
        "damage": (str, "none", None, "none | johnson-cook (Johnson-Cook 1985 failure; docs/model.md)"),
        "damage_spacing_mm": (float, 0.0, _NONNEG, "johnson-cook: the spacing at which eps_f holds as fitted; > 0 "
                              "scales eps_f by it over each node's spacing (a fracture energy per band width, "
                              "docs/damage.md); 0 = eps_f as fitted at every spacing"),
        "damage_length_mm": (float, 0.0, _NONNEG, "johnson-cook: the material length l of the nonlocal damage "
                             "[mm]; > 0: the damage grows with the plastic strain averaged over l (implicit "
                             "gradient, docs/model.md); 0 = local damage"),
    },
    "numerics": {
        "kernel": (str, "cubic", None, "cubic | gauss | quintic"),
        "cfl": (float, 0.3, ("in (0, 1]", lambda v: 0 < v <= 1), "Courant number"),
        "alpha": (float, 1.0, _NONNEG, "Monaghan viscosity alpha"),
        "beta": (float, 1.0, _NONNEG, "Monaghan viscosity beta"),
        "etq": (float, 0.1, _POS, "viscosity singularity parameter eta"),
        "viscosity_switch": (str, "none", None, "none | balsara (the viscosity of a pair times the mean of "
                             "|div v|/(|div v| + |curl v| + 1e-4 c/h) of its nodes: on in compression, off in "
                             "shear; Balsara 1995, docs/model.md)"),
        "flow_stress_rate": (str, "implicit", None, "the strain rate of the Johnson-Cook flow stress: implicit "
                             "(the rate of the step's own plastic increment, solved with it) | previous (the "
                             "node's plastic rate of the previous step, the default before version 0.2; the rate "
                             "factor then alternates between steps, docs/model.md)"),
        "art_stress": (bool, False, None, "Gray-Monaghan-Swift artificial stress"),
        "art_stress_eps": (float, 0.3, _NONNEG, "artificial stress epsilon"),
        "xsph": (bool, False, None, "XSPH: nodes move with the smoothed velocity"),
        "xsph_eps": (float, 0.5, ("in [0, 1]", lambda v: 0 <= v <= 1), "XSPH epsilon"),
        "form": (int, 1, ("1 or 2", lambda v: v in (1, 2)), "momentum form: 1 paper Eq. 1, 2 sigma/rho^2"),
        "t_end": (float, 1.0e-3, _POS, "end time [s] (the run stops earlier when the particle has left)"),
        "max_steps": (int, 0, _NONNEG, "step limit (0 = none)"),
        "quiet_time": (float, 2.0e-5, _POS, "no contact for this long (and moving away) ends the run [s]"),
        "skip_flight": (bool, False, None, "start the SPH steps when the particle is one node spacing "
                        "above the contact range: its free flight down from impact.gap_mm is done exactly "
                        "(the target at rest does not change); the same run, fewer steps (docs/model.md)"),
    },
    "contact": {
        "chi": (float, 0.0, ("in [0, 1)", lambda v: 0 <= v < 1), "residual penetration chi (paper Eq. 9)"),
        "friction": (float, 0.0, _NONNEG, "Coulomb friction coefficient mu"),
        "model": (str, "radial", None, "penetration: radial (Eqs. 8-9 with n along the node-point line; "
                  "conserves energy) | paper (Eq. 8 as printed, force along n_k; creates energy)"),
        "range": (str, "h", None, "contact distance: h (h_ik = (h_i + h_k)/2, the paper's) | spacing "
                  "(contact.range_spacings x the local node spacing)"),
        "range_spacings": (float, 0.5, ("in (0, 2]", lambda v: 0 < v <= 2), "range = spacing: the contact "
                           "distance in local node spacings"),
    },
    "output": {
        "frames": (int, 40, (">= 2", lambda v: v >= 2), "target frames stored in results.h5"),
        "gif": (bool, True, None, "write impact.gif"),
        "checkpoint_s": (float, 60.0, _POS, "wall seconds between checkpoints"),
    },
    "ensemble": {  # read by the sweep with --realisations N > 1 and by the erosion curve (docs/sweep.md)
        "orientation_deg": (float, 0.5, ("in [0, 45]", lambda v: 0 <= v <= 45), "realisations: half width of "
                            "the uniform perturbation of impact.orientation_deg [deg] (the curve samples the "
                            "orientation over the full turn instead)"),
        "x_spacings": (float, 0.5, ("in [0, 10]", lambda v: 0 <= v <= 10), "realisations: half width of the "
                       "uniform shift of impact.x_mm, in target node spacings (target.spacing_mm)"),
        "speed_relative": (float, 1.0e-4, ("in [0, 0.1]", lambda v: 0 <= v <= 0.1), "realisations: half width "
                           "of the uniform relative perturbation of impact.speed"),
    },
    "limits": {
        "memory_gib": (float, 4.0, _POS, "refuse a case whose estimated memory exceeds this [GiB] (docs/limits.md)"),
    },
    "rigid_plastic": {  # read by the rigid-plastic model only (--model rigid-plastic; docs/rigid-plastic.md)
        "flow_pressure": (float, 0.0, _NONNEG, "flow pressure P of the target [Pa]; 0 = 3 x its Johnson-Cook "
                          "flow stress at strain 0.08 and 1e5/s"),
        "grid_mm": (float, 0.0, _NONNEG, "spacing of the surface grid [mm]; 0 = particle size / 2000"),
        "rtol": (float, 1.0e-6, ("in (0, 0.01]", lambda v: 0 < v <= 0.01), "relative tolerance of the integrator"),
    },
}
TOP_KEYS = {"name": (str, "case", None, "case name"), "description": (str, "", None, "free text")}


def defaults() -> dict:
    out = {k: v[1] for k, v in TOP_KEYS.items()}
    for table, keys in SCHEMA.items():
        out[table] = {k: copy.deepcopy(spec[1]) for k, spec in keys.items()}
    return out


def _check_value(where: str, spec, value):
    typ, _, check, _ = spec
    if typ == "vertices":
        if value is None:
            return None
        if not isinstance(value, list) or not all(isinstance(p, list) and len(p) == 2 for p in value):
            raise CaseError(f"{where}: must be a list of [x, y] pairs")
        try:
            pts = [[float(a), float(b)] for a, b in value]
        except (TypeError, ValueError, OverflowError):
            raise CaseError(f"{where}: vertices must be numbers") from None
        if not all(math.isfinite(c) for p in pts for c in p):
            raise CaseError(f"{where}: vertices must be finite numbers")
        return pts
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CaseError(f"{where} = {value!r}: must be a number")
        try:
            value = float(value)
        except OverflowError:
            raise CaseError(f"{where} = {value!r}: must be finite") from None
        if not math.isfinite(value):
            raise CaseError(f"{where} = {value!r}: must be finite")
    elif typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise CaseError(f"{where} = {value!r}: must be an integer")
    elif typ is bool:
        if not isinstance(value, bool):
            raise CaseError(f"{where} = {value!r}: must be true or false")
    elif typ is str:
        if not isinstance(value, str):
            raise CaseError(f"{where} = {value!r}: must be a string")
    if check is not None and not check[1](value):
        raise CaseError(f"{where} = {value!r}: must be {check[0]}")
    return value


def resolve(data: dict) -> dict:
    """Validate a case dict (as read from TOML) and fill in the defaults."""
    out = defaults()
    if not isinstance(data, dict):
        raise CaseError("a case must be a TOML table")
    for key, value in data.items():
        if key in TOP_KEYS:
            out[key] = _check_value(key, TOP_KEYS[key], value)
        elif key in SCHEMA:
            if not isinstance(value, dict):
                raise CaseError(f"[{key}] must be a table")
            for k, v in value.items():
                if k not in SCHEMA[key]:
                    raise CaseError(f"unknown key {key}.{k}; allowed keys of [{key}]: {', '.join(SCHEMA[key])}")
                out[key][k] = _check_value(f"{key}.{k}", SCHEMA[key][k], v)
        else:
            raise CaseError(f"unknown key or table {key!r}; allowed: {', '.join([*TOP_KEYS, *SCHEMA])}")
    _check_choices(out)
    check_keys(out)
    return out


def _check_choices(c: dict) -> None:
    from .model import materials, solid
    from .geometry import shapes

    shape = c["particle"]["shape"]
    known = [*shapes.names(), "polygon"]
    if shape.lower() not in [s.lower() for s in known]:
        raise CaseError(f"particle.shape = {shape!r}: allowed values are {', '.join(known)}")
    if shape == "polygon" and not (c["particle"]["vertices_mm"] or c["particle"]["vertices_file"]):
        raise CaseError("particle.shape = 'polygon' needs particle.vertices_mm or particle.vertices_file")
    if c["particle"]["density"] == 0.0 and c["particle"]["material"] not in materials.particle_names():
        raise CaseError(f"particle.material = {c['particle']['material']!r}: allowed values are "
                        f"{', '.join(materials.particle_names())} (or give particle.density)")
    if c["target"]["material"] not in materials.target_names():
        raise CaseError(f"target.material = {c['target']['material']!r}: allowed values are "
                        f"{', '.join(materials.target_names())}")
    # the laws' names are the core's (solid.STRENGTH, ...: fortran/solid/sph_solid_params.f90, sph_contact.f90)
    for key, allowed in (("target.strength", tuple(solid.STRENGTH)), ("target.damage", tuple(solid.DAMAGE)),
                         ("numerics.kernel", tuple(solid.KERNEL)),
                         ("numerics.viscosity_switch", tuple(solid.VISC_SWITCH)),
                         ("numerics.flow_stress_rate", tuple(solid.FLOW_RATE)),
                         ("contact.model", tuple(solid.CONTACT)), ("contact.range", ("h", "spacing"))):
        t, k = key.split(".")
        if c[t][k] not in allowed:
            raise CaseError(f"{key} = {c[t][k]!r}: allowed values are {', '.join(allowed)}")
    _check_grading(c["target"])
    if c["contact"]["range"] == "h" and c["contact"]["range_spacings"] != SCHEMA["contact"]["range_spacings"][1]:
        raise CaseError(f"contact.range_spacings = {c['contact']['range_spacings']!r} applies to "
                        "contact.range = 'spacing' only")


def _check_grading(t: dict) -> None:
    """The graded lattice's keys: allowed values, and none set for a uniform target."""
    if t["grading"] not in ("uniform", "graded"):
        raise CaseError(f"target.grading = {t['grading']!r}: allowed values are uniform, graded")
    keys = ("fine_from_mm", "fine_to_mm", "fine_depth_mm", "levels", "band_layers")
    if t["grading"] == "uniform":
        for k in keys:
            if t[k] != SCHEMA["target"][k][1]:
                raise CaseError(f"target.{k} = {t[k]!r} applies to a graded target only: "
                                "set target.grading = 'graded' or leave it out")
    elif t["fine_from_mm"] > t["fine_to_mm"] or (t["fine_from_mm"] == t["fine_to_mm"] != 0.0):
        raise CaseError(f"target.fine_from_mm = {t['fine_from_mm']!r}, target.fine_to_mm = {t['fine_to_mm']!r}: "
                        "the fine zone needs from < to (or both 0: derived from the impact)")


#: key -> (the option it depends on, the values of that option that use it). A key given a
#: value other than its default while the option has another value is an error.
USED_WHEN = {
    "particle.side_mm": ("particle.shape", ("square", "rhombus", "triangle")),
    "particle.acute_angle_deg": ("particle.shape", ("rhombus",)),
    "particle.n_sides": ("particle.shape", ("regular_polygon",)),
    "particle.circumradius_mm": ("particle.shape", ("regular_polygon",)),
    "particle.size_mm": ("particle.shape", ("particle_A", "particle_B", "particle_C")),
    "particle.vertices_mm": ("particle.shape", ("polygon",)),
    "particle.vertices_file": ("particle.shape", ("polygon",)),
    "numerics.art_stress_eps": ("numerics.art_stress", (True,)),
    "target.damage_spacing_mm": ("target.damage", ("johnson-cook",)),
    "target.damage_length_mm": ("target.damage", ("johnson-cook",)),
    "numerics.xsph_eps": ("numerics.xsph", (True,)),
    "numerics.flow_stress_rate": ("target.strength", ("johnson-cook",)),
}


def _get(c: dict, dotted: str):
    t, k = dotted.split(".", 1)
    return c[t][k]


def check_keys(c: dict) -> None:
    """A key set to a non-default value that the chosen options ignore is an error."""
    for key, (option, values) in USED_WHEN.items():
        t, k = key.split(".", 1)
        if t not in SCHEMA or k not in SCHEMA[t]:
            continue
        value, default = _get(c, key), SCHEMA[t][k][1]
        chosen = _get(c, option)
        if value != default and value not in (None, "") and chosen not in values:
            shown = ", ".join(str(v).lower() if isinstance(v, bool) else str(v) for v in values)
            raise CaseError(f"{key} = {value!r} is ignored with {option} = {_show(chosen)} (it is used with "
                            f"{option} = {shown}); remove it or choose that {option.split('.')[1]}")
    p = c["particle"]
    if p["vertices_mm"] and p["vertices_file"]:
        raise CaseError("particle.vertices_mm and particle.vertices_file are both given: give one of them")


def _show(v):
    return str(v).lower() if isinstance(v, bool) else repr(v)


def load(path_or_name) -> dict:
    """A resolved case from a TOML file, or a built-in case name (cases/NAME.toml)."""
    p = Path(path_or_name)
    if not p.suffix and not p.exists():
        from importlib import resources

        res = resources.files("erosion").joinpath(f"cases/{p.name}.toml")
        if not res.is_file():
            raise CaseError(f"unknown case {str(path_or_name)!r}; built-in impact cases: {', '.join(builtin())} "
                            "(or a .toml case file)")
        with res.open("rb") as fh:
            data = tomllib.load(fh)
        base = None
    else:
        from .io.readers import read_text

        text = read_text(p, "case file")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CaseError(f"{p}: not valid TOML: {exc}") from None
        base = p.parent
    c = resolve(data)
    vf = c["particle"]["vertices_file"]
    if vf and base is not None and not Path(vf).is_absolute():
        c["particle"]["vertices_file"] = str((base / vf).resolve())
    return c


def builtin() -> list:
    """Names of the built-in impact cases (cases/NAME.toml)."""
    from importlib import resources

    return sorted(p.name[:-5] for p in resources.files("erosion").joinpath("cases").iterdir()
                  if p.name.endswith(".toml"))


def apply_set(c: dict, key: str, value) -> dict:
    """--set table.key=value on a resolved case (validated again)."""
    return apply_sets(c, {key: value})


def apply_sets(c: dict, sets: dict) -> dict:
    """Several --set table.key=value at once, validated together (their order does not matter)."""
    d = json.loads(json.dumps(c))
    for key, value in sets.items():
        if "." not in key:
            if key in TOP_KEYS:
                d[key] = value if TOP_KEYS[key][0] is not str or isinstance(value, str) else _as_text(value)
                continue
            raise CaseError(f"--set {key}: use TABLE.KEY, e.g. impact.speed=100 (tables: {', '.join(SCHEMA)})")
        t, k = key.split(".", 1)
        if t not in SCHEMA or k not in SCHEMA[t]:
            allowed = ", ".join(f"{tt}.{kk}" for tt in SCHEMA for kk in SCHEMA[tt])
            raise CaseError(f"unknown key {key!r}; allowed keys: {allowed}")
        spec = SCHEMA[t][k]
        if spec[0] is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if spec[0] is str and not isinstance(value, str):
            value = _as_text(value)
        d[t][k] = value
    return resolve(d)


def flatten_overrides(overrides: dict) -> dict:
    """Keyword overrides as TABLE.KEY -> value.

    Accepted spellings: ``target={"spacing_mm": 0.1}`` (a table and its keys),
    ``target__spacing_mm=0.1`` (a double underscore for the dot) and
    ``**{"target.spacing_mm": 0.1}``. Top-level keys (``name``) stay as they are."""
    from collections.abc import Mapping

    out = {}
    for k, v in overrides.items():
        if isinstance(v, Mapping):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k.replace("__", ".", 1)] = v
    return out


def load_case(path_or_name="default", **overrides) -> dict:
    """The resolved impact case (every default filled in and checked) of a built-in
    case name (``erosion.run --list``), a TOML case file or a case dict, with overrides
    applied as ``--set`` does (``erosion.load_case``, docs/api.md). Raises CaseError
    naming any bad key or value."""
    from collections.abc import Mapping

    if isinstance(path_or_name, Mapping):
        c = resolve(json.loads(json.dumps(dict(path_or_name))))
    else:
        c = load(path_or_name)
    for k, v in flatten_overrides(overrides).items():
        c = apply_set(c, k, v)
    return c


def _as_text(value) -> str:
    """A --set value parsed as a number or a boolean, given back to a string key as typed."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def reference(markdown: bool = True) -> str:
    """The case-file reference: every key with its type, default and meaning."""
    lines = []
    for t, keys in SCHEMA.items():
        lines.append(f"### [{t}]\n\n| key | type | default | allowed | meaning |\n|---|---|---|---|---|")
        for k, (typ, dflt, check, hlp) in keys.items():
            tn = typ if isinstance(typ, str) else typ.__name__
            hlp = hlp.replace("|", "/")
            lines.append(f"| `{k}` | {tn} | `{dflt!r}` | {check[0] if check else ''} | {hlp} |")
        lines.append("")
    return "\n".join(lines)


def page() -> str:
    """docs/case-file.md (``python -m erosion.case > docs/case-file.md``)."""
    return ("# Impact case files: every key\n\n"
            "Generated by `python -m erosion.case > docs/case-file.md` from `erosion.case.SCHEMA`;\n"
            "`tests/unit/test_case.py` checks that this page matches the code.\n\n"
            "Units are SI unless the key says otherwise (`_mm`, `_deg`). Unknown keys and\n"
            "tables are errors. Top-level keys: `name` (string), `description` (string).\n\n"
            + reference())


if __name__ == "__main__":
    print(page(), end="")
