"""The rigid particle's motion in 3D: its state (:class:`RigidState`), one time step
(:func:`step`) and the analytic period of the torque-free asymmetric top
(:func:`torque_free_period`).

Pure Python and numpy, SI units; the first part of a future 3D model, used by nothing of
the 2D plane-strain model yet.

Conventions:

* The body frame is the principal frame of the particle, with the origin at its centre of
  mass: the inertia tensor there is ``diag(I1, I2, I3)`` (``RigidState.inertia``,
  kg m^2). For a mesh, erosion.geometry.polyhedron gives the principal moments and
  axes (:func:`from_mass_properties` builds the state from them).
* The orientation is a unit quaternion ``q = (w, x, y, z)``, scalar first, that turns
  body-frame vectors into world-frame ones: ``r_world = R(q) r_body + position``.
  Products ``a * b`` are Hamilton's; ``R(a * b) = R(a) R(b)``.
* The angular momentum about the centre of mass is stored in the body frame, ``L``
  [kg m^2/s]; the body angular velocity is ``omega = L / I`` (componentwise), the world
  angular momentum ``R(q) L``. Force and torque are given in the world frame.

The step. Euler's equations in the body frame, ``dL/dt = L x omega + R^T torque``,
``dR/dt = R [omega]_x``, are advanced with a half-kick splitting (Strang): a half kick of
the force and the torque, the torque-free motion over the whole step, a second half kick
with the new orientation. The torque-free part is the implicit midpoint rule on Euler's
equations,

    L1 = L0 + h (Lm x omega_m),   Lm = (L0 + L1) / 2,   omega_m = Lm / I,

which is the Cayley transform ``L1 = cay(-h omega_m) L0``, ``cay(W) = (E - [W]_x/2)^-1
(E + [W]_x/2)`` (multiply out ``(E + h [omega_m]_x / 2) L1 = (E - h [omega_m]_x / 2) L0``).
The orientation is turned by the same Cayley rotation, ``R1 = R0 cay(h omega_m)``, whose
quaternion is ``(1, h omega_m / 2) / sqrt(1 + h^2 |omega_m|^2 / 4)`` (axis omega_m, angle
``2 atan(h |omega_m| / 2)``). Then, exactly in exact arithmetic and to round-off here
(the energy: to the tolerance of the iteration below, which is round-off):

* ``|L|`` is kept: L1 is a rotation of L0 (it is computed as one);
* the energy ``L . omega / 2`` is kept: ``E1 - E0 = (L1 - L0) . omega_m`` and
  ``L1 - L0 = h Lm x omega_m`` is normal to omega_m;
* the world angular momentum is kept: ``R1 L1 = R0 cay(h omega_m) cay(-h omega_m) L0 =
  R0 L0``;
* the quaternion stays of unit length up to round-off: a product of unit quaternions.
  The steps here do not renormalise it; the tests measure its drift (docs/three-dimensions.md).

The first two are the general property of the midpoint rule, which keeps every quadratic
invariant of an ODE (Hairer, Lubich & Wanner, Geometric Numerical Integration, 2nd ed.,
2006, section IV.2); Austin, Krishnaprasad & Wang (1993, J. Comput. Phys. 107, 105) study
the midpoint rule on the rigid body's Lie-Poisson (Euler) equations, with a
reconstruction of the orientation. The derivations above are this module's own, and
tests/unit/test_rigid3d.py measures each property. The step, kicks included, is symmetric
(the step with -h from its end returns to its start), so of second order; the implicit equation is solved by
fixed-point iteration from an explicit predictor until the update is below 4 machine
epsilons of |L| (or stops decreasing below 1e-13 |L|), which converges for ``h |omega|``
well below 1 (:class:`ValueError` otherwise). The half kicks make a constant force give the
exact parabola, and a constant torque about a principal axis of a body at rest the exact
``omega = torque t / I``.

The period: Landau & Lifshitz, Mechanics, section 37: for I1 < I2 < I3, energy E and
``M^2 = |L|^2``, the components of omega are Jacobi elliptic functions of
``tau = t sqrt((I3 - I2)(M^2 - 2 E I1) / (I1 I2 I3))`` with the parameter
``k^2 = (I2 - I1)(2 E I3 - M^2) / ((I3 - I2)(M^2 - 2 E I1))`` when ``M^2 > 2 E I2`` (1 and
3 exchanged when ``M^2 < 2 E I2``): omega_2 goes as sn (period 4 K(k) in tau), omega_1 and
omega_3 as cn and dn (dn and cn in the second case); the motion repeats after 4 K(k) in
tau. The period is computed with ``1 - k^2 = (I3 - I1) |M^2 - 2 E I2| / ((I3 - I2)
(M^2 - 2 E I1))`` (first case) and the differences of E and M^2 as sums of terms of one
sign, so that it keeps its digits near the separatrix ``M^2 = 2 E I2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ellipkm1

_EPS = np.finfo(float).eps
_MAX_ITER = 100


# --------------------------------------------------------------------------
# quaternions (scalar first) on Python floats


def _qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def _rotate(q, v):
    """R(q) v: v + 2 w (u x v) + 2 u x (u x v) with q = (w, u), unit."""
    w, x, y, z = q
    vx, vy, vz = v
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz, vz + w * tz + x * ty - y * tx)


def _rotate_back(q, v):
    """R(q)^T v."""
    return _rotate((q[0], -q[1], -q[2], -q[3]), v)


def quaternion_multiply(a, b):
    """Hamilton product ``a * b`` of quaternions (w, x, y, z): ``R(a * b) = R(a) R(b)``."""
    return np.array(_qmul(tuple(map(float, a)), tuple(map(float, b))))


def rotation_matrix(q):
    """The body-to-world rotation matrix R(q) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(c) for c in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_matrix(r):
    """The unit quaternion (w, x, y, z), w >= 0, of a proper rotation matrix (Shepperd's
    choice of the largest of 1 + trace and the diagonal, for accuracy)."""
    r = np.asarray(r, dtype=float)
    if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-10) or np.linalg.det(r) < 0:
        raise ValueError("a rotation must be a proper orthogonal 3 x 3 matrix")
    t = np.trace(r)
    k = int(np.argmax([t, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [s / 4, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[m, m])
        q = [0.0] * 4
        q[0] = (r[m, j] - r[j, m]) / s
        q[1 + i] = s / 4
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + m] = (r[m, i] + r[i, m]) / s
    q = np.array(q)
    return -q if q[0] < 0 else q


# --------------------------------------------------------------------------
# the state


def _vec3(name, value):
    v = np.array(np.broadcast_to(np.asarray(value, dtype=float), (3,)))
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class RigidState:
    """The state of a rigid body in 3D (SI units; the module's conventions).

    position, velocity (3,): the centre of mass in the world frame [m, m/s];
    orientation (4,): unit quaternion (w, x, y, z), body to world (normalised here; more
    than 1e-6 off unit length is an error); angular_momentum (3,):
    about the centre of mass, body frame [kg m^2/s]; inertia (3,): principal moments
    [kg m^2]; mass [kg]; time [s].
    """

    position: np.ndarray
    velocity: np.ndarray
    orientation: np.ndarray
    angular_momentum: np.ndarray
    inertia: np.ndarray
    mass: float
    time: float = 0.0

    def __post_init__(self):
        set_ = object.__setattr__
        for name in ("position", "velocity", "angular_momentum"):
            set_(self, name, _vec3(name, getattr(self, name)))
        inertia = _vec3("inertia", self.inertia)
        if np.any(inertia <= 0):
            raise ValueError(f"inertia must be positive, got {inertia.tolist()}")
        for k in range(3):  # a real body: each moment at most the sum of the other two
            if inertia[k] > (inertia.sum() - inertia[k]) * (1 + 1e-12):
                raise ValueError(f"inertia {inertia.tolist()}: moment {k} exceeds the sum of the other two")
        set_(self, "inertia", inertia)
        mass = float(self.mass)
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be finite and positive, got {self.mass!r}")
        set_(self, "mass", mass)
        q = np.asarray(self.orientation, dtype=float)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1.0) > 1e-6:
            raise ValueError(f"orientation must be a unit quaternion (w, x, y, z), got {self.orientation!r}")
        set_(self, "orientation", q / np.linalg.norm(q))
        set_(self, "time", float(self.time))

    @classmethod
    def _unchecked(cls, position, velocity, orientation, angular_momentum, inertia, mass, time):
        obj = object.__new__(cls)
        set_ = object.__setattr__
        set_(obj, "position", np.array(position))
        set_(obj, "velocity", np.array(velocity))
        set_(obj, "orientation", np.array(orientation))
        set_(obj, "angular_momentum", np.array(angular_momentum))
        set_(obj, "inertia", inertia)
        set_(obj, "mass", mass)
        set_(obj, "time", time)
        return obj

    @property
    def rotation(self):
        """R(q), body to world (3, 3)."""
        return rotation_matrix(self.orientation)

    @property
    def omega_body(self):
        """Angular velocity in the body frame, L / I [rad/s]."""
        return self.angular_momentum / self.inertia

    @property
    def omega_world(self):
        """Angular velocity in the world frame [rad/s]."""
        return self.rotation @ self.omega_body

    @property
    def angular_momentum_world(self):
        """Angular momentum about the centre of mass in the world frame [kg m^2/s]."""
        return self.rotation @ self.angular_momentum

    @property
    def rotational_energy(self):
        """0.5 L . I^-1 L [J]."""
        return 0.5 * float(np.sum(self.angular_momentum**2 / self.inertia))

    @property
    def kinetic_energy(self):
        """Translational plus rotational kinetic energy [J]."""
        return 0.5 * self.mass * float(self.velocity @ self.velocity) + self.rotational_energy


def from_mass_properties(props, *, position=None, velocity=(0.0, 0.0, 0.0), rotation=None,
                         omega_world=(0.0, 0.0, 0.0)):
    """The state of a particle from its mass properties (erosion.geometry.polyhedron's
    :class:`RigidMassProperties`: mass, principal moments and axes in the mesh's frame).

    ``rotation`` (3, 3) turns the mesh's frame into the world frame (default: none), so
    body to world is ``rotation @ props.principal_axes``; ``position`` defaults to the
    centre of mass carried by the same rotation about the mesh's origin;
    ``omega_world`` is the angular velocity in the world frame [rad/s].
    """
    rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    body_to_world = rot @ np.asarray(props.principal_axes, dtype=float)
    q = quaternion_from_matrix(body_to_world)
    pos = rot @ np.asarray(props.centre_of_mass, dtype=float) if position is None else position
    inertia = np.asarray(props.principal_moments, dtype=float)
    omega_b = body_to_world.T @ _vec3("omega_world", omega_world)
    return RigidState(position=pos, velocity=velocity, orientation=q, angular_momentum=inertia * omega_b,
                      inertia=inertia, mass=props.mass)


# --------------------------------------------------------------------------
# the step


def _free_rotation(q, L, inv_i, h):
    """The torque-free step of the orientation and the body angular momentum (module
    docstring): the implicit midpoint rule solved by fixed-point iteration, then L0 and q
    turned by the same Cayley rotation."""
    l0x, l0y, l0z = L
    ax, ay, az = inv_i
    scale = math.sqrt(l0x * l0x + l0y * l0y + l0z * l0z)
    if scale == 0.0:
        return q, L
    # explicit predictor L1 = L0 + h L0 x omega0
    wx, wy, wz = l0x * ax, l0y * ay, l0z * az
    l1 = (l0x + h * (l0y * wz - l0z * wy), l0y + h * (l0z * wx - l0x * wz), l0z + h * (l0x * wy - l0y * wx))
    last, converged = math.inf, False
    for _ in range(_MAX_ITER):
        mx, my, mz = 0.5 * (l0x + l1[0]), 0.5 * (l0y + l1[1]), 0.5 * (l0z + l1[2])
        wx, wy, wz = mx * ax, my * ay, mz * az
        new = (l0x + h * (my * wz - mz * wy), l0y + h * (mz * wx - mx * wz), l0z + h * (mx * wy - my * wx))
        change = math.hypot(new[0] - l1[0], new[1] - l1[1], new[2] - l1[2])
        l1 = new
        if not change < 1e3 * scale:  # diverging
            break
        if change <= 4.0 * _EPS * scale or (change >= last and change <= 1e-13 * scale):
            converged = True
            break
        last = change
    if not converged:
        w0 = math.hypot(l0x * ax, l0y * ay, l0z * az)
        raise ValueError(f"the rigid body's step did not converge: dt * |omega| = {h * w0:.3g} is too large "
                         f"for its fixed-point iteration (keep it well below 1)")
    mx, my, mz = 0.5 * (l0x + l1[0]), 0.5 * (l0y + l1[1]), 0.5 * (l0z + l1[2])
    hx, hy, hz = 0.5 * h * mx * ax, 0.5 * h * my * ay, 0.5 * h * mz * az
    n = math.sqrt(1.0 + hx * hx + hy * hy + hz * hz)
    dq = (1.0 / n, hx / n, hy / n, hz / n)  # cay(h omega_m)
    return _qmul(q, dq), _rotate_back(dq, L)


def step(state, dt, force=0.0, torque_world=0.0):
    """Advance ``state`` (:class:`RigidState`) by ``dt`` [s] under a ``force`` [N] and a
    ``torque_world`` [N m] about the centre of mass (world frame), both constant over the
    step; returns the new state (the module docstring gives the scheme)."""
    h = float(dt)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"dt must be finite and positive, got {dt!r}")
    m = state.mass
    f = np.broadcast_to(np.asarray(force, dtype=float), (3,))
    tau = tuple(np.broadcast_to(np.asarray(torque_world, dtype=float), (3,)).tolist())
    v = state.velocity + (0.5 * h / m) * f
    x = state.position + h * v
    v = v + (0.5 * h / m) * f
    q = tuple(state.orientation.tolist())
    L = tuple(state.angular_momentum.tolist())
    inv_i = tuple((1.0 / state.inertia).tolist())
    torqued = any(tau)
    if torqued:
        kick = _rotate_back(q, tau)
        L = tuple(li + 0.5 * h * ki for li, ki in zip(L, kick))
    q, L = _free_rotation(q, L, inv_i, h)
    if torqued:
        kick = _rotate_back(q, tau)
        L = tuple(li + 0.5 * h * ki for li, ki in zip(L, kick))
    return RigidState._unchecked(x, v, q, L, state.inertia, m, state.time + h)


