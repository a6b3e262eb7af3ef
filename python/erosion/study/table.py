"""The study's tables: a row per run (:func:`row`), OUT/sweep.csv and OUT/sweep.h5
(:func:`write_table`), and with realisations OUT/ensemble.csv (:func:`write_ensemble`)."""

from __future__ import annotations

import csv
import io as _io
from pathlib import Path

import numpy as np

from ..io import files as io
from ..io.studytable import COLUMNS
from .expand import ALIASES, StudyCase

#: the label suffix of a case's rigid-plastic row and folder
RP_SUFFIX = "_rp"


def row(sc: StudyCase, s: dict, model: str = "sph") -> dict:
    c = sc.case
    r = {"case_id": sc.case_id, "realisation": sc.realisation,
         "label": sc.label if model == "sph" else sc.label + RP_SUFFIX,
         "status": s.get("status", "failed"), "model": model,
         "particle": c["particle"]["shape"], "material": c["particle"]["material"],
         "orientation_deg": c["impact"]["orientation_deg"], "angle_deg": c["impact"]["angle_deg"],
         "speed": c["impact"]["speed"], "spacing_mm": c["target"]["spacing_mm"], "error": s.get("error", "")}
    if r["status"] == "done":
        from .ensemble import erosion_ratios

        s = {**s, **erosion_ratios(s, c)}
    for name, _, _ in COLUMNS:
        if name not in r:
            r[name] = s.get(name, float("nan") if name != "mechanism" else "")
    for k in sc.values:
        if k not in ("particle", *ALIASES.values()) and k.replace(".", "_") not in r:
            r[k.replace(".", "_")] = sc.values[k]
    for k, v in (sc.nominal or {}).items():  # a realisation: its values before the perturbation
        r["nominal_" + k] = v
    return r


def at_nominal(row: dict) -> dict:
    """The row of a realisation with its case's orientation, angle and speed before the
    perturbation (a row without them is returned as it is)."""
    out = dict(row)
    for k in ("orientation_deg", "angle_deg", "speed"):
        v = row.get("nominal_" + k)
        if v not in (None, ""):
            out[k] = v
    return out


def write_table(out: Path, rows: list, name: str = "sweep") -> None:
    """OUT/NAME.csv and OUT/NAME.h5: a row per run."""
    cols = [c for c, _, _ in COLUMNS] + sorted({k for r in rows for k in r} - {c for c, _, _ in COLUMNS})
    rows = sorted(rows, key=_order)
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c, "")) for c in cols])
    io.write_text(out / f"{name}.csv", buf.getvalue())
    import h5py

    units = {c: u for c, u, _ in COLUMNS}
    about = {c: a for c, _, a in COLUMNS}
    with io.atomic_path(out / f"{name}.h5") as tmp:
        with h5py.File(tmp, "w") as f:
            g = f.create_group("table")
            g.attrs["rows"] = len(rows)
            for c in cols:
                vals = [r.get(c, "") for r in rows]
                if all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                       for v in vals):
                    data = np.array(vals, dtype=float if any(isinstance(v, float) for v in vals) else np.int64)
                else:
                    data = np.array([str(v) for v in vals], dtype=h5py.string_dtype())
                ds = g.create_dataset(c, data=data)
                ds.attrs["unit"] = units.get(c, "")
                ds.attrs["about"] = about.get(c, "swept value")


def _order(r: dict) -> tuple:
    return (r["case_id"], r.get("realisation", 0), r.get("model", "sph") != "sph")


def _fmt(v):
    if isinstance(v, float):
        return "" if v != v else repr(v)
    return v



def write_ensemble(out: Path, rows: list) -> list:
    """OUT/ensemble.csv: a row per case and model with the statistics of its realisations
    (erosion.study.ensemble.summarise: means, standard deviations and 95 % intervals,
    probabilities with Wilson intervals)."""
    from . import ensemble

    groups: dict = {}
    for r in rows:
        groups.setdefault((r["case_id"], r.get("model", "sph")), []).append(r)
    head = ("case_id", "model", "particle", "material", "spacing_mm")
    table = []
    for (cid, model), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] != "sph")):
        first = rs[0]
        rec = {k: first.get(k, "") for k in head}
        rec["label"] = str(first["label"]).rsplit("_r", 1)[0] if model == "sph" else first["label"]
        placed = at_nominal(first)
        for k in ("orientation_deg", "angle_deg", "speed"):
            rec[k] = placed.get(k, "")
        rec.update(ensemble.summarise(rs))
        table.append(rec)
    cols = list(dict.fromkeys(k for t in table for k in t))
    buf = _io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    for t in table:
        w.writerow([_fmt(t.get(c, "")) for c in cols])
    io.write_text(out / "ensemble.csv", buf.getvalue())
    return table

