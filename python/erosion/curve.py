"""``python -m erosion.curve``: the erosion curve's command line, and ``erosion.curve(...)``
of the Python API (docs/curve.md). The curve itself is :mod:`erosion.study.curve`."""

from __future__ import annotations

import sys

from .callmodule import callable_module as _callable_module
from .study.curve import Curve, curve, main  # noqa: F401

_callable_module(__name__, curve)

if __name__ == "__main__":
    sys.exit(main())
