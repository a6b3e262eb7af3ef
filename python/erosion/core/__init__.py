"""The boundary to the Fortran core (``erosion._core``).

Conventions (kept by every caller):

* State arrays are owned by Python: float64, Fortran order, allocated once
  and updated in place by the core. :func:`state_array` makes them; a wrong
  dtype or order is refused with :class:`CoreArrayError` rather than copied
  silently (f2py would copy an ``intent(in)`` array and refuse an
  ``intent(inout)`` one with an obscure message).
* Every core routine returns a status code and a message; a non-zero code
  raises :class:`CoreError` (or a subclass) carrying that message.
* The long-running routines release the GIL, so a Python thread can show
  progress while the core computes.
* Importing this module loads nothing compiled: the extension, and with it
  libgomp, is loaded by the first call into the core (:func:`extension`), right
  after :func:`erosion.core.ompenv.choose` has set libgomp's variables.
"""

from __future__ import annotations

import importlib
import os
import sys
import threading
from dataclasses import dataclass

import numpy as np

from . import ompenv

_EXTENSION = "erosion._core"
_loading = threading.Lock()


def extension():
    """The compiled core, :mod:`erosion._core`. The first call chooses libgomp's variables from the
    machine's load (:func:`erosion.core.ompenv.choose`: libgomp reads them once, when it is loaded
    with the extension) and then loads it; later calls return it."""
    global _core
    with _loading:
        mod = sys.modules.get(_EXTENSION)
        if mod is None:
            if ompenv.choice is None:
                ompenv.choose()
            mod = importlib.import_module(_EXTENSION)
        _core = mod
    return mod


class _NotLoaded:
    """Stands for the extension until its first use, which loads it (:func:`extension`) and puts
    the module itself in its place; ``core._core.api_x`` works before and after."""

    def __getattr__(self, name):
        return getattr(extension(), name)

    def __repr__(self):
        return f"<{_EXTENSION}, loaded at its first use>"


_core = _NotLoaded()

#: Status codes of fortran/base/sph_status.f90.
OK, ERR_INPUT, ERR_SIZE, ERR_NONFINITE, ERR_RUNAWAY, ERR_IO, ERR_ALLOC = range(7)


class CoreError(RuntimeError):
    """An error reported by the Fortran core (code and message)."""

    def __init__(self, code: int, message: str):
        self.code = int(code)
        self.message = message
        super().__init__(message)


class CoreInputError(CoreError, ValueError):
    """The core refused an input value."""


class CoreNonFiniteError(CoreError, FloatingPointError):
    """A NaN or Inf appeared in the state; the message names the step and the particle."""


class CoreArrayError(TypeError):
    """An array handed to the core has the wrong dtype, order or shape."""


def _message(raw) -> str:
    if isinstance(raw, (bytes, np.bytes_)):
        raw = raw.decode("ascii", "replace")
    elif isinstance(raw, np.ndarray):
        raw = raw.tobytes().decode("ascii", "replace")
    return str(raw).strip().rstrip("\x00").strip()


def check(ierr: int, errmsg) -> None:
    """Raise the exception matching a core status code (no-op for 0)."""
    if int(ierr) == OK:
        return
    msg = _message(errmsg) or f"core error {int(ierr)}"
    if ierr == ERR_INPUT:
        raise CoreInputError(ierr, msg)
    if ierr == ERR_NONFINITE:
        raise CoreNonFiniteError(ierr, msg)
    raise CoreError(ierr, msg)


def state_array(shape, fill: float = 0.0) -> np.ndarray:
    """A float64 Fortran-ordered array for the core's state."""
    return np.full(shape, fill, dtype=np.float64, order="F")


