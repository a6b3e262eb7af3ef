"""Grid convergence of an impact case: ``python -m erosion.converge``.

    python -m erosion.converge study --set particle.shape=particle_B --levels 3 --out runs/conv-B30

runs the case at successive refinements of the surface spacing
``target.spacing_mm`` (``--levels K``: s, s/2, ..., s/2^(K-1), s the case's
spacing; or ``--spacings a,b,c`` in mm), each level an ordinary run folder
under DIR/cases (run by erosion.sweep's machinery: a finished level is kept
and skipped when the command is run again). It writes DIR/convergence.json,
DIR/convergence.png and prints one line per quantity.

The arithmetic (docs/convergence.md) is the Richardson / grid-convergence-index
procedure of Roache (1994, 1998) in the form of Celik et al. (2008): with the
three finest levels f1 (finest), f2, f3 at spacings d1 < d2 < d3, r21 = d2/d1,
r32 = d3/d2, eps21 = f2 - f1, eps32 = f3 - f2:

* monotone convergence when eps21/eps32 > 0 and a positive order p
  solves p ln r21 = ln(eps32/eps21) + ln((r21^p - 1)/(r32^p - 1)) (p = ln(eps32/eps21)/ln r
  for a constant ratio; found by bisection), the extrapolated value is (r21^p f1 - f2)/(r21^p - 1)
  and GCI = 1.25 |(f1 - f2)/f1| / (r21^q - 1) with q = min(p, max_order);
* otherwise (two levels only, oscillating or diverging) no order and no
  extrapolation; GCI = 3 |(f1 - f2)/f1| / (r21^formal - 1) (Roache's two-grid
  form with the assumed formal order).

``change`` is |f1 - f2| / |f1| (signed values: a sign flip of rebound_omega is a
change of more than 100 %); ``converged`` is change < tolerance.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .. import case as casemod
from ..io import files as io
from ..sets import parse_sets as _parse_sets  # the --set KEY=VALUE of python -m erosion.run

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
    ("penetration", "um", 1e6),
]
#: default tolerances on the relative change between the two finest levels
TOLERANCES = {"crater_depth": 0.05, "rebound_speed": 0.05, "energy_loss": 0.05, "rebound_omega": 0.10}
LEVEL_KEYS = ("spacing_mm", "n_particles", "n_steps", "wall_time_s")
SPACING = "target.spacing_mm"


#: an observed order below this is taken for none (equal steps: no convergence, no extrapolation)
MIN_ORDER = 0.05


class ConvergeError(ValueError):
    """A bad argument of erosion.converge (exit status 2)."""


# ---------------------------------------------------------------- arithmetic
def relative_change(f1: float, f2: float) -> float:
    """|f1 - f2| / |f1| (0 when both are 0, inf when only f1 is)."""
    if f1 == f2:
        return 0.0
    if f1 == 0.0:
        return math.inf
    return abs(f1 - f2) / abs(f1)


def observed_order(f, d, tol: float = 1e-12, max_iter: int = 200):
    """Observed order of convergence from three levels.

    f = (f1, f2, f3) finest first, d = (d1, d2, d3) their spacings (increasing).
    Returns p, or None where the three values do not converge monotonically
    (0 < eps21/eps32 < 1 fails, or two values are equal).
    """
    f1, f2, f3 = (float(v) for v in f)
    d1, d2, d3 = (float(v) for v in d)
    if not (0 < d1 < d2 < d3):
        raise ValueError(f"spacings must increase from the finest: {d}")
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 or e32 == 0.0:
        return None
    ratio = e21 / e32
    if ratio <= 0.0:
        return None  # oscillating
    r21, r32 = d2 / d1, d3 / d2
    target = math.log(1.0 / ratio)  # ln(eps32 / eps21) > 0
    if abs(r21 - r32) < 1e-12 * r21:
        p = target / math.log(r21)
        return p if p > MIN_ORDER else None  # p <= 0: diverging; ~0: equal steps, no convergence

    def g(p):  # ln of the model's eps32/eps21 for f = a + C d^p, minus the data's; increases with p
        return p * math.log(r21) + math.log(math.expm1(p * math.log(r32)) / math.expm1(p * math.log(r21))) - target

    lo, hi = MIN_ORDER, 1.0
    if g(lo) >= 0:
        return None  # the data's ratio is below what any positive order gives
    while g(hi) < 0:
        hi *= 2.0
        if hi > 1e3:
            return None
    for _ in range(max_iter):  # bisection
        mid = 0.5 * (lo + hi)
        if g(mid) < 0:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol * hi:
            break
    return 0.5 * (lo + hi)


def richardson(f1: float, f2: float, r21: float, p: float) -> float:
    """Richardson-extrapolated value from the two finest levels, ratio r21 = d2/d1, order p."""
    rp = r21 ** p
    return (rp * f1 - f2) / (rp - 1.0)


def gci(f1: float, f2: float, r21: float, p: float, safety: float) -> float:
    """Roache's grid convergence index of the finest level (a fraction of |f1|)."""
    return safety * relative_change(f1, f2) / (r21 ** p - 1.0)


