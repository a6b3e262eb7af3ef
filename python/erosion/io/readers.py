"""Checked readers of the files the program reads back (case, vertex and deck files).

Each one refuses what it cannot use with a :class:`CaseError` that names the
file and the line or the field: a missing file, a directory, no permission,
bytes that are not UTF-8, a line that is not what the format says, a table
of the wrong width or length. Nothing is dropped silently.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import CaseError


def read_text(path, what: str) -> str:
    """The UTF-8 text of a file; ``what`` says what it is (e.g. ``case file``)."""
    p = Path(path)
    if not p.exists():
        raise CaseError(f"{what} {str(p)!r} not found")
    if not p.is_file():
        raise CaseError(f"{what} {str(p)!r} is not a file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise CaseError(f"{what} {str(p)!r}: cannot be read ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise CaseError(f"{what} {str(p)!r}, line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} "
                        f"at offset {exc.start})") from None


def read_json(path, what: str):
    p = Path(path)
    text = read_text(p, what)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise CaseError(f"{what} {str(p)!r}, line {exc.lineno}: not valid JSON ({exc.msg})") from None


def _floats(fields, where: str) -> list:
    try:
        vals = [float(a) for a in fields]
    except ValueError:
        raise CaseError(f"{where}: expected numbers") from None
    if not all(math.isfinite(v) for v in vals):
        raise CaseError(f"{where}: numbers must be finite")
    return vals


def read_rows(path, what: str, ncols: int, nrows: int | None = None, min_rows: int = 1) -> np.ndarray:
    """A whitespace-separated table of ``ncols`` finite numbers per line (blank lines skipped)."""
    p = Path(path)
    rows = []
    for k, ln in enumerate(read_text(p, what).splitlines(), start=1):
        fields = ln.split()
        if not fields:
            continue
        where = f"{what} {str(p)!r}, line {k}"
        if len(fields) != ncols:
            raise CaseError(f"{where}: {len(fields)} columns, expected {ncols} (truncated or not this file?)")
        rows.append(_floats(fields, where))
    if nrows is not None and len(rows) != nrows:
        raise CaseError(f"{what} {str(p)!r}: {len(rows)} lines, expected {nrows} (truncated, or of another case?)")
    if len(rows) < min_rows:
        raise CaseError(f"{what} {str(p)!r}: no data")
    return np.asarray(rows, dtype=float).reshape(len(rows), ncols)


def read_vertices(path, key: str = "particle.vertices_file") -> np.ndarray:
    """Vertices [mm] from a CSV (``x,y`` per line, ``;`` also separates; ``#`` starts a comment)
    or a JSON (``[[x, y], ...]``) file; every line that is not a comment or blank must be
    one vertex, else the error names the line."""
    p = Path(path)
    what = key
    if p.suffix.lower() == ".json":
        data = read_json(p, what)
        if not isinstance(data, list) or not all(isinstance(v, list) and len(v) == 2 for v in data):
            raise CaseError(f"{what} {str(p)!r}: expected a JSON list of [x, y] pairs")
        for k, v in enumerate(data):
            if not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in v):
                raise CaseError(f"{what} {str(p)!r}, vertex {k}: {v!r} is not a pair of numbers")
        out = [_floats(v, f"{what} {str(p)!r}, vertex {k}") for k, v in enumerate(data)]
    else:
        out = []
        for k, ln in enumerate(read_text(p, what).splitlines(), start=1):
            text = ln.split("#")[0].strip()
            if not text:
                continue
            fields = [a.strip() for a in text.replace(";", ",").split(",")]
            where = f"{what} {str(p)!r}, line {k}"
            if len(fields) != 2:
                raise CaseError(f"{where}: {ln.strip()!r} is not one 'x,y' pair")
            out.append(_floats(fields, f"{where} ({ln.strip()!r})"))
    if len(out) < 3:
        raise CaseError(f"{what} {str(p)!r}: {len(out)} vertices, a polygon needs at least 3")
    return np.asarray(out, dtype=float)
