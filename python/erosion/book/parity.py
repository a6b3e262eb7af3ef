"""Comparison with the reference output of the Liu & Liu book's code.

``python -m erosion.book.parity [REFERENCE_DIR]`` (default: reference/liuliu in the
folder named by $EROSION_SHARED) runs the ``-book`` cases and
prints the largest deviation of every field, relative to the field's range
in the reference (the reference carries 8 significant digits: deviations
below half its last printed digit are below what the file can resolve).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from . import cases as bookcases, fluid
from ..io import files as io

FIELDS = ("x", "v", "mass", "rho", "p", "u", "h")


def compare(state, n_real: int, ref_dir) -> dict:
    """Per field: max |ours - ref|, the reference's range, and the print resolution."""
    ref = io.read_book_files(ref_dir, "f_")
    ours = {"x": state.x[:, :n_real].T, "v": state.v[:, :n_real].T, "mass": state.mass[:n_real],
            "rho": state.rho[:n_real], "p": state.p[:n_real], "u": state.u[:n_real], "h": state.h[:n_real]}
    out = {}
    for f in FIELDS:
        a, b = np.asarray(ours[f]), np.asarray(ref[f])
        if a.shape != b.shape:
            raise ValueError(f"{f}: shape {a.shape} differs from the reference's {b.shape}")
        dev = np.abs(a - b)
        rng = float(np.ptp(b)) if b.size else 0.0
        quantum = io.print_quantum(b)
        out[f] = {"max_dev": float(dev.max()), "range": rng,
                  "max_dev_over_range": float(dev.max() / rng) if rng > 0 else None,
                  "max_dev_over_print_resolution": float((dev / quantum).max()),
                  "ok": bool(np.all(dev <= 1e-5 * rng + quantum * (1 + 1e-6)))}
    return out


REFERENCE_RUNS = [("shocktube-book", 40, "shocktube"), ("shearcavity-book", 1, "shearcavity/step1"),
                  ("shearcavity-book", 500, "shearcavity/step500"), ("shearcavity-book", 3000, "shearcavity")]


def run_reference(name: str, steps: int):
    case = bookcases.CASES[name]()
    fluid.advance(case.config, case.state, case.dt, steps)
    return case


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    import os

    if not argv and "EROSION_SHARED" not in os.environ:
        print("usage: python -m erosion.book.parity REFERENCE_DIR (the book code's output: shocktube/, shearcavity/), "
              "or set EROSION_SHARED to the folder that holds reference/liuliu", file=sys.stderr)
        return 2
    ref_root = Path(argv[0]) if argv else Path(os.environ["EROSION_SHARED"]) / "reference" / "liuliu"
    if not ref_root.is_dir():
        print(f"no reference directory {ref_root}", file=sys.stderr)
        return 2
    worst_ok = True
    for name, steps, sub in REFERENCE_RUNS:
        case = run_reference(name, steps)
        res = compare(case.state, case.n_real, ref_root / sub)
        print(f"{name} after {steps} steps (reference {sub}):")
        for f, r in res.items():
            rel = "n/a (constant field)" if r["max_dev_over_range"] is None else f"{r['max_dev_over_range']:.2e}"
            print(f"  {f:5s} max|dev| {r['max_dev']:.3e}  /range {rel:>22s}  "
                  f"/print resolution {r['max_dev_over_print_resolution']:.2f}  {'ok' if r['ok'] else 'FAIL'}")
            worst_ok &= r["ok"]
    return 0 if worst_ok else 1


if __name__ == "__main__":
    sys.exit(main())
