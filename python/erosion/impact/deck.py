"""The erosion-sph deck of an impact case (write_deck: the target, the body and the namelists
that ``erosion-sph DIR/deck.nml`` runs), and what --post checks and reads back with it: the
frame columns (POST_FIELDS), the case record and its digest."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import __version__
from ..io import files as io
from ..model import solid
from ..case import CaseError
from .prepare import setup


def _nml(v) -> str:
    if isinstance(v, bool):
        return ".true." if v else ".false."
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return "'" + str(v) + "'"


def write_deck(case: dict, deck_dir) -> Path:
    """A deck that ``erosion-sph DIR/deck.nml`` runs to the same result as this case.

    The run goes to numerics.t_end (or numerics.max_steps): the free-flight
    stop of the Python driver is not in the program.
    """
    if case["numerics"]["skip_flight"]:
        raise CaseError("--deck: numerics.skip_flight = true is not supported by erosion-sph decks (the program "
                        "starts at t = 0); set it false (the same run, with the flight stepped)")
    if case["numerics"]["skip_return_flight"]:
        raise CaseError("--deck: numerics.skip_return_flight = true is not supported by erosion-sph decks (the "
                        "program steps every flight); set it false")
    s = setup(case)
    d = Path(deck_dir)
    d.mkdir(parents=True, exist_ok=True)
    st, b = s.state, s.body
    lines = [f"{st.n:d}"]
    for i in range(st.n):
        vals = (st.x[0, i], st.x[1, i], st.v[0, i], st.v[1, i], st.mass[i], st.rho[i], st.e[i], st.h[i])
        lines.append(f"{i + 1} {int(st.itype[i])} " + " ".join(repr(float(a)) for a in vals))
    io.write_text(d / "target.dat", "\n".join(lines) + "\n")
    if np.any(st.gcor):  # a graded target's pair correction (erosion.model.consistency)
        io.write_text(d / "gcor.dat", "\n".join(f"{i + 1} {float(st.gcor[0, i])!r} {float(st.gcor[1, i])!r}"
                                                for i in range(st.n)) + "\n")
    else:
        (d / "gcor.dat").unlink(missing_ok=True)  # none: not one left from an earlier deck
    lines = [f"{b.points.shape[1]:d}"]
    for k in range(b.points.shape[1]):
        lines.append(" ".join(repr(float(a)) for a in (*b.points[:, k], *b.normals[:, k])) + f" {int(b.corners[k])}")
    io.write_text(d / "body.dat", "\n".join(lines) + "\n")
    nu = case["numerics"]
    run = {"mode": "solid", "t_end": nu["t_end"], "max_steps": nu["max_steps"], "n_frames": case["output"]["frames"],
           "chunk": 50}
    if s.cfg.damage:
        raise CaseError("--deck: target.damage = 'johnson-cook' is not supported by erosion-sph decks yet "
                        "(run the case with python -m erosion.run)")
    cfg = {k: v for k, v in s.cfg.as_dict().items()
           if k not in ("dim", "damage", "damage_href", "damage_length") and k not in solid.DAMAGE_KEYS}
    body = {"bmode": int(b.mode), "hb": b.h, "mass_b": b.mass, "inertia": b.inertia, "chi": b.chi, "mu": b.mu,
            "model": int(b.model),
            **{k: b.state[getattr(solid.BODY, k)] for k in ("xc", "yc", "vx", "vy", "theta", "omega")}}
    if b.range != 1.0:
        body["crange"] = b.range
    out = [f"! erosion-sph deck for impact case {case['name']} (erosion {__version__}) case-sha256 {_case_digest(case)}",
           "&run"]
    out += [f"  {k} = {_nml(v)}" for k, v in run.items()]
    out.append("  box = " + ", ".join(repr(float(a)) for a in s.box))
    out += ["/", "&solid"] + [f"  {k} = {_nml(v)}" for k, v in cfg.items()] + ["/", "&body"]
    out += [f"  {k} = {_nml(v)}" for k, v in body.items()] + ["/"]
    io.write_text(d / "deck.nml", "\n".join(out) + "\n")
    io.write_json(d / "case.json", case)
    return d / "deck.nml"


def _case_digest(case: dict) -> str:
    import hashlib

    return hashlib.sha256(json.dumps(io._jsonable(case), sort_keys=True).encode()).hexdigest()


#: erosion-sph's per-node frame columns (the core's FRAME_NAMES) -> (state array, its row or None);
#: tests/unit/test_records.py checks that every column has an entry and every entry a column
POST_FIELDS = {"x": ("x", 0), "y": ("x", 1), "vx": ("v", 0), "vy": ("v", 1), "rho": ("rho", None), "p": ("p", None),
               "e": ("e", None), "tau_xx": ("tau", 0), "tau_yy": ("tau", 1), "tau_xy": ("tau", 2),
               "tau_zz": ("tau", 3), "eps_p": ("eps_p", None), "eps_rate": ("eps_rate", None),
               "temp": ("temp", None)}


def case_from_json(path) -> dict:
    from ..case import resolve
    from ..io.readers import read_json

    data = read_json(path, "case record")
    try:
        return resolve(data)
    except CaseError as exc:
        raise CaseError(f"case record {str(path)!r}: {exc}") from None