def require(name: str, a, shape=None, dtype=np.float64) -> np.ndarray:
    """Check that ``a`` can be passed to the core in place (no copy).

    Raises CoreArrayError naming ``name`` when the dtype, memory order or
    shape is wrong. Use :func:`convert` once, outside the hot path, to fix it.
    """
    if not isinstance(a, np.ndarray):
        raise CoreArrayError(f"{name}: expected a numpy array, got {type(a).__name__}")
    if a.dtype != dtype:
        raise CoreArrayError(f"{name}: dtype must be {np.dtype(dtype).name}, got {a.dtype.name} "
                             "(convert it once with erosion.core.convert)")
    if a.ndim > 1 and not a.flags.f_contiguous:
        raise CoreArrayError(f"{name}: must be Fortran-ordered (order='F'); got a C-ordered or "
                             "strided array (convert it once with erosion.core.convert)")
    if a.ndim <= 1 and not a.flags.contiguous:
        raise CoreArrayError(f"{name}: must be contiguous")
    if shape is not None and tuple(a.shape) != tuple(shape):
        raise CoreArrayError(f"{name}: shape must be {tuple(shape)}, got {a.shape}")
    return a


def convert(a, dtype=np.float64) -> np.ndarray:
    """One explicit conversion to what the core needs (a copy only if required)."""
    return np.require(a, dtype=dtype, requirements=["F", "A", "W"])


def threads() -> int:
    """OpenMP threads the core uses (OMP_NUM_THREADS, or set_threads)."""
    return int(_core.api_threads())


def set_threads(n: int) -> None:
    """Set the number of OpenMP threads of the core."""
    ierr, msg = _core.api_set_threads(int(n))
    check(ierr, msg)


STEP_PHASES = ("predict", "neighbours", "forces", "time_step", "contact", "correct", "body")


def step_timers(reset: bool = False) -> dict:
    """Wall seconds spent in each phase of the solid step (``STEP_PHASES``) in this
    process since the last reset: the benchmarks' breakdown of a run. ``reset``: set
    the totals to zero after reading them. The totals are shared by every solid step
    of the process, so steps run at the same time in threads of one process mix theirs."""
    t = _core.api_step_timers(int(bool(reset)))
    return {name: float(v) for name, v in zip(STEP_PHASES, t)}


def neighbour_skin(fraction: float | None = None) -> float:
    """The Verlet skin of the cell-list pair lists (the solid's, and the fluid's with
    nnps = 2) as a fraction of max(h) (default 0.1); with an argument, set it first
    (0 rebuilds the pair list at every evaluation). The rates do not depend on it:
    pairs beyond the kernel support add zeros. The fluid's direct search (nnps = 1,
    the book's) is done at every step."""
    cur, ierr, msg = _core.api_neighbour_skin(float(fraction or 0.0), int(fraction is not None))
    check(ierr, msg)
    return float(cur)


def kernel(skf: int, dim: int, r, h: float):
    """Kernel W(r, h) and dW/dr (skf 1 cubic spline, 2 Gauss, 3 quintic)."""
    r = np.ascontiguousarray(r, dtype=np.float64)
    w, dwdr, ierr, msg = _core.api_kernel(int(skf), int(dim), r, float(h))
    check(ierr, msg)
    return w, dwdr


def neighbour_pairs(x, h, kappa: float, method: str = "cells"):
    """All pairs i < j (0-based) with |x_i - x_j| < kappa (h_i + h_j)/2.

    x has shape (dim, n); method is "cells" (cell linked list) or "direct".
    Returns an (npairs, 2) int array sorted by i then j.
    """
    x = convert(np.atleast_2d(x))
    h = np.ascontiguousarray(h, dtype=np.float64)
    nnps = {"direct": 1, "cells": 2}.get(method)
    if nnps is None:
        raise ValueError(f"method must be 'direct' or 'cells', got {method!r}")
    cap = max(16, 8 * h.size)
    for _ in range(3):
        npairs, pi, pj, ierr, msg = _core.api_neighbours(nnps, x, h, float(kappa), cap)
        if ierr == ERR_SIZE and npairs > cap:
            cap = int(npairs)
            continue
        check(ierr, msg)
        return np.stack([pi[:npairs] - 1, pj[:npairs] - 1], axis=1)
    raise CoreError(ERR_SIZE, "neighbour search: pair capacity kept growing")


