"""``python -m erosion.run``: run a built-in case or a case file.

Examples::

    python -m erosion.run --list
    python -m erosion.run shocktube-book --out runs/st
    python -m erosion.run shearcavity --out runs/cav --max-steps 500 --set nnps=2
    python -m erosion.run shocktube-book --deck decks/st     # then: erosion-sph decks/st/deck.nml
"""

from __future__ import annotations

import argparse
import os
import sys

from . import __version__
from .sets import parse_sets as _parse_sets  # erosion.run._parse_sets: the --set of every command line
from .sets import set_option

DEFAULT_CASE = "default"


VERIFICATION = {
    "elastic-wave": ("elastic_wave", "uniaxial-strain elastic wave in copper (solid verification)"),
    "rings": ("rings", "colliding rubber rings with artificial stress (Gray, Monaghan & Swift 2001)"),
    "punch": ("punch", "rigid flat punch pressed into copper: plastic zone, pile-up, (2 + pi) k"),
}


#: --dry-run of a graded case builds its target and counts the nodes when the uniform block at
#: the surface spacing has at most this many (a few seconds); above, the estimate stays that
#: block's, an upper bound
GRADED_COUNT_LIMIT = 400_000


def run_verification(name, out, overrides, quiet=False, figures=True):
    """Run a solid verification case; --set keys are the case function's keyword arguments."""
    import inspect

    from .solidcases import cases as verification
    from .errors import CaseError

    fn = getattr(verification, VERIFICATION[name][0])
    params = inspect.signature(fn).parameters
    solid_keys = {f for f in __import__("erosion.model.solid", fromlist=["SolidConfig"]).SolidConfig.__dataclass_fields__}
    allowed = {k for k in params if k not in ("out", "quiet", "figures", "over")} | (solid_keys - {"dim"})
    for k in overrides:
        if k not in allowed:
            raise CaseError(f"unknown key {k!r} for case {name}; allowed keys: {', '.join(sorted(allowed))}")
    try:
        return fn(out, quiet=quiet, figures=figures, **overrides)
    except (TypeError, ValueError, KeyError) as exc:
        raise CaseError(f"{name}: {exc}") from None


def _book_cases():
    """The Liu & Liu book's fluid cases: loaded only by the commands that name or list them."""
    from .book.cases import CASES

    return CASES


def _is_impact(name: str) -> bool:
    from importlib import resources

    if name.endswith(".toml") or resources.files("erosion").joinpath(f"cases/{name}.toml").is_file():
        return True
    # a file of another name is a case file, unless the name is a verification or a book case
    return name not in VERIFICATION and os.path.exists(name) and name not in _book_cases()


def _unknown_case(name: str):
    from .errors import CaseError

    names = [*_impact_cases(), *_book_cases(), *VERIFICATION]
    return CaseError(f"unknown case {name!r}; built-in cases: {', '.join(names)} "
                     "(or a .toml case file; --list describes them)")


def _impact_cases():
    from .case import builtin

    return builtin()


def _print_impact(s, out):
    print(f"{s['case']}: {s['n_particles']} nodes, {s['n_steps']} steps to t = {s['t_end'] * 1e6:.1f} us "
          f"({s['stop_reason']}), wall {s['wall_time_s']:.1f} s on {s['threads']} thread(s)")
    print(f"  impact: rake {s['rake_angle_deg']:.1f} deg, angularity {s['angularity_deg']:.1f} deg, "
          f"offset {s['offset_angle_deg']:.1f} deg")
    print(f"  rebound: {s['rebound_speed']:.2f} m/s at {s['rebound_angle_deg']:.1f} deg, "
          f"omega {s['rebound_omega']:.0f} rad/s ({'backward' if s['rebound_omega'] > 0 else 'forward'}), "
          f"energy loss {s['energy_loss']:.3f}")
    print(f"  crater: depth {s['crater_depth'] * 1e3:.3f} mm, length {s['crater_length'] * 1e3:.2f} mm, "
          f"area {s['crater_area'] * 1e6:.3f} mm^2, craters {s['craters']}, contact episodes "
          f"{s['contact_episodes']}, removed mass {s['removed_mass'] * 1e6:.2f} mg (numerical separation "
          f"{s.get('numerical_separation_mass', 0.0) * 1e6:.2f} mg), mechanism {s['mechanism']}")
    print(f"results in {out}")


