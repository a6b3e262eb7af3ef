"""Elastic-plastic solid runs: configuration, state, rigid body, stepping.

The state arrays are owned here (float64, Fortran order) and advanced in
place by the core (fortran/solid/sph_solid*.f90, sph_contact.f90). Stress is
stored as tau (4, n): the deviatoric xx, yy, xy, zz components (plane strain
carries tau_zz = -(tau_xx + tau_yy)).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .. import core
from . import materials
from ..core import sharing

DAMAGE_KEYS = ("jc_d1", "jc_d2", "jc_d3", "jc_d4", "jc_d5")
class Slots:
    """The positions of a core record's named slots, read from the core
    (fortran/solid/sph_records.f90): ``HIST.contacts`` is the history column named
    "contacts", ``BODY.theta`` the body-state slot named "theta"."""

    def __init__(self, names):
        self.names = tuple(names)
        for k, name in enumerate(self.names):
            setattr(self, name, k)

    def __len__(self):
        return len(self.names)

    def __repr__(self):
        return f"Slots({', '.join(self.names)})"


#: the per-step history's columns, the body state's slots, the frame file's per-node columns
HIST_NAMES, BODY_NAMES, FRAME_NAMES = core.names("history"), core.names("body"), core.names("frame")
HIST, BODY, FRAME = Slots(HIST_NAMES), Slots(BODY_NAMES), Slots(FRAME_NAMES)

#: the solid's parameters as the core defines them (names, kinds, defaults, rules)
PARAMS = core.solid_params()
PARAM_NAMES = tuple(p.name for p in PARAMS)
#: the same by name: PARAM["cfl"].default, PARAM["flow_rate"].choices
PARAM = {p.name: p for p in PARAMS}

#: the names of the core's laws -> the numbers it takes (the case files use these names)
KERNEL = PARAM["skf"].codes()          # cubic, gauss, quintic
EOS = PARAM["eos"].codes()             # mie-gruneisen, linear
STRENGTH = PARAM["strength"].codes()   # elastic, johnson-cook, perfectly-plastic
DAMAGE = PARAM["damage"].codes()       # none, johnson-cook
VISC_SWITCH = PARAM["visc_switch"].codes()  # none, balsara
FLOW_RATE = PARAM["flow_rate"].codes()  # previous, implicit
CONTACT = {name: k + 1 for k, name in enumerate(core.names("contact"))}  # radial, paper

#: the parameters SolidConfig.from_material takes from the material library (data/materials.toml;
#: the library's names are the core's), besides eos, strength and beta_tq (its taylor_quinney)
MATERIAL_KEYS = ("rho0", "c0", "s", "gamma0", "shear_modulus", "jc_a", "jc_b", "jc_n", "jc_c", "jc_m", "t_ref",
                 "t_melt", "eps_rate_0", "cv", *DAMAGE_KEYS)


class _SolidConfigMethods:
    @classmethod
    def from_material(cls, name: str, **kw) -> "SolidConfig":
        m = materials.target(name)
        args = {k: float(m[k]) for k in MATERIAL_KEYS if k in m}
        if kw.get("damage", 0) and not all(k in m for k in DAMAGE_KEYS):
            raise ValueError(f"target material {name!r} has no Johnson-Cook failure constants "
                             f"({', '.join(DAMAGE_KEYS)}) in the library: damage is not available for it")
        args["beta_tq"] = float(m.get("taylor_quinney", 0.9))
        args["eos"] = EOS[m.get("eos", "mie-gruneisen")]
        args["strength"] = STRENGTH[m.get("strength", "johnson-cook")]
        args.update(kw)
        return cls(**args)

    @property
    def bulk_modulus(self) -> float:
        return self.rho0 * self.c0**2

    @property
    def longitudinal_speed(self) -> float:
        return float(np.sqrt((self.bulk_modulus + 4.0 * self.shear_modulus / 3.0) / self.rho0))

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Material and numerics of a solid: ``dim`` and the core's parameters
#: (fortran/solid/sph_solid_params.f90: the names, kinds, defaults and allowed values;
#: docs/architecture.md). Built from the core's table, so a parameter added there
#: is a field here without an edit.
SolidConfig = core.config_class(
    "SolidConfig", "solid", 2, _SolidConfigMethods, __name__,
    f"Material and numerics of a solid: dim, then the core's parameters ({', '.join(PARAM_NAMES)}); "
    "names, defaults and allowed values: fortran/solid/sph_solid_params.f90.")


@dataclass
class Body:
    """A rigid polygonal body seen by the core: boundary points and normals in
    the body frame (centroid at the origin), pose and velocity."""

    points: np.ndarray            # (2, nb) body frame
    normals: np.ndarray           # (2, nb) outward unit normals, body frame
    h: float                      # smoothing length of the boundary points
    mass: float
    inertia: float
    mode: int = 1                 # 1 free, 2 prescribed velocity
    chi: float = 0.0
    mu: float = 0.0
    model: int = 1                # contact penetration: 1 radial (default), 2 paper Eq. 8 as printed
    range: float = 1.0            # contact distance as a multiple of h_ik = (h_i + h_k)/2 (1: the paper's)
    state: np.ndarray = field(default=None)  # the slots BODY_NAMES of the core (BODY.xc, BODY.theta, ...)
    corners: np.ndarray = field(default=None)  # (nb,) polygon vertex (1-based) a point lies near, 0: none

    def __post_init__(self):
        self.points = core.convert(np.asarray(self.points, dtype=float))
        self.normals = core.convert(np.asarray(self.normals, dtype=float))
        if self.state is None:
            self.state = np.zeros(len(BODY))
        self.state = np.ascontiguousarray(self.state, dtype=np.float64)
        nb = self.points.shape[1]
        self.corners = (np.zeros(nb, dtype=np.intc) if self.corners is None
                        else np.ascontiguousarray(self.corners, dtype=np.intc))
        if self.corners.shape != (nb,):
            raise ValueError(f"Body.corners: shape {self.corners.shape}, expected ({nb},)")

    @property
    def xc(self):
        return self.state[[BODY.xc, BODY.yc]]

    @property
    def vc(self):
        return self.state[[BODY.vx, BODY.vy]]

    @property
    def theta(self):
        return float(self.state[BODY.theta])

    @property
    def omega(self):
        return float(self.state[BODY.omega])

    def outline_world(self) -> np.ndarray:
        """Boundary points in the world frame, (2, nb) (geometry.pose: the one pose of the particle)."""
        from ..geometry.polygon import pose

        return pose(self.points.T, *body_pose(self.state)).T


def body_pose(bstate) -> tuple:
    """(xc, yc, theta) of a body state vector (the core's slots BODY_NAMES)."""
    return float(bstate[BODY.xc]), float(bstate[BODY.yc]), float(bstate[BODY.theta])


@dataclass
class SolidState:
    """Particle arrays of a solid run (dim, n) / (n) / (4, n), and the clock."""

    x: np.ndarray
    v: np.ndarray
    mass: np.ndarray
    rho: np.ndarray
    h: np.ndarray
    itype: np.ndarray
    e: np.ndarray = None
    p: np.ndarray = None
    c: np.ndarray = None
    tau: np.ndarray = None
    eps_p: np.ndarray = None
    eps_rate: np.ndarray = None
    temp: np.ndarray = None
    dv: np.ndarray = None
    drho: np.ndarray = None
    de: np.ndarray = None
    dtau: np.ndarray = None
    tcon: np.ndarray = None    # (3, n): first, last time of contact (-1: never); deepest penetration / h_ik
    clock: np.ndarray = None   # [steps, time, dt of the last step]
    t_ref: float = 298.0
    damage: np.ndarray = None  # (n,) Johnson-Cook damage D (1: failed); stays 0 without a damage model
    gcor: np.ndarray = None    # (2, n) the pair correction of a graded lattice (erosion.model.consistency); 0: none
    eps_nl: np.ndarray = None  # (n,) the nonlocal plastic strain of the nonlocal damage (damage_length > 0); else 0

    def __post_init__(self):
        dim, n = np.shape(self.x)
        self.x = core.convert(np.asarray(self.x, dtype=float))
        self.v = core.convert(np.asarray(self.v, dtype=float))
        for name in ("mass", "rho", "h"):
            setattr(self, name, core.convert(np.asarray(getattr(self, name), dtype=float)))
        self.itype = np.ascontiguousarray(self.itype, dtype=np.intc)
        defaults = {"e": (n,), "p": (n,), "c": (n,), "tau": (4, n), "eps_p": (n,), "eps_rate": (n,),
                    "dv": (dim, n), "drho": (n,), "de": (n,), "dtau": (4, n), "damage": (n,), "gcor": (2, n),
                    "eps_nl": (n,)}
        for name, shape in defaults.items():
            a = getattr(self, name)
            setattr(self, name, core.state_array(shape) if a is None else core.convert(np.asarray(a, float)))
        if self.temp is None:
            self.temp = core.state_array(n, self.t_ref)
        if self.tcon is None:
            self.tcon = core.state_array((3, n), -1.0)
        if self.clock is None:
            self.clock = np.zeros(3)

    @property
    def dim(self) -> int:
        return self.x.shape[0]

    @property
    def n(self) -> int:
        return self.x.shape[1]

    @property
    def step(self) -> int:
        return int(self.clock[0])

    @property
    def time(self) -> float:
        return float(self.clock[1])

    def arrays(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}

    def copy(self) -> "SolidState":
        return dataclasses.replace(self, **{k: np.array(a, order="F", copy=True) for k, a in self.arrays().items()})

    def von_mises(self) -> np.ndarray:
        t = self.tau
        return np.sqrt(1.5 * (t[0] ** 2 + t[1] ** 2 + t[3] ** 2) + 3.0 * t[2] ** 2)

    def kinetic_energy(self) -> float:
        return float(0.5 * np.sum(self.mass * np.sum(self.v**2, axis=0)))

    def internal_energy(self) -> float:
        return float(np.sum(self.mass * self.e))

    def failed(self) -> np.ndarray:
        """Mask of the failed nodes (damage D >= 1)."""
        return self.damage >= 1.0


_NO_BODY = None


def advance(cfg: SolidConfig, state: SolidState, nsteps: int, body: Body | None = None,
            dt_fixed: float = 0.0, dt_max: float = 1.0, box=None) -> np.ndarray:
    """Advance nsteps steps in place; returns the per-step history (nsteps, len(HIST)), columns HIST_NAMES."""
    s = state
    dim, n = s.x.shape
    if cfg.dim != dim:
        raise ValueError(f"dim = {cfg.dim} in the configuration but the positions have dim {dim}")
    for name in ("x", "v", "dv"):
        core.require(name, getattr(s, name), (dim, n))
    for name in ("mass", "rho", "e", "p", "c", "h", "eps_p", "eps_rate", "temp", "drho", "de", "damage", "eps_nl"):
        core.require(name, getattr(s, name), (n,))
    for name in ("tau", "dtau"):
        core.require(name, getattr(s, name), (4, n))
    core.require("tcon", s.tcon, (3, n))
    core.require("gcor", s.gcor, (2, n))
    core.require("itype", s.itype, (n,), dtype=np.intc)
    if box is None:
        box = (-np.inf, np.inf, -np.inf, np.inf)
    box = np.array([float(b) if np.isfinite(b) else np.sign(b) * 1e300 for b in box])
    if body is None:
        global _NO_BODY
        if _NO_BODY is None:
            _NO_BODY = Body(points=np.zeros((2, 1)), normals=np.zeros((2, 1)), h=0.0, mass=1.0, inertia=1.0,
                            mode=0)
        b, mode = _NO_BODY, 0
    else:
        b, mode = body, int(body.mode)
    with sharing.shared_cores():  # fewer threads while other jobs hold the cores (same result)
        hist, ierr, msg = core._core.api_solid_advance(
            s.x, s.v, s.mass, s.rho, s.e, s.p, s.c, s.h, s.itype, s.tau, s.eps_p, s.eps_rate, s.temp,
            s.dv, s.drho, s.de, s.dtau, s.tcon, s.clock, int(nsteps), float(dt_fixed), float(dt_max), box,
            body_mode=mode, pb=b.points, nbf=b.normals, corner=b.corners, hb=float(b.h), body_mass=float(b.mass),
            body_inertia=float(b.inertia), chi=float(b.chi), mu=float(b.mu), contact_model=int(b.model),
            contact_range=float(b.range),
            bstate=b.state, dmg=s.damage, gcor=s.gcor, enl=s.eps_nl, params=cfg.values(), hcols=len(HIST))
    core.check(ierr, msg)
    return np.asarray(hist).T.copy()


def lattice(x0: float, x1: float, y0: float, y1: float, d: float) -> np.ndarray:
    """Nodes of a square lattice of spacing d filling [x0, x1] x [y0, y1] at cell centres: (2, n)."""
    nx = int(round((x1 - x0) / d))
    ny = int(round((y1 - y0) / d))
    xs = x0 + d * (np.arange(nx) + 0.5)
    ys = y0 + d * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.asfortranarray(np.stack([gx.ravel(), gy.ravel()]))
