"""The levels of a refinement study: the spacings, a case per level (and its perturbed
copies or realisations), a graded target's fine zone pinned across the levels, and what is
read from a finished level's folder (:func:`level_record`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .. import case as casemod
from .expand import StudyCase

#: the quantities of convergence.json, in print order: (key, unit label, scale from SI)
QUANTITIES = [
    ("crater_depth", "um", 1e6),
    ("crater_length", "um", 1e6),
    ("crater_area", "um^2", 1e12),
    ("lip_height", "um", 1e6),
    ("rebound_speed", "m/s", 1.0),
    ("rebound_angle_deg", "deg", 1.0),
    ("rebound_omega", "rad/s", 1.0),
    ("energy_loss", "", 1.0),
    ("removed_mass", "mg", 1e6),
    ("numerical_separation_mass", "mg", 1e6),
    ("penetration", "um", 1e6),
]
#: default tolerances on the relative change between the two finest levels
TOLERANCES = {"crater_depth": 0.05, "rebound_speed": 0.05, "energy_loss": 0.05, "rebound_omega": 0.10}
LEVEL_KEYS = ("spacing_mm", "n_particles", "n_steps", "wall_time_s")
SPACING = "target.spacing_mm"


class ConvergeError(ValueError):
    """A bad argument of erosion.converge (exit status 2)."""


def spacings_of(base_spacing: float, levels: int | None, spacings: str | None) -> list:
    """The spacings [mm], coarsest first."""
    if spacings is not None:
        try:
            out = sorted({float(s) for s in spacings.split(",") if s.strip()}, reverse=True)
        except ValueError:
            raise ConvergeError(f"--spacings {spacings!r}: a comma list of spacings in mm") from None
        if len(out) < 2 or not all(math.isfinite(s) and s > 0 for s in out):
            raise ConvergeError(f"--spacings {spacings!r}: at least two different spacings > 0 [mm]")
        return out
    k = 3 if levels is None else levels
    if k < 2:
        raise ConvergeError(f"--levels {k}: at least 2")
    return [round(base_spacing / 2 ** i, 12) for i in range(k)]


def level_cases(base: dict, spacings: list) -> list:
    """One StudyCase per spacing, named by the spacing alone (not by its place in the
    list), so that a level is found again when levels are added."""
    out = []
    for i, sp in enumerate(spacings):
        c = casemod.apply_set(json.loads(json.dumps(base)), SPACING, sp)
        tag = "d" + f"{sp:.6g}".replace(".", "p").replace("-", "m") + "mm"
        c["name"] = f"{base['name']}_{tag}"
        out.append(StudyCase(i, tag, {SPACING: sp}, c))
    return out


#: --perturb: copy k of a level runs with impact.speed times (1 + k PERTURBATION)
PERTURBATION = 1e-12


def perturbed_cases(cases: list, n: int) -> list:
    """n copies of each level with the impact speed changed by k x 1e-12 relative (k = 1..n):
    the spread of their answers is how much the case amplifies round-off at that level
    (docs/convergence.md). Labels: the level's, then _p1, _p2, ..."""
    out = []
    for sc in cases:
        for k in range(1, n + 1):
            c = json.loads(json.dumps(sc.case))
            c = casemod.apply_set(c, "impact.speed", c["impact"]["speed"] * (1.0 + k * PERTURBATION))
            c["name"] = f"{sc.case['name']}_p{k}"
            out.append(StudyCase(len(cases) + len(out), f"{sc.label}_p{k}", dict(sc.values), c))
    return out


def realised_cases(cases: list, n: int, seed: int) -> list:
    """n realisations of each level (erosion.study.ensemble: the orientation, impact point and
    speed perturbed within the case's [ensemble] amplitudes), labelled _r000, _r001, ...
    Every level draws the same uniform numbers for realisation k (one spawn key for the
    study), so realisation k is the same perturbation at every level, in node spacings for
    the impact point."""
    from . import ensemble

    key = ensemble.key_of("converge")
    out = []
    for sc in cases:
        for k in range(n):
            c, nominal = ensemble.realisation(sc.case, seed, key, k)
            out.append(StudyCase(sc.case_id, f"{sc.label}_r{k:03d}", dict(sc.values), c, realisation=k,
                                       nominal=nominal))
    return out