def _print_summary(summary, out):
    keys = [k for k in summary if k not in ("case", "erosion_version")]
    print(f"{summary['case']}:")
    for k in keys:
        v = summary[k]
        if isinstance(v, float):
            v = f"{v:.6g}"
        print(f"  {k}: {v}")
    print(f"results in {out}")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m erosion.run",
                                description="Run an erosion SPH case (a built-in case name or a TOML case file).")
    p.add_argument("case", nargs="?", default=None, help="built-in case name (see --list) or a .toml case file")
    p.add_argument("--out", default=None, help="output directory (default: runs/CASE)")
    p.add_argument("--max-steps", type=int, default=None, help="number of time steps (default: the case's)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key (repeatable)")
    p.add_argument("--threads", type=int, default=None, help="OpenMP threads (default: OMP_NUM_THREADS or all cores)")
    p.add_argument("--deck", default=None, metavar="DIR", help="write a namelist deck for erosion-sph into DIR and stop")
    p.add_argument("--list", action="store_true", help="list the built-in cases and exit")
    p.add_argument("--resume", action="store_true", help="continue an impact run from the checkpoint in --out")
    p.add_argument("--post", default=None, metavar="DIR",
                   help="turn the files erosion-sph wrote for an impact deck in DIR into results.h5, summary and figures")
    p.add_argument("--dry-run", action="store_true",
                   help="print the estimate of an impact case (nodes, memory, steps, time) and exit without running")
    p.add_argument("--max-memory-gib", type=float, default=None, metavar="GIB",
                   help="memory limit of an impact case (the key limits.memory_gib, default 4)")
    p.add_argument("--strict", action="store_true",
                   help="impact cases: refuse to start when the output folder's file system has less free space "
                        "than the run's estimated output (without it: a warning)")
    p.add_argument("--model", default="sph", choices=("sph", "rigid-plastic"),
                   help="impact cases: the SPH (default) or the rigid-plastic model (docs/rigid-plastic.md)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--version", action="version", version=f"erosion {__version__}")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from . import core
    from .errors import EXIT_MACHINE, CaseError, MachineError
    from .io.faults import cause
    from .io.lock import run_lock

    if args.list:
        print("built-in cases:")
        for name in _impact_cases():
            print(f"  {name:20s} impact case (cases/{name}.toml)")
        for name in _book_cases():
            print(f"  {name:20s} Liu & Liu book case (fluid)")
        for name, (_, doc) in VERIFICATION.items():
            print(f"  {name:20s} {doc}")
        return 0
    name = args.case or DEFAULT_CASE
    lock = None
    try:
        if args.threads is not None and args.threads < 1:
            raise CaseError(f"--threads {args.threads}: must be >= 1")
        overrides = _parse_sets(args.set)
        if args.max_memory_gib is not None:
            set_option(overrides, "limits.memory_gib", args.max_memory_gib, "--max-memory-gib")
        out = args.out or os.path.join("runs", name)
        from .impact.guards import check_free_space, check_output_dir

        if not args.dry_run:  # before any work: the folders can be made and written, and no one else writes there
            check_output_dir(args.deck, "--deck") if args.deck else check_output_dir(args.out or args.post or out)
            target = args.deck or args.out or args.post or out
            if target != args.post or os.path.isdir(target):  # (--post refuses a deck folder that is not there)
                lock = run_lock(target).acquire()
        if args.post:
            if args.model != "sph":
                raise CaseError(f"--post reads an erosion-sph deck: not with --model {args.model}")
            from .impact.driver import post

            summary = post(args.post, args.out, figures=not args.no_figures)
            _print_impact(summary, args.out or args.post)
            return 0
        if _is_impact(name):
            from . import case as casemod
            from .impact.driver import Interrupted, run_impact, write_deck as write_impact_deck

            c = casemod.load(name)
            from .rigidplastic import model as rigidplastic
            from .study.ensemble import check_unused

            if args.model == "rigid-plastic":
                bad = [f for f, v in (("--max-steps", args.max_steps), ("--deck", args.deck), ("--resume", args.resume),
                                      ("--threads", args.threads), ("--dry-run", args.dry_run),
                                      ("--max-memory-gib", args.max_memory_gib), ("--strict", args.strict)) if v]
                if bad:
                    raise CaseError(f"{', '.join(bad)}: not used by the rigid-plastic model")
                c = casemod.apply_sets(c, overrides)
                rigidplastic.check_keys(c, args.model, overrides)
                check_unused(c, "a single run")
                summary = rigidplastic.run_case(c, out, figures=not args.no_figures)
                rigidplastic.print_summary(summary, out)
                return 0
            if args.max_steps is not None:
                set_option(overrides, "numerics.max_steps", int(args.max_steps), "--max-steps")
            c = casemod.apply_sets(c, overrides)
            rigidplastic.check_keys(c, args.model, overrides)
            check_unused(c, "a single run")
            if args.no_figures:
                c["output"]["gif"] = None
            if args.dry_run:
                from .impact.guards import check_case, describe, with_nodes

                e = check_case(c, args.threads or core.threads())
                if c["target"]["grading"] == "graded" and e["nodes"] <= GRADED_COUNT_LIMIT:
                    from .impact.driver import setup  # small enough to build in a moment: counted

                    e = with_nodes(e, setup(c).state.x.shape[1])
                print(f"{c['name']} (nothing is run):\n" + describe(e))
                return 0
            if args.deck:
                path = write_impact_deck(c, args.deck)
                print(f"wrote {path}; run it with: erosion-sph {path}; then: python -m erosion.run --post {args.deck}")
                return 0
            from .impact.guards import check_case

            check_free_space(out, check_case(c, args.threads or core.threads())["disk_bytes"], args.strict)
            try:
                summary = run_impact(c, out, quiet=args.quiet, resume=args.resume, threads=args.threads)
            except Interrupted as exc:
                print(f"interrupted: {exc}", file=sys.stderr)
                return 130
            _print_impact(summary, out)
            return 0
        if args.dry_run or args.max_memory_gib is not None or args.strict:
            raise CaseError(f"--dry-run, --max-memory-gib and --strict are options of the impact cases, not of {name!r}")
        if args.model != "sph":
            raise CaseError(f"--model {args.model}: for impact cases only, not {name!r}")
        if name in VERIFICATION:
            if args.deck:
                raise CaseError(f"--deck is available for the fluid cases ({', '.join(_book_cases())}), not {name!r}")
            if args.threads is not None:
                core.set_threads(args.threads)
            if args.max_steps is not None:
                set_option(overrides, "max_steps", int(args.max_steps), "--max-steps")
            summary = run_verification(name, out, overrides, quiet=args.quiet, figures=not args.no_figures)
            _print_summary(summary, out)
            return 0
        if name not in _book_cases():
            raise _unknown_case(name)
        from .book.fluidrun import run_case, write_deck

        if args.deck:
            path = write_deck(name, args.deck, args.max_steps, overrides)
            print(f"wrote {path}; run it with: erosion-sph {path}")
            return 0
        summary = run_case(name, out, args.max_steps, overrides, args.threads, quiet=args.quiet,
                           figures=not args.no_figures)
    except CaseError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except core.CoreError as exc:
        print(f"error from the SPH core: {exc}", file=sys.stderr)
        return 3
    except MachineError as exc:  # a full disk, a folder gone or not writable, another writer
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_MACHINE
    except OSError as exc:  # one that no writer named: still the machine's, still no traceback
        print(f"error: {exc.filename or 'a file'}: {cause(exc, exc.filename or '.')}", file=sys.stderr)
        return EXIT_MACHINE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        if lock is not None:
            lock.release()
    print(f"{summary['case']}: {summary['n_particles']} particles, {summary['n_steps']} steps, "
          f"t_end = {summary['t_end']:.4g} s, wall {summary['wall_time_s']:.2f} s on {summary['threads']} thread(s)")
    if "mean_abs_error_vs_exact" in summary:
        e = summary["mean_abs_error_vs_exact"]
        print(f"mean |error| vs exact Riemann solution on [-0.4, 0.4]: rho {e['rho']:.4f}, v {e['v']:.4f}, "
              f"p {e['p']:.4f} (book: 0.016, 0.022, 0.019)")
    print(f"results in {out}")
    return 0


def run(case="default", out=None, threads: int | None = None, progress: bool = True, resume: bool = False,
        figures: bool = True):
    """Run an impact case (a dict from :func:`erosion.load_case`, a built-in name or a
    TOML path) into ``out`` (default ``runs/NAME``) and return its
    :class:`erosion.results.Results` (``erosion.run``, docs/api.md).

    ``progress=False`` prints nothing; ``figures=False`` skips the PNG figures and
    the animation; ``resume=True`` continues from the checkpoint in ``out``."""
    from pathlib import Path

    from .case import load_case
    from .impact.driver import run_impact
    from .results import Results

    c = load_case(case)
    if not figures:
        c["output"]["gif"] = None
    out = Path(out) if out is not None else Path("runs") / c["name"]
    from .io.lock import run_lock

    with run_lock(out):  # one writer per folder, as python -m erosion.run
        run_impact(c, out, quiet=not progress, resume=resume, threads=threads)
    return Results(out)


# erosion.run(...) is the Python API's run (docs/api.md); this module is its command line
from .callmodule import callable_module as _callable_module  # noqa: E402

_callable_module(__name__, run)

if __name__ == "__main__":
    sys.exit(main())
