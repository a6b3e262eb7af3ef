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

The parts: erosion.study.gci (the arithmetic), .levels (the levels' cases and what is read
from each) and .convreport (convergence.json, the lines, the figure); this module is the
command line. Their public names are importable from here too.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .. import case as casemod
from ..io import files as io
from ..sets import parse_sets as _parse_sets  # the --set KEY=VALUE of python -m erosion.run
from .convreport import figure, format_line, report, zone_warnings  # noqa: F401
from .gci import MIN_ORDER, analyse, gci, observed_order, relative_change, richardson  # noqa: F401
from .levels import (FINE_KEYS, LEVEL_KEYS, PERTURBATION, QUANTITIES, SPACING, TOLERANCES,  # noqa: F401
                     ConvergeError, crater_of_folder, ensemble_level, level_cases, level_record, penetration,
                     perturbed_cases, pin_fine_zone, realised_cases, spacings_of, spread)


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
