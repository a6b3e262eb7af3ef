"""``python -m erosion.remeasure PATH [PATH ...]``: measure finished impact runs again with this
version's definitions of the summary's measures, without simulating anything.

A summary records the version of its definitions (``summary_version``). A study or a
convergence run keeps a finished case only when that version is this one's, and runs the
others again. After an upgrade that changed a definition, remeasuring the folders first
takes seconds a case instead of the whole runs:

    python -m erosion.remeasure runs/study
    python -m erosion.sweep --particle A,B,C --orientation -180:180:30 --out runs/study

The second command then keeps every case and rebuilds the table and figures. PATH is a run
folder (summary.json and results.h5), or a study or convergence folder (every run folder in
its cases/). A run already at this version is left alone unless --force. Rigid-plastic runs
are not remeasured (they take seconds: the study runs them again). The run's answers do not
change, only the definitions: the last frame, the first one, the body history and the
contact record are read from results.h5 (erosion.impact.driver.remeasure).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def run_folders(path: Path) -> list:
    """The run folders under a PATH argument: itself when it holds summary.json, else the
    folders of its cases/ that hold one (sorted)."""
    if (path / "summary.json").is_file():
        return [path]
    cases = path / "cases"
    if cases.is_dir():
        return sorted(p for p in cases.iterdir() if (p / "summary.json").is_file())
    return []


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m erosion.remeasure",
                                description="Measure finished impact runs again with this version's definitions "
                                            "(summary_version), from their results.h5.")
    p.add_argument("paths", nargs="+", metavar="PATH",
                   help="a run folder, or a study or convergence folder (its cases/)")
    p.add_argument("--force", action="store_true", help="remeasure runs already at this version too")
    p.add_argument("--no-figures", action="store_true", help="do not draw crater_profile.png again")
    p.add_argument("--quiet", action="store_true", help="print only errors")
    return p


def main(argv=None) -> int:
    from .analysis.measures import SUMMARY_VERSION
    from .errors import CaseError
    from .impact.driver import remeasure

    args = build_parser().parse_args(argv)
    folders = []
    for a in args.paths:
        p = Path(a)
        if not p.is_dir():
            print(f"remeasure: error: {a}: no such directory", file=sys.stderr)
            return 2
        found = run_folders(p)
        if not found:
            print(f"remeasure: error: {a}: no summary.json in it nor in its cases/: not a run, study or "
                  "convergence folder", file=sys.stderr)
            return 2
        folders += found
    done = skipped = 0
    failed = []
    for f in folders:
        try:
            old = json.loads((f / "summary.json").read_text())
        except (OSError, ValueError) as exc:
            failed.append((f, f"summary.json: {exc}"))
            continue
        version = old.get("summary_version", 1)
        if old.get("model", "sph") != "sph":
            skipped += 1
            if not args.quiet:
                print(f"{f}: a {old.get('model')} run, left alone (run it again)")
            continue
        if version == SUMMARY_VERSION and not args.force:
            skipped += 1
            if not args.quiet:
                print(f"{f}: summary_version {version}, up to date")
            continue
        try:
            new = remeasure(f, figures=not args.no_figures)
        except (CaseError, OSError, KeyError, ValueError) as exc:
            failed.append((f, str(exc)))
            continue
        done += 1
        if not args.quiet:
            a, b = old.get("crater_depth"), new.get("crater_depth")
            dep = (f"crater_depth {a * 1e6:.4g} -> {b * 1e6:.4g} um" if isinstance(a, (int, float))
                   else f"crater_depth {b * 1e6:.4g} um")
            print(f"{f}: {dep} (summary_version {version} -> {SUMMARY_VERSION})", flush=True)
    for f, msg in failed:
        print(f"remeasure: error: {f}: {msg}", file=sys.stderr)
    if not args.quiet:
        print(f"remeasured {done}, left alone {skipped}, failed {len(failed)}; a study or convergence folder: "
              "run its command again to rebuild its table (it keeps every case at this version)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