def ensemble_level(recs: list) -> dict:
    """A level from the records of its realisations: each quantity's mean (the level's value, so
    that the order and the extrapolation are those of the means), ``realisations`` (the runs),
    ``ensemble`` (each quantity's mean, sd and 95 % t interval; the probabilities of backward
    rotation, of a chip and of each mechanism with Wilson intervals: erosion.study.ensemble)."""
    from . import ensemble

    names = [k for k, _, _ in QUANTITIES]
    stats = ensemble.summarise(recs, quantities=names)
    lv = {k: recs[0][k] for k in ("spacing_mm", "n_particles")}
    lv["n_steps"] = float(np.mean([r["n_steps"] for r in recs]))
    lv["wall_time_s"] = float(np.mean([r["wall_time_s"] for r in recs]))  # per run
    for k in names:
        lv[k] = stats[f"{k}_mean"]
    lv["ensemble"] = stats
    lv["realisations"] = [{k: r.get(k) for k in names + ["n_steps", "wall_time_s", "mechanism", "folder"]}
                          for r in recs]
    lv["footprints_outside_fine_zone"] = max((r.get("footprints_outside_fine_zone") or 0) for r in recs) or None
    return lv


def spread(base: dict, copies: list) -> dict:
    """For each quantity, (max - min) / |base| over the level's run and its perturbed copies
    (None where a value is missing; inf where the base value is 0 and the others are not)."""
    out = {}
    for k, _, _ in QUANTITIES:
        vals = [r.get(k) for r in [base] + copies]
        if any(v is None or not math.isfinite(float(v)) for v in vals):
            out[k] = None
            continue
        w = max(vals) - min(vals)
        out[k] = 0.0 if w == 0 else (math.inf if base[k] == 0 else w / abs(base[k]))
    return out


FINE_KEYS = ("target.fine_from_mm", "target.fine_to_mm", "target.fine_depth_mm")


def pin_fine_zone(cases: list, base: dict, setup) -> dict | None:
    """Give every level of a graded case the fine zone derived at the case's own spacing.

    A zone derived per level shrinks with the spacing (its margin is 12 fine spacings), so the
    finer levels would refine a smaller region and put coarse cells where the coarser levels had
    fine ones. Pinned, every level refines the same region, and the level at the case's own
    spacing is the case as it runs alone. The zone is that of the case's
    fine nodes (whole cells), written into each level's case (the list is updated in place) as
    target.fine_from_mm, fine_to_mm and fine_depth_mm. Nothing changes for a uniform target or a
    zone the case sets itself. (A level coarser than the case's spacing widens the zone to its
    own whole cells.) Returns the keys set (None: none)."""
    t = base["target"]
    if t["grading"] != "graded" or (t["fine_from_mm"] < t["fine_to_mm"] and t["fine_depth_mm"] > 0):
        return None
    first = setup(base)
    fine = np.asarray(first.spacing) == first.d
    x, y = first.state.x[0][fine], first.state.x[1][fine]
    half = 0.5 * first.d
    zone = {}
    if not t["fine_from_mm"] < t["fine_to_mm"]:
        zone[FINE_KEYS[0]] = round(float(x.min() - half) * 1e3, 9)
        zone[FINE_KEYS[1]] = round(float(x.max() + half) * 1e3, 9)
    if not t["fine_depth_mm"] > 0:
        zone[FINE_KEYS[2]] = round(float(-(y.min() - half)) * 1e3, 9)
    for i, sc in enumerate(cases):
        c = sc.case
        for k, v in zone.items():
            c = casemod.apply_set(c, k, v)
        cases[i] = StudyCase(sc.case_id, sc.label, sc.values, c)  # with its new digest
    return zone


