"""The parts of ``python -m erosion.sweep``'s command line: the parser, the arguments read
into the study's cases (every check made before anything is written), ``--figures-only``
and the closing report. Its ``main`` is erosion.study.sweep.main, which runs the study."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from .. import case as casemod
from ..io.studytable import read_table
from ..sets import parse_sets as _parse_sets  # the --set KEY=VALUE of python -m erosion.run
from ..sets import set_option
from .expand import ALIASES, MAX_CASES, SweepError, build_cases, parse_values
from .pool import check_scheduler


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m erosion.sweep",
        description="Run a parameter study of impacts (default: the paper's orientation sweep of case 'study').",
        epilog="Ranges are START:STOP:STEP with STOP left out (-180:180:30 is 12 values); comma lists also work. "
               "Example: python -m erosion.sweep --particle A,B,C --orientation -180:180:30 --out runs/study")
    p.add_argument("case", nargs="?", default="study", help="base case: built-in name or .toml file (default: study)")
    p.add_argument("--particle", default=None, help="A, B, C (the paper's stand-ins) or shape names, comma list")
    p.add_argument("--orientation", default=None, help="initial orientation theta_i [deg] (default -180:180:30 when no other "
                   "key but the particle is swept)")
    p.add_argument("--angle", default=None, help="impact angle alpha_i [deg]")
    p.add_argument("--speed", default=None, help="impact speed [m/s]")
    p.add_argument("--vary", action="append", metavar="KEY=VALUES", help="sweep any case key (repeatable)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key for every case")
    p.add_argument("--out", default=None, help="study folder (default: runs/sweep-CASE)")
    p.add_argument("--workers", type=int, default=None, help="parallel cases (default: cores / threads)")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads per case (default 1)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address (tcp://host:8786), or 'local[:N]' for a local Dask cluster")
    p.add_argument("--model", default="sph", choices=("sph", "rigid-plastic", "both"),
                   help="the SPH (default), the rigid-plastic model, or both (two rows per case)")
    p.add_argument("--realisations", type=int, default=1, metavar="N",
                   help="run each case N times with its orientation, impact point and speed perturbed by the "
                        "[ensemble] amplitudes; OUT/ensemble.csv then gives means, 95 %% intervals and "
                        "probabilities (default 1: the case as given)")
    p.add_argument("--seed", type=int, default=0, help="seed of the realisations (default 0)")
    p.add_argument("--list", action="store_true", help="print the cases and exit")
    p.add_argument("--dry-run", action="store_true", help="check every case, print the estimate and exit")
    p.add_argument("--max-cases", type=int, default=MAX_CASES, help=f"refuse a larger study (default {MAX_CASES})")
    p.add_argument("--max-memory-gib", type=float, default=None, metavar="GIB",
                   help="memory limit of each case (the key limits.memory_gib, default 4)")
    p.add_argument("--figures-only", action="store_true", help="redraw the figures from OUT and exit")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def _join_negative_values(argv: list) -> list:
    """--orientation -180:180:30 -> --orientation=-180:180:30 (argparse takes -1... for an option)."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if (tok.startswith("--") and "=" not in tok and len(nxt) > 1 and nxt[0] == "-"
                and (nxt[1].isdigit() or nxt[1] == ".")):
            out.append(f"{tok}={nxt}")
            i += 2
        else:
            out.append(tok)
            i += 1
    return out


#: set by SIGTERM: the study stops at the next case boundary even when the handler's
#: KeyboardInterrupt was lost (raised inside a callback the interpreter ignores exceptions


