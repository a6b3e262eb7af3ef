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
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib


from .errors import CaseError  # noqa: F401  (erosion.case.CaseError: the name to catch)

_MM = 1.0e-3
_BIG = sys.float_info.max  # the core's unbounded end (huge(1.0_rk))
_CORE = object()  # SolidKey: the default is the core's


class SolidKey(tuple):
    """The SCHEMA entry of a case key that sets one parameter of the core's solid table
    (fortran/solid/sph_solid_params.f90, read back as ``model.solid.PARAM``).

    It is ``(type, default, check, help)`` like every entry, with the type, the rule
    and a switch's value names taken from the core's table and the default the core's
    (a switch's: the name of its value). Written here is only what the core does not
    know: the help, a default of the case's own (``default``), the conversion of the
    case's value to the core's units (``to_core(value, case)``, a positive multiple such
    as mm -> m, so the core's rule reads the same in the case's units) and the option it
    applies with (``used_when``, an entry of USED_WHEN). ``solid_params`` maps a resolved
    case to the core's parameters through these entries; tests/unit/test_solid_keys.py
    checks each one against the core's table, field by field."""

    def __new__(cls, field: str, help: str, default=_CORE, to_core=None, used_when=None):
        from .model import solid as _solid

        if field not in _solid.PARAM:
            raise KeyError(f"case.SCHEMA: {field!r} is not a parameter of the core's solid table "
                           f"(fortran/solid/sph_solid_params.f90; it has {', '.join(_solid.PARAM)})")
        p = _solid.PARAM[field]
        if to_core is not None and (default is _CORE or p.lo not in (0.0, -_BIG) or p.hi != _BIG):
            raise ValueError(f"case.SCHEMA: the key of {field!r} converts its value: it needs a default in the "
                             "case's units, and the core's rule bounds 0 or none (a multiple keeps them)")
        if default is _CORE:
            default = p.choices[int(p.default) - int(p.lo)] if p.choices else p.default
        if p.choices:
            typ, check = str, None  # the names: _check_choices, with the other fixed sets (CHOICES)
        elif p.kind is bool:
            typ, check = bool, None
        else:
            typ, check = p.kind, (p.words, _rule(p))
        self = super().__new__(cls, (typ, default, check, help))
        self.field, self.param, self.to_core, self.used_when = field, p, to_core, used_when
        return self

    def core_value(self, value, c: dict):
        """The core's value of this key's value in the resolved case c."""
        if self.param.choices:
            return self.param.codes()[value]
        return self.to_core(value, c) if self.to_core is not None else value


def _rule(p):
    """The core's rule of a number parameter as a check of the case's value."""
    lo, hi = p.lo, p.hi
    above = (lambda v: v > lo) if p.rule[0] == "(" else (lambda v: v >= lo)
    below = (lambda v: v < hi) if p.rule[1] == ")" else (lambda v: v <= hi)
    return lambda v: above(v) and below(v)


def _mm(value, c):
    return value * _MM


# key: (type, default, check, help). type is float, int, bool, str, or "vertices";
# a SolidKey sets a parameter of the core's solid table.
_POS = ("> 0", lambda v: v > 0)
_NONNEG = (">= 0", lambda v: v >= 0)
_JC_DAMAGE = ("target.damage", ("johnson-cook",))
TOP_KEYS = {"name": (str, "case", None, "case name"), "description": (str, "", None, "free text")}

#: the core's solid parameters that a case sets without a key of their own: parameter ->
#: (the key it follows, how, its value in the resolved case c)
SOLID_DERIVED = {"as_dp": ("target.spacing_mm", "the node spacing, in m", lambda c: c["target"]["spacing_mm"] * _MM)}


#: the tables that read the core's solid table, built at their first use (not at import: the
#: core's table is read through the compiled extension, which loads libgomp, and the thread
#: tuning must come first: erosion.core.ompenv): SCHEMA, key: (type, default, check, help) by
#: table, SOLID_KEYS, CHOICES, USED_WHEN. ``erosion.case.SCHEMA`` and the others read as module
#: attributes build them; this module's own functions call _tables() first.
_LAZY = ("SCHEMA", "SOLID_KEYS", "CHOICES", "USED_WHEN")


