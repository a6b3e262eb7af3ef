"""``python -m erosion.sweep``: the orientation sweep's command line, and ``erosion.sweep(...)``
of the Python API (docs/api.md). The sweep itself is :mod:`erosion.study.sweep`."""

from __future__ import annotations

import sys

from .callmodule import callable_module as _callable_module
from .study.sweep import main, sweep  # noqa: F401

_callable_module(__name__, sweep)

if __name__ == "__main__":
    sys.exit(main())
