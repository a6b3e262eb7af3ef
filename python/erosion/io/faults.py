"""OSError of a write turned into a MachineError that names the path and the cause.

Every file the package writes goes through :func:`erosion.io.files.atomic_path` (or,
for results.h5, :class:`erosion.io.files.ResultsWriter`), which call
:func:`machine_error` on an OSError: the final file is never left half-written and
the message says which path failed and why (no space, not writable, gone).
"""

from __future__ import annotations

import errno
import os
import re
import shutil
from pathlib import Path

from ..errors import MachineError

_CAUSES = {
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EACCES: "not writable (permission denied)",
    errno.EPERM: "not writable (operation not permitted)",
    errno.EROFS: "not writable (a read-only file system)",
    errno.ENOENT: "the folder is gone (removed while the program ran)",
    errno.ESTALE: "the folder is gone (a stale network file handle)",
    errno.ENOTDIR: "a file is in the way of the folder",
    errno.EIO: "an input/output error of the device",
    errno.EFBIG: "the file is larger than the system allows",
}


def _errno(exc: OSError) -> int | None:
    if exc.errno is not None:
        return exc.errno
    m = re.search(r"errno = (\d+)", str(exc))  # HDF5 puts the C errno into its message
    return int(m.group(1)) if m else None


def existing_parent(path) -> Path:
    """The nearest folder at or above path that exists."""
    p = Path(os.path.abspath(path))
    while not p.is_dir() and p != p.parent:
        p = p.parent
    return p


def free_bytes(path) -> int | None:
    """Free bytes of the file system that holds path (None where it cannot be read)."""
    try:
        return shutil.disk_usage(existing_parent(path)).free
    except OSError:
        return None


def size_words(n: float) -> str:
    for f, unit in ((2**30, "GiB"), (2**20, "MiB"), (2**10, "KiB")):
        if n >= f:
            return f"{n / f:.3g} {unit}"
    return f"{n:.0f} B"


def cause(exc: OSError, path) -> str:
    """The cause of an OSError in words (with the free space where the disk is full)."""
    code = _errno(exc)
    words = _CAUSES.get(code) or (exc.strerror or str(exc) or type(exc).__name__)
    if code in (errno.ENOSPC, errno.EDQUOT):
        free = free_bytes(path)
        if free is not None:
            words += f" ({size_words(free)} free on {existing_parent(path)})"
    return words


def machine_error(exc: OSError, path, what: str = "cannot write") -> MachineError:
    """The MachineError of an OSError met while writing path."""
    return MachineError(f"{path}: {what}: {cause(exc, path)}")