def analyse(values, spacings, tolerance: float | None = None, formal_order: float = 1.0,
            max_order: float = 2.0) -> dict:
    """Convergence of one quantity: values and spacings coarsest first (>= 2 levels)."""
    v = [float(a) for a in values]
    d = [float(a) for a in spacings]
    if len(v) < 2 or len(v) != len(d):
        raise ValueError("analyse: at least two levels, one spacing per value")
    f1, f2, d1, d2 = v[-1], v[-2], d[-1], d[-2]
    r21 = d2 / d1
    change = relative_change(f1, f2)
    out = {"finest": f1, "change": change, "order": None, "extrapolated": None, "gci": None,
           "gci_safety": None, "tolerance": tolerance,
           "converged": None if tolerance is None else bool(change < tolerance)}
    p = observed_order((f1, f2, v[-3]), (d1, d2, d[-3])) if len(v) >= 3 else None
    if p is not None:
        out["order"] = p
        out["extrapolated"] = richardson(f1, f2, r21, p)
        out["gci"], out["gci_safety"] = gci(f1, f2, r21, min(p, max_order), 1.25), 1.25
    else:
        out["gci"], out["gci_safety"] = gci(f1, f2, r21, formal_order, 3.0), 3.0
    if len(v) >= 4:  # the order from every three consecutive levels (coarsest triple first)
        out["orders"] = [observed_order((v[k + 2], v[k + 1], v[k]), (d[k + 2], d[k + 1], d[k]))
                         for k in range(len(v) - 2)]
    return out


# ---------------------------------------------------------------- the levels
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
    """One sweep.StudyCase per spacing, named by the spacing alone (not by its place in the
    list), so that a level is found again when levels are added."""
    from . import sweep

    out = []
    for i, sp in enumerate(spacings):
        c = casemod.apply_set(json.loads(json.dumps(base)), SPACING, sp)
        tag = "d" + f"{sp:.6g}".replace(".", "p").replace("-", "m") + "mm"
        c["name"] = f"{base['name']}_{tag}"
        out.append(sweep.StudyCase(i, tag, {SPACING: sp}, c))
    return out


#: --perturb: copy k of a level runs with impact.speed times (1 + k PERTURBATION)
PERTURBATION = 1e-12


def perturbed_cases(cases: list, n: int) -> list:
    """n copies of each level with the impact speed changed by k x 1e-12 relative (k = 1..n):
    the spread of their answers is how much the case amplifies round-off at that level
    (docs/convergence.md). Labels: the level's, then _p1, _p2, ..."""
    from . import sweep

    out = []
    for sc in cases:
        for k in range(1, n + 1):
            c = json.loads(json.dumps(sc.case))
            c = casemod.apply_set(c, "impact.speed", c["impact"]["speed"] * (1.0 + k * PERTURBATION))
            c["name"] = f"{sc.case['name']}_p{k}"
            out.append(sweep.StudyCase(len(cases) + len(out), f"{sc.label}_p{k}", dict(sc.values), c))
    return out


