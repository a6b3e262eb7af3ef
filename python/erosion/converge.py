"""``python -m erosion.converge``: the refinement study's command line. The study itself is
:mod:`erosion.study.converge`."""

from __future__ import annotations

import sys

from .study.converge import main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
