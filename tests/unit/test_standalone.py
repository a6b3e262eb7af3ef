"""The repository stands alone: no file sends a reader to material outside it.

The project was started from design notes (PHYSICS.md, DESIGN.md, ...) kept beside the
checkout; what the code and the docs need of them is in docs/ (definitions.md,
model.md). The only use of that folder is the tests' reference-data path (conftest.py).
"""

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FORBIDDEN = ("PHYSICS.md", "DESIGN.md", "STYLE.md", "TOOLCHAIN.md", "PERFORMANCE.md", "RESOLUTION.md",
             "../shared")
ALLOWED = {"tests/conftest.py", "tests/unit/test_standalone.py"}


def _tracked() -> list:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [p for p in out.splitlines() if p]


def test_no_file_refers_outside_the_repository():
    bad = []
    for rel in _tracked():
        if rel in ALLOWED:
            continue
        p = REPO / rel
        try:
            text = p.read_text(encoding="utf-8")
        except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
            continue  # binary (figures) or removed in the work tree
        for n, line in enumerate(text.splitlines(), 1):
            for word in FORBIDDEN:
                if word in line:
                    bad.append(f"{rel}:{n}: {word}")
    assert not bad, "references outside the repository:\n" + "\n".join(bad)