def _tables() -> None:
    global SCHEMA, SOLID_KEYS, CHOICES, USED_WHEN
    if "USED_WHEN" in globals():
        return
    from .model import solid as _solid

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
            "strength": SolidKey("strength", "strength law of the target"),
            "grading": (str, "uniform", None, "uniform (spacing d everywhere) or graded (d only in a surface zone, "
                        "coarser in 2:1 steps with depth and to the sides; docs/model.md)"),
            "fine_from_mm": (float, 0.0, None, "graded: x where the fine zone starts [mm]; from = to = 0: derived "
                             "from the impact"),
            "fine_to_mm": (float, 0.0, None, "graded: x where the fine zone ends [mm]"),
            "fine_depth_mm": (float, 0.0, _NONNEG, "graded: depth of the fine zone [mm]; 0 = derived from the impact"),
            "levels": (int, 0, _NONNEG, "graded: number of spacings d, 2d, 4d, ...; 0 = the most with the "
                       "coarsest <= min(L, H)/6 (at most 6)"),
            "band_layers": (int, 6, (">= 2", lambda v: v >= 2), "graded: each level's band is more than this many "
                            "of its own spacings thick"),
            "damage": SolidKey("damage", "failure model (johnson-cook: Johnson-Cook 1985 failure; docs/model.md)"),
            "damage_spacing_mm": SolidKey("damage_href", "johnson-cook: the spacing at which eps_f holds as fitted; "
                                          "> 0 scales eps_f by it over each node's spacing (a fracture energy per band "
                                          "width, docs/damage.md); 0 = eps_f as fitted at every spacing", default=0.0,
                                          to_core=lambda v, c: v * _MM * c["target"]["h_factor"], used_when=_JC_DAMAGE),
            "damage_length_mm": SolidKey("damage_length", "johnson-cook: the material length l of the nonlocal damage "
                                         "[mm]; > 0: the damage grows with the plastic strain averaged over l (implicit "
                                         "gradient, docs/model.md); 0 = local damage", default=0.0, to_core=_mm,
                                         used_when=_JC_DAMAGE),
        },
        "numerics": {
            "kernel": SolidKey("skf", "smoothing kernel: cubic spline, Gaussian or quintic spline (docs/model.md)"),
            "cfl": SolidKey("cfl", "Courant number"),
            "alpha": SolidKey("alpha", "Monaghan viscosity alpha"),
            "beta": SolidKey("beta", "Monaghan viscosity beta"),
            "etq": SolidKey("etq", "viscosity singularity parameter eta"),
            "viscosity_switch": SolidKey("visc_switch", "balsara: the viscosity of a pair times the mean of "
                                         "|div v|/(|div v| + |curl v| + 1e-4 c/h) of its nodes, on in compression, off "
                                         "in shear (Balsara 1995, docs/model.md); none: the viscosity everywhere"),
            "flow_stress_rate": SolidKey("flow_rate", "the strain rate of the Johnson-Cook flow stress: implicit (the "
                                         "rate of the step's own plastic increment, solved with it) or previous (the "
                                         "node's plastic rate of the previous step, the default before version 0.2; "
                                         "the rate factor then alternates between steps, docs/model.md)",
                                         default="implicit", used_when=("target.strength", ("johnson-cook",))),
            "art_stress": SolidKey("art_stress", "Gray-Monaghan-Swift artificial stress"),
            "art_stress_eps": SolidKey("as_eps", "artificial stress epsilon", used_when=("numerics.art_stress", (True,))),
            "xsph": SolidKey("xsph", "XSPH: nodes move with the smoothed velocity"),
            "xsph_eps": SolidKey("xsph_eps", "XSPH epsilon", used_when=("numerics.xsph", (True,))),
            "form": SolidKey("form", "momentum form: 1 paper Eq. 1, 2 sigma/rho^2"),
            "t_end": (float, 1.0e-3, _POS, "end time [s] (the run stops earlier when the particle has left)"),
            "max_steps": (int, 0, _NONNEG, "step limit (0 = none)"),
            "quiet_time": (float, 2.0e-5, _POS, "no contact for this long (and moving away) ends the run [s]"),
            "skip_flight": (bool, False, None, "start the SPH steps when the particle is one node spacing "
                            "above the contact range: its free flight down from impact.gap_mm is done exactly "
                            "(the target at rest does not change); the same run, fewer steps (docs/model.md)"),
            "skip_return_flight": (bool, False, None, "after a contact, when the particle's free flight will "
                                   "bring it back within reach of the target, fly it there exactly (the target, "
                                   "quiet for quiet_time, waits) instead of stepping the target meanwhile "
                                   "(docs/model.md)"),
        },
        "contact": {
            "chi": (float, 0.0, ("in [0, 1)", lambda v: 0 <= v < 1), "residual penetration chi (paper Eq. 9)"),
            "friction": (float, 0.0, _NONNEG, "Coulomb friction coefficient mu"),
            "model": (str, "radial", None, "penetration: radial (Eqs. 8-9 with n along the node-point line; "
                      "conserves energy) or paper (Eq. 8 as printed, force along n_k; creates energy)"),
            "range": (str, "h", None, "contact distance: h (h_ik = (h_i + h_k)/2, the paper's) or spacing "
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

    #: "table.key" -> its SolidKey: the case keys that set a parameter of the core's solid table
    SOLID_KEYS = {f"{t}.{k}": spec for t, keys in SCHEMA.items() for k, spec in keys.items()
                  if isinstance(spec, SolidKey)}

    #: "table.key" -> its allowed values, for the keys with a fixed set of names (the solid's
    #: switches: the core's names; the contact laws: the core's, fortran/contact/sph_contact.f90)
    CHOICES = {**{key: spec.param.choices for key, spec in SOLID_KEYS.items() if spec.param.choices},
               "contact.model": tuple(_solid.CONTACT), "contact.range": ("h", "spacing"),
               "target.grading": ("uniform", "graded")}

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
        **{key: spec.used_when for key, spec in SOLID_KEYS.items() if spec.used_when},
    }


def __getattr__(name: str):
    if name in _LAZY:
        _tables()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def solid_params(c: dict) -> dict:
    """The core's solid parameters that the resolved case c sets, by the core's names, in the
    core's units (a switch: its number): the keys of SOLID_KEYS and SOLID_DERIVED. The rest are
    the target material's (``SolidConfig.from_material``) or the core's defaults."""
    _tables()
    out = {spec.field: spec.core_value(_get(c, key), c) for key, spec in SOLID_KEYS.items()}
    out.update({name: value(c) for name, (_, _, value) in SOLID_DERIVED.items()})
    return out


def defaults() -> dict:
    _tables()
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
    _tables()
    from .model import materials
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
    for key, allowed in CHOICES.items():  # the laws' names are the core's
        if _get(c, key) not in allowed:
            raise CaseError(f"{key} = {_get(c, key)!r}: allowed values are {', '.join(allowed)}")
    _check_grading(c["target"])
    if c["contact"]["range"] == "h" and c["contact"]["range_spacings"] != SCHEMA["contact"]["range_spacings"][1]:
        raise CaseError(f"contact.range_spacings = {c['contact']['range_spacings']!r} applies to "
                        "contact.range = 'spacing' only")


def _check_grading(t: dict) -> None:
    """The graded lattice's keys: none set for a uniform target."""
    _tables()
    keys = ("fine_from_mm", "fine_to_mm", "fine_depth_mm", "levels", "band_layers")
    if t["grading"] == "uniform":
        for k in keys:
            if t[k] != SCHEMA["target"][k][1]:
                raise CaseError(f"target.{k} = {t[k]!r} applies to a graded target only: "
                                "set target.grading = 'graded' or leave it out")
    elif t["fine_from_mm"] > t["fine_to_mm"] or (t["fine_from_mm"] == t["fine_to_mm"] != 0.0):
        raise CaseError(f"target.fine_from_mm = {t['fine_from_mm']!r}, target.fine_to_mm = {t['fine_to_mm']!r}: "
                        "the fine zone needs from < to (or both 0: derived from the impact)")


def _get(c: dict, dotted: str):
    t, k = dotted.split(".", 1)
    return c[t][k]


def check_keys(c: dict) -> None:
    """A key set to a non-default value that the chosen options ignore is an error."""
    _tables()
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
    _tables()
    return apply_sets(c, {key: value})


def apply_sets(c: dict, sets: dict) -> dict:
    """Several --set table.key=value at once, validated together (their order does not matter)."""
    _tables()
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
    _tables()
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


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def reference(markdown: bool = True) -> str:
    """The case-file reference: every key with its type, default, allowed values and meaning
    (a key that sets a parameter of the core's solid table names it)."""
    _tables()
    lines = []
    for t, keys in SCHEMA.items():
        core = any(isinstance(spec, SolidKey) for spec in keys.values())  # a column for the core's names
        head = ["key", "type", "default", "allowed", *(["core"] if core else []), "meaning"]
        lines += [f"### [{t}]", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for k, (typ, dflt, check, hlp) in keys.items():
            tn = typ if isinstance(typ, str) else typ.__name__
            allowed = ", ".join(CHOICES[f"{t}.{k}"]) if f"{t}.{k}" in CHOICES else check[0] if check else ""
            cells = [f"`{k}`", tn, f"`{dflt!r}`", _cell(allowed)]
            if core:
                cells.append(f"`{keys[k].field}`" if isinstance(keys[k], SolidKey) else "")
            lines.append("| " + " | ".join([*cells, _cell(hlp)]) + " |")
        lines.append("")
    return "\n".join(lines) + "\n"


def solid_reference() -> str:
    """Every parameter of the core's solid table (the &solid keys of an erosion-sph deck): its
    kind, default and rule, and what sets it in a run of a case."""
    _tables()
    from .model import solid as _solid
    by_field = {spec.field: f"`{key}`" for key, spec in SOLID_KEYS.items()}
    by_field.update({name: f"`{key}` ({how})" for name, (key, how, _) in SOLID_DERIVED.items()})
    lines = ["| parameter | kind | default | allowed | set by |", "|---|---|---|---|---|"]
    for p in _solid.PARAMS:
        if p.name in by_field:
            source = by_field[p.name]
        elif p.name in (*_solid.MATERIAL_KEYS, "eos", "beta_tq"):
            source = "the target material (`target.material`)"
        else:
            source = "the core's default"
        default = (f"`{int(p.default)}` ({p.choices[int(p.default) - int(p.lo)]})" if p.choices
                   else f"`{p.default!r}`")
        lines.append(f"| `{p.name}` | {'switch' if p.choices else p.kind.__name__} | {default} | "
                     f"{_cell(p.words)} | {source} |")
    return "\n".join(lines) + "\n"


def page() -> str:
    """docs/case-file.md (``python -m erosion.case > docs/case-file.md``)."""
    return ("# Impact case files: every key\n\n"
            "Generated by `python -m erosion.case > docs/case-file.md` from `erosion.case.SCHEMA`\n"
            "and the core's solid table (`fortran/solid/sph_solid_params.f90`);\n"
            "`tests/unit/test_case.py` checks that this page matches the code.\n\n"
            "Units are SI unless the key says otherwise (`_mm`, `_deg`). Unknown keys and\n"
            "tables are errors. Top-level keys: `name` (string), `description` (string).\n"
            "A key that sets a parameter of the core's solid table names it (column `core`):\n"
            "its type, allowed values and default are the core's, unless the case's default\n"
            "differs (`numerics.flow_stress_rate`; the core's own defaults are listed last).\n\n"
            + reference()
            + "## The core's solid parameters\n\n"
            "Every parameter of the core's solid table, in its order: the `&solid` keys of an\n"
            "`erosion-sph` deck ([deck.md](deck.md#impact-decks-mode--solid)) and the fields of\n"
            "`erosion.model.solid.SolidConfig`, with the case key or the material that sets it in\n"
            "a run of a case (a switch is given to the core as the number of its value).\n\n"
            + solid_reference())


if __name__ == "__main__":
    print(page(), end="")