# --------------------------------------------------------------------------
# the analytic period


def torque_free_period(inertia, angular_momentum):
    """The period [s] of the torque-free motion seen in the body frame (of omega and of
    the body-frame L; Landau & Lifshitz, Mechanics, section 37; the module docstring).

    ``inertia``: the principal moments (3,), in any order; ``angular_momentum``: the
    body-frame L (3,) in the same order. The motion of omega repeats after this time;
    omega's component on the middle axis changes sign twice in it (every half period). Both
    cases, ``M^2 > 2 E I2`` (L circles the axis of the largest moment) and
    ``M^2 < 2 E I2`` (the smallest); on the separatrix ``M^2 = 2 E I2`` and for a sphere
    the period is infinite (``math.inf``). Two equal moments give the precession period of
    the symmetric top.
    """
    i = _vec3("inertia", inertia)
    L = _vec3("angular_momentum", angular_momentum)
    if np.any(i <= 0):
        raise ValueError(f"inertia must be positive, got {i.tolist()}")
    order = np.argsort(i, kind="stable")
    i1, i2, i3 = (float(x) for x in i[order])
    l1, l2, l3 = (float(x) ** 2 for x in L[order])
    # M^2 - 2 E I2, M^2 - 2 E I1 and 2 E I3 - M^2 as sums of terms of one sign (no cancellation)
    d = l3 * (i3 - i2) / i3 - l1 * (i2 - i1) / i1
    u = l2 * (i2 - i1) / i2 + l3 * (i3 - i1) / i3
    w = l1 * (i3 - i1) / i1 + l2 * (i3 - i2) / i2
    if d == 0.0:  # the separatrix, a steady rotation with two equal moments, or a sphere
        return math.inf
    a = (i3 - i2) * u if d > 0 else (i2 - i1) * w  # the second case: 1 and 3 exchanged
    # 1 - k^2 = (I3 - I1) |d| / a in either case; ellipkm1(p) = K(1 - p) keeps its digits near
    # the separatrix, where k -> 1
    return 4.0 * float(ellipkm1((i3 - i1) * abs(d) / a)) * math.sqrt(i1 * i2 * i3 / a)
