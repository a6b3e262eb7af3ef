"""Fluid runs with the Liu & Liu book physics: configuration, state, stepping.

A :class:`FluidConfig` holds every switch of the book's ``param.inc`` (and the
constants the book hard-wires) as a run-time value; :class:`FluidState` holds
the particle arrays (float64, Fortran order, owned here and advanced in place
by the core); :func:`advance` runs the core in chunks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .. import core

#: the fluid's parameters as the core defines them (names, kinds, defaults, rules)
PARAMS = core.params("fluid")
PARAM_NAMES = tuple(p.name for p in PARAMS)


class _FluidConfigMethods:
    def validate(self) -> None:
        """Raise ValueError naming the key and what is allowed: the core's check of every
        parameter (fortran/book/sph_fluid_params.f90), and dim and its use by nsym."""
        if self.dim not in (1, 2, 3):
            raise ValueError(f"dim = {self.dim!r}: allowed values are (1, 2, 3)")
        if self.nsym and self.dim != 1:
            raise ValueError(f"nsym = {self.nsym}: the symmetry terms need dim = 1")
        for p in PARAMS:
            core.check_param("fluid", p.name, getattr(self, p.name))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Switches and constants of a fluid run (the names of the book's param.inc, and the constants
#: the book hard-wires): dim, then the core's parameters (fortran/book/sph_fluid_params.f90: names,
#: kinds, defaults and allowed values; the same in an erosion-sph deck's &fluid group).
FluidConfig = core.config_class(
    "FluidConfig", "fluid", 1, _FluidConfigMethods, __name__,
    f"Switches and constants of a fluid run: dim, then the core's parameters ({', '.join(PARAM_NAMES)}); "
    "names, defaults and allowed values: fortran/book/sph_fluid_params.f90.")


@dataclass
class FluidState:
    """Particle arrays of a fluid run; n = real + virtual particles.

    Positions and velocities have shape (dim, n) in Fortran order, as the core
    (and the book) store them. Rates dvx, du, drho, av persist between steps:
    the leapfrog uses the previous step's rates.
    """

    x: np.ndarray
    v: np.ndarray
    mass: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    u: np.ndarray
    h: np.ndarray
    itype: np.ndarray
    c: np.ndarray = field(default=None)
    dvx: np.ndarray = field(default=None)
    du: np.ndarray = field(default=None)
    drho: np.ndarray = field(default=None)
    av: np.ndarray = field(default=None)
    step: int = 0
    time: float = 0.0

    def __post_init__(self):
        dim, n = np.shape(self.x)
        self.x = core.convert(self.x)
        self.v = core.convert(self.v)
        for name in ("mass", "rho", "p", "u", "h"):
            setattr(self, name, core.convert(np.asarray(getattr(self, name), dtype=np.float64)))
        self.itype = np.ascontiguousarray(self.itype, dtype=np.intc)
        self.c = core.state_array(n) if self.c is None else core.convert(self.c)
        self.dvx = core.state_array((dim, n)) if self.dvx is None else core.convert(self.dvx)
        self.du = core.state_array(n) if self.du is None else core.convert(self.du)
        self.drho = core.state_array(n) if self.drho is None else core.convert(self.drho)
        self.av = core.state_array((dim, n)) if self.av is None else core.convert(self.av)
        for name in ("v", "dvx", "av"):
            core.require(name, getattr(self, name), (dim, n))
        for name in ("mass", "rho", "p", "u", "h", "c", "du", "drho"):
            core.require(name, getattr(self, name), (n,))

    @property
    def dim(self) -> int:
        return self.x.shape[0]

    @property
    def n(self) -> int:
        return self.x.shape[1]

    @property
    def real(self) -> np.ndarray:
        """Mask of the real (moving) particles."""
        return self.itype > 0

    def copy(self) -> "FluidState":
        return dataclasses.replace(self, **{f.name: np.copy(getattr(self, f.name), order="F")
                                            for f in dataclasses.fields(self)
                                            if isinstance(getattr(self, f.name), np.ndarray)})


def advance(cfg: FluidConfig, state: FluidState, dt: float, nsteps: int) -> None:
    """Advance the state nsteps leapfrog steps of dt in place (one core call)."""
    cfg.validate()
    if nsteps < 0:
        raise ValueError(f"nsteps = {nsteps}: must be >= 0")
    s = state
    dim, n = s.x.shape
    if cfg.dim != dim:
        raise ValueError(f"dim = {cfg.dim} in the configuration but the positions have dim {dim}")
    # Cheap checks that every array can be updated in place (no silent copies).
    for name in ("x", "v", "dvx", "av"):
        core.require(name, getattr(s, name), (dim, n))
    for name in ("mass", "rho", "p", "u", "c", "h", "du", "drho"):
        core.require(name, getattr(s, name), (n,))
    core.require("itype", s.itype, (n,), dtype=np.intc)
    istep, ierr, msg = core._core.api_fluid_advance(
        s.x, s.v, s.mass, s.rho, s.p, s.u, s.c, s.h, s.itype, s.dvx, s.du, s.drho, s.av,
        int(s.step), int(nsteps), float(dt), cfg.values())
    done = int(istep) - s.step
    s.step = int(istep)
    s.time += done * dt
    core.check(ierr, msg)