def realised_cases(cases: list, n: int, seed: int) -> list:
    """n realisations of each level (erosion.study.ensemble: the orientation, impact point and
    speed perturbed within the case's [ensemble] amplitudes), labelled _r000, _r001, ...
    Every level draws the same uniform numbers for realisation k (one spawn key for the
    study), so realisation k is the same perturbation at every level, in node spacings for
    the impact point."""
    from . import ensemble, sweep

    key = ensemble.key_of("converge")
    out = []
    for sc in cases:
        for k in range(n):
            c, nominal = ensemble.realisation(sc.case, seed, key, k)
            out.append(sweep.StudyCase(sc.case_id, f"{sc.label}_r{k:03d}", dict(sc.values), c, realisation=k,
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
    from . import sweep

    for i, sc in enumerate(cases):
        c = sc.case
        for k, v in zone.items():
            c = casemod.apply_set(c, k, v)
        cases[i] = sweep.StudyCase(sc.case_id, sc.label, sc.values, c)  # with its new digest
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


def report(levels: list, tolerances: dict, formal_order: float = 1.0, max_order: float = 2.0) -> dict:
    """convergence.json's content from the level records (coarsest first). Where the levels
    carry a perturbation spread (--perturb), each quantity also gets ``spread``, the larger of
    the two finest levels' spreads, ``within_spread``: change <= spread (the change
    between the levels is no larger than what round-off alone moves; ``converged`` is
    still change < tolerance), ``mean_change``: the relative change between the two
    finest levels' means over their run and its copies, ``mean_change_error``: its standard
    error (sqrt(s1^2/n1 + s2^2/n2) / |finest mean|, s the levels' sample deviations),
    ``runs_per_level`` and ``mean_converged``: mean_change < tolerance. Where the levels are
    ensembles (--realisations), each level's value is its mean, and each quantity also gets
    ``difference`` (finest mean minus the next, with Welch's 95 % interval), ``means_agree``
    (that interval holds 0), ``ci`` (each level's interval of its mean) and
    ``runs_per_level``."""
    d = [lv["spacing_mm"] for lv in levels]
    quantities = {}
    if len(levels) >= 2:
        for k, _, _ in QUANTITIES:
            vals = [lv[k] for lv in levels]
            if any(v is None or not math.isfinite(float(v)) for v in vals):
                continue
            quantities[k] = analyse(vals, d, tolerances.get(k), formal_order, max_order)
            sp = [lv.get("spread", {}).get(k) for lv in levels[-2:]]
            if all(v is not None for v in sp) and all("spread" in lv for lv in levels[-2:]):
                quantities[k]["spread"] = max(sp)
                quantities[k]["within_spread"] = bool(quantities[k]["change"] <= max(sp))
                # the change between the means of each level's run and its copies, the standard
                # error of that change (from each level's sample deviation; None with one run a
                # level) and the tolerance test applied to it
                runs = [[lv[k]] + [r[k] for r in lv.get("perturbed", [])] for lv in levels[-2:]]
                means = [float(np.mean(r)) for r in runs]
                mc = relative_change(means[1], means[0])
                quantities[k]["mean_change"] = mc
                err = None
                if all(len(r) > 1 for r in runs) and means[1] != 0.0:
                    err = math.sqrt(sum(float(np.var(r, ddof=1)) / len(r) for r in runs)) / abs(means[1])
                quantities[k]["mean_change_error"] = err
                quantities[k]["runs_per_level"] = min(len(r) for r in runs)
                tol_k = tolerances.get(k)
                quantities[k]["mean_converged"] = None if tol_k is None else bool(mc < tol_k)
            if all("realisations" in lv for lv in levels[-2:]):
                # the two finest levels' ensembles: the difference of their means with Welch's
                # interval; means_agree: the interval holds 0
                from .stats import difference_ci

                runs = [[r.get(k) for r in lv["realisations"]] for lv in levels[-2:]]
                runs = [[math.nan if v is None else float(v) for v in r] for r in runs]
                dif = difference_ci(runs[1], runs[0])  # finest minus the one before
                quantities[k]["difference"] = dif
                quantities[k]["means_agree"] = dif["agree"]
                quantities[k]["runs_per_level"] = min(int(np.isfinite(r).sum()) for r in map(np.array, runs))
                quantities[k]["ci"] = [[lv["ensemble"][f"{k}_ci_low"], lv["ensemble"][f"{k}_ci_high"]]
                                       for lv in levels]
    return {"levels": levels, "quantities": quantities,
            "tolerances": tolerances, "formal_order": formal_order, "max_order": max_order}


def zone_warnings(levels: list) -> list:
    """A line per graded level whose particle touched the surface outside the fine zone: its crater is
    read over the zone and what happened beyond it is not resolved at the level's spacing."""
    return [f"warning: at {lv['spacing_mm'] * 1e3:.4g} um the particle touched the surface outside the fine zone "
            f"({lv['footprints_outside_fine_zone']} footprint(s)); widen it (target.fine_from_mm, target.fine_to_mm)"
            for lv in levels if lv.get("footprints_outside_fine_zone")]


def format_line(k: str, q: dict) -> str:
    unit, scale = next((u, s) for kk, u, s in QUANTITIES if kk == k)

    def val(v):
        return "-" if v is None else f"{v * scale:.4g}"

    ch = "inf" if not math.isfinite(q["change"]) else f"{100 * q['change']:.1f} %"
    tol = "" if q["tolerance"] is None else f" (tol {100 * q['tolerance']:.0f} %)"
    order = "-" if q["order"] is None else f"{q['order']:.2f}"
    g = "-" if q["gci"] is None or not math.isfinite(q["gci"]) else f"{100 * q['gci']:.1f} %"
    verdict = "" if q["converged"] is None else ("  converged" if q["converged"] else "  NOT converged")
    if q.get("spread") is not None:
        sp = "inf" if not math.isfinite(q["spread"]) else f"{100 * q['spread']:.1f} %"
        mc = q.get("mean_change")
        me = q.get("mean_change_error")
        me = "" if me is None or not math.isfinite(me) else f" +- {100 * me:.1f} %"
        mc = "" if mc is None else ("; of the means inf" if not math.isfinite(mc) else f"; of the means {100 * mc:.1f} %{me}")
        verdict += f"  (round-off spread {sp}{mc}" + (": change within it)" if q["within_spread"] else ")")
    if q.get("difference") is not None:
        dq = q["difference"]
        if math.isfinite(dq["ci_low"]):
            agree = "means agree" if dq["agree"] else "means DIFFER"
            verdict += (f"  (finest minus next {val(dq['diff'])} [{val(dq['ci_low'])}, {val(dq['ci_high'])}]: "
                        f"{agree}, {q['runs_per_level']} runs a level)")
    return (f"{k:18s} {val(q['finest']):>10s} {unit:6s} change {ch:>8s}{tol:11s} order {order:>5s}  "
            f"extrapolated {val(q['extrapolated']):>10s}  GCI {g:>8s}{verdict}")


def figure(path, rep: dict, title: str = "") -> None:
    from ..plots import impact as plots

    plt = plots.plt
    qs = [k for k, _, _ in QUANTITIES if k in rep["quantities"]]
    ncol = 3
    nrow = max(1, math.ceil(len(qs) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.9 * nrow), squeeze=False)
    d_um = np.array([lv["spacing_mm"] * 1e3 for lv in rep["levels"]])
    for ax in axs.flat[len(qs):]:
        ax.axis("off")
    for ax, k in zip(axs.flat, qs):
        unit, scale = next((u, s) for kk, u, s in QUANTITIES if kk == k)
        q = rep["quantities"][k]
        y = np.array([lv[k] for lv in rep["levels"]], dtype=float) * scale
        ax.plot(d_um, y, "o-", color="C0", lw=1.2, ms=4)
        for dd, lv in zip(d_um, rep["levels"]):  # --perturb: the perturbed copies of the level
            yp = [r[k] for r in lv.get("perturbed", []) if r.get(k) is not None]
            if yp:
                ax.plot([dd] * len(yp), np.array(yp, dtype=float) * scale, "x", color="C0", ms=5, mew=1)
            yr = [r[k] for r in lv.get("realisations", []) if r.get(k) is not None]
            if yr:  # --realisations: each run, and the level mean's 95 % interval
                ax.plot([dd] * len(yr), np.array(yr, dtype=float) * scale, ".", color="0.55", ms=4)
                lo, hi = lv["ensemble"][f"{k}_ci_low"], lv["ensemble"][f"{k}_ci_high"]
                if lo is not None and math.isfinite(lo):
                    ax.errorbar([dd], [lv[k] * scale], yerr=[[(lv[k] - lo) * scale], [(hi - lv[k]) * scale]],
                                color="C0", capsize=3, lw=1.2)
        if k == "crater_depth" and all(lv.get("crater_depth_single_bin") is not None for lv in rep["levels"]):
            yb = np.array([lv["crater_depth_single_bin"] for lv in rep["levels"]]) * scale
            ax.plot(d_um, yb, "s:", color="0.5", lw=1, ms=3, label="stylus, single bin")
            if all(lv.get("crater_depth_stylus") is not None for lv in rep["levels"]):
                yf = np.array([lv["crater_depth_stylus"] for lv in rep["levels"]]) * scale
                ax.plot(d_um, yf, "^--", color="C1", lw=1, ms=3, label="stylus (not under a lip)")
            ax.legend(fontsize=7)
        if q["tolerance"] is not None:
            ax.axhspan(y[-1] * (1 - q["tolerance"]), y[-1] * (1 + q["tolerance"]), color="C2", alpha=0.15, lw=0)
        if q["extrapolated"] is not None:
            ax.axhline(q["extrapolated"] * scale, color="C3", ls="--", lw=0.9)
        ax.set_xscale("log", base=2)
        ax.invert_xaxis()
        ax.set_xticks(d_um)
        ax.set_xticklabels([f"{v:.3g}" for v in d_um], fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel("surface spacing (um)", fontsize=8)
        ax.set_ylabel(f"{k} ({unit})" if unit else k, fontsize=8)
        ch = "inf" if not math.isfinite(q["change"]) else f"{100 * q['change']:.1f}%"
        ax.set_title(f"{k}: change {ch}" + ("" if q["order"] is None else f", p = {q['order']:.2f}"), fontsize=8)
        ax.tick_params(labelsize=8)
    fig.suptitle((title + ": " if title else "") + "each quantity against the surface spacing (finer to the right)\n"
                 "green band: tolerance about the finest, red dashed: Richardson extrapolation"
                 + (", x: speed perturbed by 1e-12" if any("perturbed" in lv for lv in rep["levels"]) else "")
                 + (", dots: realisations, bars: 95 % interval of the mean"
                    if any("realisations" in lv for lv in rep["levels"]) else ""),
                 fontsize=9)
    fig.tight_layout()
    plots._save(fig, path)


# ---------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m erosion.converge",
        description="Run an impact case at successive refinements of target.spacing_mm and report convergence "
                    "(relative change, observed order, Richardson extrapolation, GCI).",
        epilog="Example: python -m erosion.converge study --levels 3 --out runs/conv-study")
    p.add_argument("case", nargs="?", default="default", help="built-in impact case or .toml file (default: default)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key (repeatable)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--levels", type=int, default=None, help="levels s, s/2, ..., s/2^(K-1) of the case's spacing s "
                   "(default 3)")
    g.add_argument("--spacings", default=None, help="the spacings [mm], comma list")
    p.add_argument("--out", default=None, help="folder (default: runs/converge-CASE)")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads per level (default 1)")
    p.add_argument("--jobs", type=int, default=1, help="levels run at the same time (default 1)")
    p.add_argument("--tol", action="append", metavar="QUANTITY=FRACTION",
                   help="tolerance on the relative change between the two finest levels (repeatable; defaults: "
                        + ", ".join(f"{k}={v}" for k, v in TOLERANCES.items()) + "; 'none' removes one)")
    p.add_argument("--formal-order", type=float, default=1.0,
                   help="order assumed where the levels give none (two-level GCI; default 1)")
    p.add_argument("--max-order", type=float, default=2.0,
                   help="cap on the observed order used in the GCI (default 2)")
    p.add_argument("--perturb", type=int, default=0, metavar="N",
                   help="also run each level N times with impact.speed changed by 1e-12, 2e-12, ... (relative) "
                        "and report the spread of each quantity beside its change (default 0)")
    p.add_argument("--realisations", type=int, default=1, metavar="N",
                   help="run each level N times with its orientation, impact point and speed perturbed within "
                        "the case's [ensemble] amplitudes; each level's value is then its mean, with a 95 %% "
                        "interval, and the two finest levels' means are compared (default 1: the case as given)")
    p.add_argument("--seed", type=int, default=0, help="seed of the realisations (default 0)")
    p.add_argument("--no-figure", action="store_true", help="skip convergence.png")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def tolerances_of(items) -> dict:
    tol = dict(TOLERANCES)
    names = [k for k, _, _ in QUANTITIES]
    for item in items or []:
        if "=" not in item:
            raise ConvergeError(f"--tol {item!r}: expected QUANTITY=FRACTION")
        k, v = (a.strip() for a in item.split("=", 1))
        if k not in names:
            raise ConvergeError(f"--tol {item!r}: unknown quantity {k!r}; allowed: {', '.join(names)}")
        if v.lower() == "none":
            tol.pop(k, None)
            continue
        try:
            f = float(v)
        except ValueError:
            f = float("nan")
        if not (math.isfinite(f) and f > 0):
            raise ConvergeError(f"--tol {item!r}: the tolerance must be a fraction > 0 (0.05 = 5 %) or 'none'")
        tol[k] = f
    return tol


def main(argv=None) -> int:
    from . import sweep

    args = build_parser().parse_args(argv)
    try:
        if args.threads < 1:
            raise ConvergeError(f"--threads {args.threads}: must be >= 1")
        if args.jobs < 1:
            raise ConvergeError(f"--jobs {args.jobs}: must be >= 1")
        if args.perturb < 0:
            raise ConvergeError(f"--perturb {args.perturb}: must be >= 0")
        if args.realisations < 1:
            raise ConvergeError(f"--realisations {args.realisations}: must be >= 1")
        if args.realisations > 1 and args.perturb:
            raise ConvergeError(f"--perturb {args.perturb} with --realisations {args.realisations}: the realisations "
                                "already perturb each level (by the case's [ensemble] amplitudes); give one of the two")
        if args.formal_order <= 0 or args.max_order <= 0:
            raise ConvergeError("--formal-order and --max-order must be > 0")
        tol = tolerances_of(args.tol)
        sets = _parse_sets(args.set)
        if args.spacings is not None and SPACING in sets:
            raise ConvergeError(f"--set {SPACING}=... would be ignored with --spacings: give one of the two")
        base = casemod.load(args.case)
        for k, v in sets.items():
            base = casemod.apply_set(base, k, v)
        from .ensemble import check_unused

        if args.realisations <= 1:
            check_unused(base, "a refinement study without --realisations; its --perturb copies change the speed "
                               "by round-off")
        spacings = spacings_of(base["target"]["spacing_mm"], args.levels, args.spacings)
        cases = level_cases(base, spacings)
        from ..impact.driver import setup

        setup(cases[0].case)  # a bad case fails here, once, with its message (exit 2)
        zone = pin_fine_zone(cases, base, setup)
        copies = perturbed_cases(cases, args.perturb)
        out = Path(args.out or os.path.join("runs", f"converge-{base['name']}"))
        if args.realisations > 1:
            runs = realised_cases(cases, args.realisations, args.seed)
            rtable = sweep.run_study(runs, out, workers=args.jobs, threads=args.threads, quiet=args.quiet,
                                     figures=False)
        else:
            table = sweep.run_study(cases + copies, out, workers=args.jobs, threads=args.threads, quiet=args.quiet,
                                    figures=False)
            table, ptable = table[:len(cases)], table[len(cases):]
    except (ConvergeError, sweep.SweepError, casemod.CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished levels are kept; run the same command again to resume", file=sys.stderr)
        return 130
    if args.realisations > 1:
        levels, failed = [], 0
        for sc in cases:
            mine = [(rc, r) for rc, r in zip(runs, rtable) if rc.case_id == sc.case_id]
            for rc, r in mine:
                if r["status"] != "done":
                    failed += 1
                    print(f"run {rc.label}: FAILED: {r.get('error', '')}", file=sys.stderr)
            recs = []
            for rc, r in mine:
                if r["status"] == "done":
                    rec = level_record(r, out / "cases" / rc.label)
                    rec["mechanism"] = r.get("mechanism")
                    if r.get("chip_mass") is not None:
                        rec["chip_mass"] = r["chip_mass"]
                    recs.append(rec)
            if recs:
                levels.append(ensemble_level(recs))
        complete = not failed and len(levels) == len(cases)
    else:
        done = [(sc, r) for sc, r in zip(cases, table) if r["status"] == "done"]
        for sc, r in zip(cases, table):
            if r["status"] != "done":
                print(f"level {sc.label}: FAILED: {r.get('error', '')}", file=sys.stderr)
        levels = [level_record(r, out / "cases" / sc.label) for sc, r in done]
        complete = len(done) == len(cases)
    if args.perturb:
        for lv, (sc, r) in zip(levels, done):
            mine = [(pc, pr) for pc, pr in zip(copies, ptable) if pc.label.rsplit("_p", 1)[0] == sc.label]
            if any(pr["status"] != "done" for _, pr in mine):
                print(f"level {sc.label}: a perturbed run FAILED; no spread", file=sys.stderr)
                continue
            recs = [level_record(pr, out / "cases" / pc.label) for pc, pr in mine]
            lv["spread"] = spread(lv, recs)
            lv["perturbed"] = [{k: rc[k] for k in [q for q, _, _ in QUANTITIES] + ["n_steps", "wall_time_s"]}
                               for rc in recs]
    if not levels:
        print("error: no level finished", file=sys.stderr)
        return 1
    rep = report(levels, tol, args.formal_order, args.max_order)
    rep["case"] = base["name"]
    rep["fine_zone"] = zone  # the zone given to every level (None: uniform, or the case sets its own)
    rep["command"] = "python -m erosion.converge " + " ".join(argv if argv is not None else sys.argv[1:])
    io.write_json(out / "convergence.json", rep)
    if not args.no_figure and len(levels) >= 2:
        figure(out / "convergence.png", rep, base["name"])
    print(f"{base['name']}: {len(levels)} level(s), spacings "
          + ", ".join(f"{lv['spacing_mm'] * 1e3:.4g}" for lv in levels) + " um; nodes "
          + ", ".join(str(lv["n_particles"]) for lv in levels) + "; wall "
          + ", ".join(f"{lv['wall_time_s']:.1f}" for lv in levels) + " s")
    for k, _, _ in QUANTITIES:
        if k in rep["quantities"]:
            print(format_line(k, rep["quantities"][k]))
    if args.realisations > 1:
        from .ensemble import MECHANISMS

        for name in ("backward", "chip") + MECHANISMS:
            vals = [lv["ensemble"][f"p_{name}"] for lv in levels]
            if name in MECHANISMS and all(v == 0 for v in vals):
                continue
            print(f"P({name}) by level: " + ", ".join(
                f"{lv['ensemble'][f'p_{name}']:.2f} [{lv['ensemble'][f'p_{name}_ci_low']:.2f}, "
                f"{lv['ensemble'][f'p_{name}_ci_high']:.2f}]" for lv in levels))
    for line in zone_warnings(levels):
        print(line)
    print(f"results in {out / 'convergence.json'}")
    if not complete:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
