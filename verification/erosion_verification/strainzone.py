"""Does the plastic zone of an impact hold under a halving of the spacing?

``python -m erosion_verification.strainzone FINE_DIR COARSE_DIR [--levels 0.1,0.5,1,2]``
pairs the run folders of two curves (or sweeps) of the same cases at two spacings, by the
folder name (``DIR/cases/NAME/``; a curve's run NAME draws the same orientation at both
spacings), and reads each run's last frame from its ``results.h5``:

* the largest plastic strain and its 99th percentile over the nodes with eps_p > 0.05;
* the area (m^2 per unit thickness, from mass / rho of each node) with eps_p above each of
  ``--levels``;
* the share of the nodes with eps_p > 1 that the particle touched (``contact/t_first`` >= 0);
* the failed nodes (damage >= 1).

It prints, per group of runs (the impact angle of a curve's run, else all), the medians at
both spacings (the areas printed in um^2) and, for all runs, the median of the ratio fine / coarse of each measure: a
ratio near 1 says the measure holds under the halving, a ratio that grows says the strain
concentrates at the scale of the spacing. With ``--json`` it prints the same as one JSON
object. It reads the runs only and runs nothing.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

DEFAULT_LEVELS = (0.1, 0.5, 1.0, 2.0)


def run_measures(folder: Path, levels=DEFAULT_LEVELS) -> dict:
    """The plastic-zone measures of one run folder's last frame."""
    import h5py

    with h5py.File(folder / "results.h5", "r") as f:
        frame = f["frames"][sorted(f["frames"])[-1]]
        eps = frame["eps_p"][:]
        area = frame["mass"][:] / frame["rho"][:]
        damage = frame["damage"][:] if "damage" in frame else np.zeros_like(eps)
        touched = f["contact/t_first"][:] >= 0.0 if "contact/t_first" in f else np.zeros(eps.shape, bool)
    plastic = eps > 0.05
    high = eps > 1.0
    return {"max_eps_p": float(eps.max()),
            "p99_eps_p": float(np.percentile(eps[plastic], 99)) if plastic.any() else 0.0,
            **{f"area_eps_gt_{c:g}": float(area[eps > c].sum()) for c in levels},
            "touched_share_eps_gt_1": float(touched[high].mean()) if high.any() else None,
            "failed_nodes": int((damage >= 1.0).sum())}


def group_of(name: str) -> str:
    angle = re.search(r"_a(\d+)_", f"_{name}_")  # a curve's run: B_a30_o002
    return f"{angle.group(1)} deg" if angle else "all"


def compare(fine: Path, coarse: Path, levels=DEFAULT_LEVELS) -> dict:
    pairs = []
    for run in sorted((fine / "cases").iterdir()):
        other = coarse / "cases" / run.name
        if (run / "results.h5").exists() and (other / "results.h5").exists():
            pairs.append((run.name, run_measures(run, levels), run_measures(other, levels)))
    if not pairs:
        raise SystemExit(f"strainzone: no run folder name in both {fine}/cases and {coarse}/cases has results.h5")
    keys = [k for k in pairs[0][1] if k != "touched_share_eps_gt_1"]

    def medians(rows, side):
        out = {k: float(np.median([r[side][k] for r in rows])) for k in keys}
        shares = [r[side]["touched_share_eps_gt_1"] for r in rows if r[side]["touched_share_eps_gt_1"] is not None]
        out["touched_share_eps_gt_1"] = float(np.median(shares)) if shares else None
        return out

    rows = [{"name": n, "fine": a, "coarse": b} for n, a, b in pairs]
    groups: dict = {}
    for r in rows:
        groups.setdefault(group_of(r["name"]), []).append(r)
    ratio = {}
    for k in keys:
        values = [r["fine"][k] / r["coarse"][k] for r in rows if r["coarse"][k] > 0]
        ratio[k] = float(np.median(values)) if values else None
    return {"fine": str(fine), "coarse": str(coarse), "runs": len(rows),
            "groups": {g: {"runs": len(rs), "fine": medians(rs, "fine"), "coarse": medians(rs, "coarse")}
                       for g, rs in sorted(groups.items())},
            "all": {"fine": medians(rows, "fine"), "coarse": medians(rows, "coarse")},
            "median_ratio_fine_over_coarse": ratio}


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m erosion_verification.strainzone", description=__doc__.splitlines()[0])
    ap.add_argument("fine", type=Path)
    ap.add_argument("coarse", type=Path)
    ap.add_argument("--levels", default=",".join(f"{c:g}" for c in DEFAULT_LEVELS),
                    help="plastic strains whose areas are measured (comma-separated, > 0)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    try:
        levels = tuple(float(c) for c in args.levels.split(","))
    except ValueError:
        ap.error(f"--levels {args.levels!r}: give plastic strains, comma-separated, e.g. 0.1,0.5,1")
    if not levels or min(levels) <= 0:
        ap.error(f"--levels {args.levels!r}: every level must be > 0")
    for d in (args.fine, args.coarse):
        if not (d / "cases").is_dir():
            ap.error(f"{d}: no cases/ folder (give the folder of a curve or a sweep)")
    out = compare(args.fine, args.coarse, levels)
    if args.json:
        print(json.dumps(out))
        return 0
    keys = list(out["all"]["fine"])
    scale = {k: 1e12 if k.startswith("area_") else 1.0 for k in keys}  # areas in um^2

    def cell(v, k):
        return _fmt(None if v is None else v*scale[k])

    print("group | runs | " + " | ".join(keys) + "   (fine / coarse, medians; areas in um^2)")
    for g, v in [*out["groups"].items(), ("all", {"runs": out["runs"], **out["all"]})]:
        print(f"{g} | {v['runs']} | " + " | ".join(f"{cell(v['fine'][k], k)} / {cell(v['coarse'][k], k)}" for k in keys))
    print("median ratio fine / coarse: " + ", ".join(f"{k} {_fmt(v)}" for k, v in out["median_ratio_fine_over_coarse"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
