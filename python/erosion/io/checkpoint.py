"""Checkpoints as data: one file that cannot run code, versioned, checksummed.

Layout of ``checkpoint.ckpt`` (see docs/results.md):

1. one ASCII line: ``EROSION-CHECKPOINT `` followed by a JSON header
   ``{"format": 1, "meta_bytes": M, "payload_bytes": P, "sha256": S}``;
2. ``M`` bytes of UTF-8 JSON (the metadata: erosion version, the resolved
   case, wall time, the frames' steps, times and SHA-256 digests);
3. ``P`` bytes of a NumPy ``.npz`` archive of plain numeric arrays, read with
   ``allow_pickle=False`` (an object array is refused, never unpickled).

``S`` is the SHA-256 of parts 2 and 3 together. ``read`` checks the magic,
the header, the sizes and the digest before it parses any of the metadata
or arrays, so a truncated, extended or altered file is refused with a
:class:`CaseError` naming the file, and nothing in the file is ever executed.
"""

from __future__ import annotations

import hashlib
import io as _io
import json
import zipfile
from pathlib import Path

import numpy as np

from . import files as io
from ..errors import CaseError

MAGIC = b"EROSION-CHECKPOINT "
FORMAT = 1
_HEADER_MAX = 4096  # bytes of the first line


def write(path, meta: dict, arrays: dict) -> None:
    """Write a checkpoint atomically (a reader never sees half a file)."""
    meta_b = json.dumps(meta, sort_keys=True, allow_nan=False).encode("utf-8")
    buf = _io.BytesIO()
    np.savez(buf, **{k: np.asarray(a) for k, a in arrays.items()})
    payload = buf.getvalue()
    digest = hashlib.sha256(meta_b + payload).hexdigest()
    header = json.dumps({"format": FORMAT, "meta_bytes": len(meta_b), "payload_bytes": len(payload),
                         "sha256": digest}, sort_keys=True).encode("ascii")
    with io.atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(MAGIC + header + b"\n")
            fh.write(meta_b)
            fh.write(payload)


def read(path) -> tuple[dict, dict]:
    """(meta, arrays) of a checkpoint, after checking its header and digest."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise CaseError(f"{p}: cannot read the checkpoint ({exc.strerror or exc})") from None
    bad = f"{p}: not a checkpoint of this program"
    nl = raw.find(b"\n", 0, _HEADER_MAX)
    if not raw.startswith(MAGIC) or nl < 0:
        raise CaseError(f"{bad} (no {MAGIC.decode().strip()} header line){_hint()}")
    try:
        head = json.loads(raw[len(MAGIC):nl].decode("ascii"))
        fmt, nm, npay, digest = head["format"], head["meta_bytes"], head["payload_bytes"], head["sha256"]
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        raise CaseError(f"{bad} (its header line is damaged){_hint()}") from None
    if fmt != FORMAT:
        raise CaseError(f"{p}: checkpoint format {fmt!r}; this version reads format {FORMAT}{_hint()}")
    if not (isinstance(nm, int) and isinstance(npay, int) and isinstance(digest, str)):
        raise CaseError(f"{bad} (its header line is damaged){_hint()}")
    body = raw[nl + 1:]
    if len(body) != nm + npay:
        raise CaseError(f"{p}: the checkpoint is truncated or extended ({len(body)} bytes after the header, "
                        f"{nm + npay} expected){_hint()}")
    if hashlib.sha256(body).hexdigest() != digest:
        raise CaseError(f"{p}: the checkpoint's SHA-256 does not match its contents (altered or damaged){_hint()}")
    try:
        meta = json.loads(body[:nm].decode("utf-8"))
        with np.load(_io.BytesIO(body[nm:]), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (ValueError, OSError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise CaseError(f"{p}: the checkpoint's contents cannot be read ({exc}){_hint()}") from None
    if not isinstance(meta, dict):
        raise CaseError(f"{p}: the checkpoint's metadata is not a table{_hint()}")
    return meta, arrays


def _hint() -> str:
    return "; run without --resume to start again"


def require(meta: dict, arrays: dict, path, fields: dict, expected: dict) -> None:
    """Check that the metadata has ``fields`` (name -> type) and the arrays the dtype
    kinds and shapes of ``expected`` (name -> array); a mismatch names the field."""
    for name, typ in fields.items():
        if not isinstance(meta.get(name), typ):
            raise CaseError(f"{path}: checkpoint field {name!r} is missing or not a {typ.__name__}{_hint()}")
    for name, ref in expected.items():
        a = arrays.get(name)
        if a is None:
            raise CaseError(f"{path}: checkpoint array {name!r} is missing{_hint()}")
        if a.shape != ref.shape or a.dtype != ref.dtype:
            raise CaseError(f"{path}: checkpoint array {name!r} has shape {a.shape} and type {a.dtype}, "
                            f"this case needs {ref.shape} and {ref.dtype}{_hint()}")
