"""Shared fixtures: where the book code's reference output is (the tests' only use of the
shared folder beside the checkout, or $EROSION_SHARED), and how to find erosion-sph."""

import os
import shutil
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("EROSION_SHARED", REPO.parent / "shared"))
LIULIU = SHARED / "reference" / "liuliu"


def erosion_sph_path():
    """The installed erosion-sph (venv bin/), else an editable build's copy."""
    cand = [Path(sys.prefix) / "bin" / "erosion-sph", shutil.which("erosion-sph")]
    cand += sorted(REPO.glob("build*/fortran/erosion-sph"))
    for c in cand:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return Path(c)
    return None


@pytest.fixture(scope="session")
def liuliu():
    if not LIULIU.is_dir():
        pytest.skip("../shared/reference/liuliu is not present: reference comparisons skipped")
    return LIULIU


@pytest.fixture(scope="session")
def erosion_sph():
    p = erosion_sph_path()
    if p is None:
        pytest.fail("the erosion-sph program is not installed (pip install . puts it in the environment's bin/)")
    return p