def check_counts(args, error=SweepError) -> None:
    """--threads, --workers and --seed of a study's command line (the sweep's, the curve's)."""
    if args.threads < 1:
        raise error(f"--threads {args.threads}: must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise error(f"--workers {args.workers}: must be >= 1")
    if args.seed < 0:
        raise error(f"--seed {args.seed}: must be >= 0")


def cases_of(args) -> tuple:
    """The study's cases and its folder from the parsed command line, every argument
    checked (the scheduler's address included); nothing written yet."""
    check_counts(args)
    if args.max_cases < 1:
        raise SweepError(f"--max-cases {args.max_cases}: must be >= 1")
    if args.realisations < 1:
        raise SweepError(f"--realisations {args.realisations}: must be >= 1")
    base = casemod.load(args.case)
    vary = {}
    for name in ("particle", "angle", "speed", "orientation"):
        spec = getattr(args, name)
        if spec is not None:
            vary[ALIASES[name]] = parse_values(name, spec)
    for item in args.vary or []:
        if "=" not in item:
            raise SweepError(f"--vary {item!r}: use TABLE.KEY=VALUES")
        k, spec = item.split("=", 1)
        k = ALIASES.get(k.strip(), k.strip())
        vary[k] = parse_values(k, spec)
    if not any(k != "particle" for k in vary):  # the paper's orientation sweep by default
        vary["impact.orientation_deg"] = parse_values("orientation", "-180:180:30")
    sets = _parse_sets(args.set)
    if args.max_memory_gib is not None:
        set_option(sets, "limits.memory_gib", args.max_memory_gib, "--max-memory-gib")
    count = math.prod(len(v) for v in vary.values()) * args.realisations
    if count > args.max_cases:
        raise SweepError(f"the study has {count:,} cases, more than --max-cases {args.max_cases:,}; "
                         "raise it or sweep fewer values")
    cases = build_cases(base, vary, sets, args.realisations, args.seed)
    from ..rigidplastic import model as rigidplastic

    for sc in cases[:1]:
        rigidplastic.check_keys(sc.case, args.model, [*sets, *(k for k in vary if k != "particle")])
    out = Path(args.out or os.path.join("runs", f"sweep-{base['name']}"))
    if args.scheduler:
        check_scheduler(args.scheduler)
    return cases, out


def check_cases(cases: list, out: Path, args) -> bool:
    """Every case checked (its estimate, its sanity), and the folder writable, before the
    study writes anything; with --dry-run the estimate is printed and True returned."""
    from ..impact.guards import check_case, check_output_dir, describe

    check_output_dir(out)
    est = []
    for sc in cases:
        try:
            est.append(check_case(sc.case, args.threads))
        except casemod.CaseError as exc:
            raise SweepError(f"case {sc.label}: {exc}") from None
    if args.dry_run:
        total = sum(e["time_s"] for e in est)
        big = max(est, key=lambda e: e["memory_bytes"])
        print(f"{len(cases)} cases (nothing is run); the largest:\n{describe(big)}\n"
              f"all cases: at most about {total / 3600:.3g} h of 1-case time")
        return True
    return False


def redraw(out: Path) -> int:
    """--figures-only: the figures drawn again from OUT's table."""
    from ..plots import study as sweep_plots

    if not (out / "sweep.csv").is_file():
        raise SweepError(f"--figures-only: no {out / 'sweep.csv'}; run the study first")
    table = read_table(out / "sweep.csv")
    sph = [r for r in table if r.get("model", "sph") in ("sph", "")]
    if sph:
        sweep_plots.study_figures(out, sph)
    if len(sph) < len(table):
        from ..plots import rigidplastic as rigidplastic_plots

        rigidplastic_plots.sweep_figures(out, table)
    print(f"figures in {out}")
    return 0


def report(table: list, out: Path, seconds: float) -> int:
    """The closing lines, one per case; the exit status (1 where a case failed)."""
    nf = sum(r["status"] != "done" for r in table)
    print(f"{len(table)} cases ({nf} failed) in {seconds / 60:.1f} min; "
          f"table {out / 'sweep.csv'} and {out / 'sweep.h5'}")
    for r in table:
        if r["status"] == "done":
            print(f"  {r['label']:31s} rake {r['rake_angle_deg']:7.2f}  omega {r['rebound_omega']:10.0f}  "
                  f"loss {r['energy_loss']:.3f}  depth {r['crater_depth'] * 1e6:6.1f} um  {r['mechanism']}")
        else:
            print(f"  {r['label']:31s} FAILED: {r['error']}")
    return 1 if nf else 0
