"""Output: the book's .dat files, results.h5 (+ .xdmf), summary.json; all atomic.

results.h5 layout (see docs/results.md):

* root attributes: ``erosion_version``, ``case`` (name), ``case_json`` (the
  resolved case with every default), ``created``.
* ``/frames/NNNNNN`` one group per stored frame, attributes ``step`` and
  ``time``; datasets per particle: ``x`` (n, 3) positions padded with zeros
  to 3D for ParaView, ``v`` (n, 3), ``rho``, ``p``, ``u``, ``mass``, ``h``,
  ``itype`` and, for solids, ``stress`` (n, 4: xx, yy, xy, zz), ``eps_p``,
  ``temperature``, ``damage`` (Johnson-Cook D, 1 = failed; 0 without a damage model).
* ``/body`` (impact runs): the rigid body's history.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from typing import NamedTuple
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .. import __version__
from .faults import machine_error


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    Nothing half-written is ever left under the final name. An OSError (a full disk,
    a folder that cannot be written or is gone) becomes a MachineError naming ``path``
    and the cause (erosion.io.faults); the temporary file is removed.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp" + path.suffix, dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise machine_error(exc, path) from exc
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise machine_error(exc, path) from exc
        raise


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path, data: dict) -> None:
    write_text(path, json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")


# ---------------------------------------------------------------- book format
def fmt_e14_8(value: float) -> str:
    """A real as the book's Fortran ``e14.8`` edit writes it (gfortran).

    ``0.12345678E+00``; negatives lose the leading zero: ``-.12345678E+00``.
    """
    v = float(value)
    if not math.isfinite(v):
        return f"{v:>14}"
    if v == 0.0:
        return "0.00000000E+00"
    e = math.floor(math.log10(abs(v))) + 1
    q = round(abs(v) / 10.0 ** e, 8)
    if q >= 1.0:  # rounding carried into a new digit
        q /= 10.0
        e += 1
    elif q < 0.1:  # log10 landed just below a power of ten
        q = round(q * 10.0, 8)
        e -= 1
    sign = "-" if v < 0 else "0"
    s = f"{sign}{f'{q:.8f}'[1:]}E{'+' if e >= 0 else '-'}{abs(e):02d}"
    return s.rjust(14)


def print_quantum(value) -> np.ndarray:
    """Half the last printed digit of e14.8 output: the resolution of a book file."""
    a = np.abs(np.asarray(value, dtype=float))
    e = np.where(a > 0, np.floor(np.log10(np.where(a > 0, a, 1.0))) + 1, 0)
    return 0.5 * 10.0 ** (e - 8)


def write_book_files(outdir, prefix: str, x, v, mass, rho, p, u, itype, h, index0: int = 1,
                     count_line: bool = False, int_width: int = 6) -> None:
    """Write <prefix>xv.dat, <prefix>state.dat, <prefix>other.dat in the book's format.

    ``prefix`` is ``ini_``, ``f_`` or ``""`` with ``_vp`` files handled by the
    caller's names; x, v have shape (dim, n). ini files use I5 (int_width=5).
    """
    outdir = Path(outdir)
    dim, n = np.shape(x)
    names = {"xv": f"{prefix}xv.dat", "state": f"{prefix}state.dat", "other": f"{prefix}other.dat"}
    if prefix.endswith("_vp"):
        names = {"xv": "xv_vp.dat", "state": "state_vp.dat", "other": "other_vp.dat"}
    iw = int_width
    xv_lines, st_lines, ot_lines = [], [], []
    if count_line:
        xv_lines.append(f"{n:12d}")
    for k in range(n):
        i = k + index0
        xv_lines.append(f" {i:{iw}d}" + "".join("  " + fmt_e14_8(c) for c in (*x[:, k], *v[:, k])))
        st_lines.append(f" {i:{iw}d}" + "".join("  " + fmt_e14_8(c) for c in (mass[k], rho[k], p[k], u[k])))
        ot_lines.append(f" {i:{iw}d}  {int(itype[k]):{2 if iw == 5 else 4}d}  " + fmt_e14_8(h[k]))
    for key, lines in (("xv", xv_lines), ("state", st_lines), ("other", ot_lines)):
        write_text(outdir / names[key], "\n".join(lines) + "\n")


def read_book_files(dirpath, prefix: str = "f_") -> dict:
    """Read <prefix>xv/state/other.dat (book format) into arrays (x has shape (n, dim))."""
    d = Path(dirpath)
    if prefix.endswith("_vp"):
        xv = np.loadtxt(d / "xv_vp.dat", skiprows=1, ndmin=2)
        st = np.loadtxt(d / "state_vp.dat", ndmin=2)
        ot = np.loadtxt(d / "other_vp.dat", ndmin=2)
    else:
        xv = np.loadtxt(d / f"{prefix}xv.dat", ndmin=2)
        st = np.loadtxt(d / f"{prefix}state.dat", ndmin=2)
        ot = np.loadtxt(d / f"{prefix}other.dat", ndmin=2)
    dim = (xv.shape[1] - 1) // 2
    return {"x": xv[:, 1:1 + dim], "v": xv[:, 1 + dim:1 + 2 * dim], "mass": st[:, 1], "rho": st[:, 2],
            "p": st[:, 3], "u": st[:, 4], "itype": ot[:, 1].astype(int), "h": ot[:, 2]}


# ---------------------------------------------------------------- HDF5 + XDMF
def _pad3(a: np.ndarray) -> np.ndarray:
    """(dim, n) -> (n, 3) with zeros in the missing components."""
    dim, n = a.shape
    out = np.zeros((n, 3))
    out[:, :dim] = a.T
    return out


def _file_sha256(path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class _FrameFields(Mapping):
    """The fields of one stored frame, read from its file at the first access."""

    def __init__(self, path: Path):
        self._path = path
        self._data: dict | None = None

    def _load(self) -> dict:
        if self._data is None:
            with np.load(self._path, allow_pickle=False) as z:  # data only, never a pickle
                self._data = {k: z[k] for k in z.files}
        return self._data

    def __getitem__(self, key):
        return self._load()[key]

    def __iter__(self):
        return iter(self._load())

    def __len__(self):
        return len(self._load())


def sequence_index(k: int, n: int) -> int:
    """k as an index into a sequence of n items (negative from the end); IndexError outside."""
    if k < 0:
        k += n
    if not 0 <= k < n:
        raise IndexError(k)
    return k


class FrameRecord(NamedTuple):
    """One stored frame of a run: ``step``, ``time``, its per-node ``fields`` (by name)
    and the rigid ``body`` state (the core's slots ``solid.BODY_NAMES``; None without a
    body). A tuple, so ``step, t, fields, body = frame`` works as well."""

    step: int
    time: float
    fields: Mapping
    body: np.ndarray


class FrameStore(Sequence):
    """The output frames of a run as a sequence of :class:`FrameRecord`, kept
    on disk: one .npz file per frame in ``directory`` (each written atomically), with
    only the steps, times and body states in memory. The fields of a frame are read
    when they are first used, so a run holds one frame's fields instead of all of them.

    ``meta()`` is what a checkpoint keeps; ``FrameStore(directory, meta)`` reopens the
    frames of a checkpoint and deletes any frame file written after it (a checkpoint
    of an older version, with the frames' fields in it, is written out first).
    ``FrameStore(directory)`` is empty and touches nothing on disk until the first
    append; ``clear()`` removes what an earlier run left there."""

    def __init__(self, directory, meta: list | None = None, digests: list | None = None):
        self.dir = Path(directory)
        self._meta: list[tuple[int, float, np.ndarray]] = []
        self._digests: list[str] = []  # SHA-256 of each frame file, checked on reopening
        if meta is None:
            return
        if meta and len(meta[0]) == 4:  # (step, time, fields, body): frames kept in the checkpoint
            self.clear()
            for step, t, fields, body in meta:
                self.append(step, t, fields, body)
            return
        for k, (step, t, body) in enumerate(meta):
            if not self._path(k).is_file():
                raise FileNotFoundError(f"{self._path(k)}: a frame of the checkpoint is missing")
            digest = _file_sha256(self._path(k))
            if digests is not None and digest != digests[k]:
                raise ValueError(f"{self._path(k)}: a frame of the checkpoint was altered or damaged "
                                 "(its SHA-256 differs from the checkpoint's)")
            self._meta.append((int(step), float(t), np.array(body, copy=True)))
            self._digests.append(digest)
        for f in self.dir.glob("frame_*.npz"):
            if int(f.stem.split("_")[1]) >= len(self._meta):
                f.unlink()  # written after the checkpoint

    def _path(self, k: int) -> Path:
        return self.dir / f"frame_{k:06d}.npz"

    def append(self, step: int, time: float, fields: dict, body_state) -> None:
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise machine_error(exc, self.dir) from exc
        k = len(self._meta)
        with atomic_path(self._path(k)) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **{name: np.asarray(a) for name, a in fields.items()})
            digest = _file_sha256(tmp)
        self._meta.append((int(step), float(time), np.array(body_state, copy=True)))
        self._digests.append(digest)

    def meta(self) -> list:
        return [(step, t, body.copy()) for step, t, body in self._meta]

    def digests(self) -> list:
        """The SHA-256 (hex) of each frame file, as written."""
        return list(self._digests)

    def body_states(self) -> np.ndarray:
        return np.array([body for *_, body in self._meta])

    def clear(self) -> None:
        """Remove the frame files (the directory too, if that leaves it empty)."""
        self._meta, self._digests = [], []
        if self.dir.is_dir():
            for f in self.dir.glob("frame_*.npz"):
                try:
                    f.unlink()
                except OSError as exc:
                    raise machine_error(exc, f, "cannot remove") from exc
            try:
                self.dir.rmdir()
            except OSError:
                pass

    def __len__(self) -> int:
        return len(self._meta)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        k = sequence_index(k, len(self))
        step, t, body = self._meta[k]
        return FrameRecord(step, t, _FrameFields(self._path(k)), body)


def body_states(frames) -> np.ndarray:
    """The body state of every frame of a FrameStore or a list of frames, without
    reading their fields."""
    if isinstance(frames, FrameStore):
        return frames.body_states()
    return np.array([b for *_, b in frames])


class ResultsWriter:
    """Frames and metadata into results.h5, written to a temporary file and renamed on close.

    An OSError of HDF5 (a full disk, a folder gone) becomes a MachineError naming
    results.h5; the file is flushed and read back before it takes its final name, so
    a results.h5 that exists is whole."""

    def __init__(self, path, case_name: str, case_dict: dict):
        import h5py

        self.path = Path(path)
        self._tmp = self.path.with_name("." + self.path.name + ".partial")
        self.f = None
        try:
            with self._writing():
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.f = h5py.File(self._tmp, "w")
                self.f.attrs["erosion_version"] = __version__
                self.f.attrs["case"] = case_name
                self.f.attrs["case_json"] = json.dumps(_jsonable(case_dict))
                import datetime

                self.f.attrs["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat()
                self.frames = self.f.create_group("frames")
        except BaseException:
            self.abort()
            raise
        self.nframes = 0
        self.frame_meta = []

    @contextmanager
    def _writing(self):
        try:
            yield
        except OSError as exc:
            raise machine_error(exc, self.path) from exc

    def add_frame(self, step: int, time: float, fields: dict) -> None:
        """fields: name -> array; vectors of shape (dim, n) are stored as (n, 3)."""
        with self._writing():
            g = self.frames.create_group(f"{self.nframes:06d}")
            g.attrs["step"] = int(step)
            g.attrs["time"] = float(time)
            meta = {}
            for name, a in fields.items():
                a = np.asarray(a)
                if name in ("x", "v") and a.ndim == 2:
                    a = _pad3(a)
                g.create_dataset(name, data=a, compression="gzip", compression_opts=1)
                meta[name] = a.shape
        self.frame_meta.append((g.name, step, time, meta))
        self.nframes += 1

    def add_group(self, name: str, data: dict, attrs: dict | None = None) -> None:
        with self._writing():
            g = self.f.require_group(name)
            for k, a in data.items():
                g.create_dataset(k, data=np.asarray(a))
            for k, a in (attrs or {}).items():
                g.attrs[k] = a

    def close(self) -> None:
        import h5py

        with self._writing():
            self.f.flush()  # a failed write of the cache is raised here, not lost in close()
            self.f.close()
            with h5py.File(self._tmp, "r") as f:  # read back: the file is whole
                if len(f["frames"]) != self.nframes:
                    raise OSError(f"{self._tmp}: {len(f['frames'])} frames read back, {self.nframes} written")
            os.replace(self._tmp, self.path)
        write_xdmf(self.path.with_suffix(".xdmf"), self.path.name, self.frame_meta)

    def abort(self) -> None:
        try:
            if self.f is not None:
                self.f.close()
        except Exception:  # noqa: BLE001 - the file is removed below whatever state it is in
            pass
        finally:
            try:
                self._tmp.unlink(missing_ok=True)
            except OSError:
                pass


def write_xdmf(path, h5name: str, frames) -> None:
    """An XDMF 3 temporal collection of polyvertex grids that ParaView opens."""
    out = ['<?xml version="1.0" ?>', '<Xdmf Version="3.0">', "<Domain>",
           '<Grid Name="particles" GridType="Collection" CollectionType="Temporal">']
    for gname, step, time, meta in frames:
        n = meta["x"][0]
        out.append(f'<Grid Name="step{step}" GridType="Uniform">')
        out.append(f'<Time Value="{time:.9g}"/>')
        out.append(f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>')
        out.append('<Geometry GeometryType="XYZ">')
        out.append(f'<DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" Format="HDF">'
                   f"{h5name}:{gname}/x</DataItem></Geometry>")
        for name, shape in meta.items():
            if name == "x":
                continue
            if len(shape) == 1:
                kind, dims = "Scalar", f"{shape[0]}"
            elif shape[1] == 3:
                kind, dims = "Vector", f"{shape[0]} 3"
            else:
                kind, dims = "Matrix", f"{shape[0]} {shape[1]}"
            ntype = "Int" if name == "itype" else "Float"
            prec = "4" if name == "itype" else "8"
            out.append(f'<Attribute Name="{name}" AttributeType="{kind}" Center="Node">'
                       f'<DataItem Dimensions="{dims}" NumberType="{ntype}" Precision="{prec}" '
                       f'Format="HDF">{h5name}:{gname}/{name}</DataItem></Attribute>')
        out.append("</Grid>")
    out += ["</Grid>", "</Domain>", "</Xdmf>"]
    write_text(path, "\n".join(out) + "\n")