def config_class(name: str, which: str, dim: int, methods: type, module: str, doc: str) -> type:
    """The configuration dataclass of the core's table ``which``: ``dim`` (default ``dim``;
    the core takes it from the arrays) and one field per parameter, with its kind and
    default, in the table's order; the methods of ``methods``, and ``values()``: the
    parameters as the core's advance routine takes them (one float each, in that order).
    A parameter added to the table is a field here without an edit."""
    import dataclasses

    table = params(which)
    names = tuple(p.name for p in table)

    def values(self) -> np.ndarray:
        return np.array([float(getattr(self, n)) for n in names])

    fields = [("dim", int, dataclasses.field(default=dim))]
    fields += [(p.name, p.kind, dataclasses.field(default=p.default)) for p in table]
    cls = dataclasses.make_dataclass(name, fields, bases=(methods,), namespace={"values": values})
    cls.__module__, cls.__doc__ = module, doc
    return cls


def names(which: str) -> tuple:
    """The names the core gives the slots of one of its records, in the core's order:
    ``"history"`` (the columns of the per-step history), ``"body"`` (the slots of the
    rigid body's state vector) or ``"frame"`` (the per-node columns of erosion-sph's
    frame files), all three defined in fortran/solid/sph_records.f90; or ``"contact"``, the
    contact laws (models 1, 2, ...; fortran/contact/sph_contact.f90). Python indexes these
    records by these names only."""
    raw, ierr, msg = _core.api_names(str(which))
    check(ierr, msg)
    return tuple(_message(raw).split())


@dataclass(frozen=True)
class Param:
    """One parameter of a table of the core (fortran/solid/sph_solid_params.f90, sph_fluid_params.f90)."""

    name: str
    kind: type          # float, int or bool
    default: object
    lo: float
    hi: float
    rule: str           # which ends of [lo, hi] are allowed: "[]", "(]", "[)" or "()"
    words: str          # the rule in words ("in (0, 1]")
    choices: tuple = ()  # a switch: the names of its values lo, lo + 1, ...

    def codes(self) -> dict:
        """A switch's value names -> the numbers the core takes ({"elastic": 0, ...})."""
        return {name: int(self.lo) + k for k, name in enumerate(self.choices)}


_KINDS = {1: float, 2: int, 3: bool}


def params(which: str) -> tuple:
    """The parameters of one of the core's tables, ``"solid"`` or ``"fluid"``: names, kinds,
    defaults and rules (one :class:`Param` each, in the order of the table)."""
    out = []
    i = 1
    while True:
        name, kind, default, lo, hi, rule, words, choices, found, ierr, msg = _core.api_param_info(str(which), i)
        check(ierr, msg)
        if not found:
            return tuple(out)
        typ = _KINDS[int(kind)]
        out.append(Param(_message(name), typ, typ(default), float(lo), float(hi), _message(rule), _message(words),
                         tuple(_message(choices).split())))
        i += 1


def solid_params() -> tuple:
    """The solid's parameters (:func:`params` of ``"solid"``)."""
    return params("solid")


def check_param(which: str, key: str, value) -> None:
    """The core's check of one parameter of table ``which`` by name: CoreInputError naming the
    key for an unknown key or a value its rule refuses."""
    ierr, msg = _core.api_param_check(str(which), str(key), float(value))
    check(ierr, msg)


def check_solid_param(key: str, value) -> None:
    """:func:`check_param` of the solid's table."""
    check_param("solid", key, value)


def env_threads() -> int | None:
    """The OMP_NUM_THREADS setting, if any."""
    v = os.environ.get("OMP_NUM_THREADS")
    try:
        return int(v) if v else None
    except ValueError:
        return None
