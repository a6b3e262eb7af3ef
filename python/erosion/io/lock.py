"""One writer per output folder: a lock file made with ``O_EXCL``.

``FolderLock(path, what)`` creates ``path`` (``OUT/.erosion.lock`` for a run,
``OUT/.sweep.lock`` for a sweep) with ``O_CREAT | O_EXCL``, so that of two processes
only one can make it, and writes into it a line of JSON: the owner's ``pid``,
``host``, the time it ``started`` and (on Linux) the start time of the process
(``proc_start``, from ``/proc/PID/stat``), which tells a process from a later one
that got the same pid. A second writer is refused with :class:`FolderBusy` naming
the owner. A lock whose owner is gone (same host, and no such process, or another
process under that pid) is stale: it is set aside and taken, so that ``--resume``
after a crash works. A lock held on another host cannot be checked from here and is
never taken; the message says to remove it if that process is gone. A file of an
older version holding only the pid is read as a lock of this host.
"""

from __future__ import annotations

import datetime
import json
import os
import socket
import time
from pathlib import Path

from ..errors import FolderBusy
from .faults import machine_error

_YOUNG_S = 5.0  # an empty or unreadable lock younger than this may be being written now


def _proc_start(pid: int) -> str | None:
    """The start time of process pid in clock ticks after boot (Linux), else None."""
    try:
        raw = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return raw.rsplit(")", 1)[1].split()[19]  # field 22; the name in (...) may hold spaces


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class FolderLock:
    """A context manager: ``with FolderLock(out / ".erosion.lock", "run"): ...``."""

    def __init__(self, path, what: str = "run"):
        self.path = Path(path)
        self.what = what
        self.record = {"pid": os.getpid(), "host": socket.gethostname(),
                       "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                       "proc_start": _proc_start(os.getpid()), "what": what}
        self._held = False
        self.made: list[Path] = []  # folders made for this lock (innermost first), removed when left empty

    # -- reading a lock that is there
    def _read(self) -> tuple[bytes, dict | None]:
        try:
            raw = self.path.read_bytes()
        except FileNotFoundError:
            return b"", {}  # gone meanwhile: try again
        except OSError:
            return b"", None
        text = raw.decode("utf-8", "replace").strip()
        if text.isdigit():  # an older version's lock: the pid alone
            return raw, {"pid": int(text), "host": self.record["host"]}
        try:
            rec = json.loads(text)
        except ValueError:
            return raw, None
        return raw, rec if isinstance(rec, dict) and isinstance(rec.get("pid"), int) else None

    def _stale(self, rec: dict | None) -> bool:
        if rec is None:  # empty or garbage: stale once it is older than a write takes
            try:
                return time.time() - self.path.stat().st_mtime > _YOUNG_S
            except OSError:
                return False
        if rec.get("host") != self.record["host"]:
            return False  # another machine's process cannot be checked from here
        pid = rec["pid"]
        if pid == os.getpid():
            return False  # this process holds it
        if not _alive(pid):
            return True
        start = rec.get("proc_start")
        return start is not None and _proc_start(pid) not in (None, start)  # the pid now names another process

    def _owner(self, rec: dict | None) -> str:
        if rec is None:
            return f"its lock {self.path} cannot be read"
        where = f" on host {rec['host']}" if rec.get("host") else ""
        since = f", started {rec['started']}" if rec.get("started") else ""
        return f"pid {rec['pid']}{where}{since}"

    def _set_aside(self, raw: bytes) -> None:
        """Remove a stale lock, unless another process replaced it meanwhile."""
        aside = self.path.with_name(f"{self.path.name}.stale-{os.getpid()}")
        try:
            os.replace(self.path, aside)
        except FileNotFoundError:
            return  # another process removed it first
        try:
            if aside.read_bytes() != raw:  # a fresh lock came in between: give it back
                try:
                    os.link(aside, self.path)
                except FileExistsError:
                    pass
        finally:
            aside.unlink(missing_ok=True)

    # -- taking and giving back
    def acquire(self) -> "FolderLock":
        for _ in range(5):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                raw, rec = self._read()
                if rec == {}:
                    continue
                if not self._stale(rec):
                    other = "another " + (rec.get("what") or self.what) if rec else "another process"
                    gone = (f"; if that process is gone, remove {self.path}" if rec and rec.get("host")
                            != self.record["host"] else "; wait for it to end or use another --out")
                    raise FolderBusy(f"{self.path.parent}: {other} ({self._owner(rec)}) is writing into this "
                                     f"folder{gone}") from None
                self._set_aside(raw)
                continue
            except OSError as exc:
                raise machine_error(exc, self.path, "cannot make the lock") from exc
            try:
                with os.fdopen(fd, "w") as fh:
                    fh.write(json.dumps(self.record) + "\n")
            except OSError as exc:
                self.path.unlink(missing_ok=True)
                raise machine_error(exc, self.path, "cannot write the lock") from exc
            self._held = True
            return self
        raise FolderBusy(f"{self.path.parent}: the lock {self.path} changed hands while it was being taken; "
                         "another process is starting in this folder")

    def release(self) -> None:
        if not self._held:
            return
        self._held = False
        raw, rec = self._read()
        if rec and rec.get("pid") == self.record["pid"] and rec.get("started") == self.record["started"]:
            try:
                self.path.unlink()
            except OSError:
                pass  # the folder is gone: nothing to give back
        for d in self.made:  # the folders made for the lock, where nothing else was written
            try:
                d.rmdir()
            except OSError:
                break

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> bool:
        self.release()
        return False


RUN_LOCK = ".erosion.lock"


def run_lock(folder, what: str = "run") -> FolderLock:
    """The lock of an output folder of ``python -m erosion.run`` (``FOLDER/.erosion.lock``).
    The folder is made if it is not there, and removed again with the lock if it is still
    empty then (a run refused for its input leaves nothing)."""
    folder = Path(folder)
    made = []
    a = folder
    while not a.exists() and a != a.parent:
        made.append(a)
        a = a.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise machine_error(exc, folder, "cannot make the folder") from exc
    lock = FolderLock(folder / RUN_LOCK, what)
    lock.made = made
    return lock