def crater_of_folder(folder, smooth_bins: int, floor: bool = False, pair: bool = True) -> dict:
    """The crater measures of a finished run folder from its last frame, with a profile
    median over 2 smooth_bins + 1 bins (0: the single-bin profile of the nodes' tops); pair:
    crater_measures' depth rule (False: the deepest bin).
    floor: read the exposed floor (analysis.floor_profile: it sees under an overhanging
    lip) instead of the tops. A graded target's per-node spacing comes from the case's
    set-up (the same lattice)."""
    import h5py

    from ..analysis import measures as analysis
    from ..impact import driver as impact

    with h5py.File(Path(folder) / "results.h5", "r") as f:
        c = json.loads(f.attrs["case_json"])
        last = f["frames"][sorted(f["frames"])[-1]]
        x = np.ascontiguousarray(last["x"][:, :2].T)
        itype = last["itype"][:]
        first = f["frames"][sorted(f["frames"])[0]]
        x_initial = np.ascontiguousarray(first["x"][:, :2].T)
    c["output"]["gif"] = bool(c["output"].get("gif"))  # a sweep's run stores None (no figures)
    s = impact.setup(casemod.resolve(c))
    d = s.d
    length = c["target"]["length_mm"] * 1e-3
    body = analysis.main_body(x, itype, s.node_spacing)
    profile = analysis.floor_profile if floor else analysis.crater_profile
    xc, ys = profile(x, body, d, -length / 2, length / 2, spacing=s.spacing, smooth=smooth_bins * d)
    inz = analysis.crater_zone(xc, analysis.fine_zone_x(x_initial, s.spacing, d))  # as the summary's
    return analysis.crater_measures(xc[inz], ys[inz], d, pair=pair)


def penetration(folder) -> float:
    """The particle's deepest outline point over the run below the undeformed surface y = 0
    [m] (positive below; negative: the particle never reached y = 0), from the body history
    of results.h5: the contact's stand-off is this against the crater depth read from the nodes."""
    import h5py

    with h5py.File(Path(folder) / "results.h5", "r") as f:
        b = f["body"]
        v = np.asarray(b["vertices_body_frame"][...], dtype=float)
        xc, yc, th = (np.asarray(b[k][...], dtype=float) for k in ("xc", "yc", "theta"))
    # y of every vertex at every step (the pose of geometry.pose, its y row only)
    y = yc[:, None] + np.sin(th)[:, None] * v[None, :, 0] + np.cos(th)[:, None] * v[None, :, 1]
    return float(-y.min())


def level_record(row: dict, folder) -> dict:
    rec = {k: row.get(k) for k in LEVEL_KEYS}
    for k, _, _ in QUANTITIES:
        rec[k] = row.get(k)
    rec["lip_height"] = max(row.get("lip_front", 0.0), row.get("lip_back", 0.0))
    rec["folder"] = str(folder)
    try:  # the stylus's single-bin measure beside the robust one (docs/convergence.md)
        raw = crater_of_folder(folder, 0, pair=False)
        rec["crater_depth_single_bin"] = raw["crater_depth"]
        rec["lip_height_single_bin"] = raw["lip_height"]
        # the stylus reading with the summary's median window (+-h: 1 bin each side), which does
        # not see under an overhanging lip (the summary's crater_depth is the floor's); summaries
        # since summary_version 2 carry it, older folders are read again
        sty = row.get("crater_depth_stylus")
        rec["crater_depth_stylus"] = (float(sty) if isinstance(sty, (int, float)) and np.isfinite(sty)
                                      else crater_of_folder(folder, 1)["crater_depth"])
    except (OSError, KeyError) as exc:
        rec["crater_depth_single_bin"] = rec["lip_height_single_bin"] = rec["crater_depth_stylus"] = None
        rec["remeasure_error"] = str(exc)
    try:  # a graded level whose contact reached cells coarser than its spacing (docs/study.md)
        summ = json.loads((Path(folder) / "summary.json").read_text())
        rec["footprints_outside_fine_zone"] = summ.get("footprints_outside_fine_zone")
    except (OSError, ValueError):
        rec["footprints_outside_fine_zone"] = None
    try:
        rec["penetration"] = penetration(folder)
    except (OSError, KeyError) as exc:
        rec["penetration"] = None
        rec["penetration_error"] = str(exc)
    return rec
