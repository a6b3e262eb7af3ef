"""Orientations of the 3D particle spread uniformly over the rotations: random
(:func:`uniform_rotations`) and low-discrepancy (:func:`stratified_rotations`) sets, as
unit quaternions; the rotation angle of each (:func:`rotation_angles`) and its
distribution under the uniform measure (:func:`haar_angle_cdf`).

Pure numpy; the sampling that an erosion curve over 3D orientations needs, as the 2D
sweep stratifies the full turn of one angle. Used by nothing of the 2D model yet.

Conventions:

* A rotation is a unit quaternion ``q = (w, x, y, z)``, scalar first, as in
  erosion.model.rigid3d (``R(q)`` body to world). ``q`` and ``-q`` are the same rotation;
  every set here is returned with ``w >= 0``, the half that rigid3d's
  ``quaternion_from_matrix`` returns.
* Uniform means the Haar measure of SO(3), the one probability measure that no fixed
  rotation, applied before or after, changes. On quaternions it is the uniform (surface)
  measure of the unit sphere S^3, which the products ``g * q`` and ``q * g`` by a unit
  quaternion g leave unchanged (they are orthogonal maps of R^4), so a set uniform on S^3
  gives uniform rotations (q and -q counted as one). Under it the rotation angle
  ``omega = 2 atan2(|(x, y, z)|, |w|)`` in [0, pi] has the density
  ``(1 - cos omega) / pi`` (the CDF ``(omega - sin omega) / pi``), and the image of any
  fixed unit vector is uniform on the unit sphere S^2.

The map from the unit cube to S^3: with ``u1, u2, u3`` in [0, 1),

    q = (sqrt(u1) cos(2 pi u3), sqrt(1 - u1) sin(2 pi u2), sqrt(1 - u1) cos(2 pi u2),
         sqrt(u1) sin(2 pi u3)),

S^3 as the two circles ``x^2 + y^2 = 1 - u1`` and ``w^2 + z^2 = u1``; the surface measure
is ``du1 du2 du3`` times a constant, so uniform points of the cube become uniform
rotations (Shoemake, "Uniform random rotations", Graphics Gems III, 1992).
:func:`uniform_rotations` feeds it uniform random numbers. :func:`stratified_rotations`
feeds it the points ``u1 = 1 - s / n``, ``u2 = s / sqrt(2)``, ``u3 = s / psi`` (mod 1),
``s = i + 1/2``, ``i = 0 .. n - 1``, ``psi = 1.5337511687...`` the real root of
``psi^4 = psi + 4``: the super-Fibonacci spiral of Alexa (CVPR 2022, "Super-Fibonacci
spirals: fast, low-discrepancy sampling of SO(3)"; his ``(r sin a, r cos a, R sin b,
R cos b)``, ``r = sqrt(s / n)``, read as ``(x, y, z, w)``). The first coordinate steps
evenly through its range, and the two angles turn by irrational steps chosen there so
that the n points spread over S^3 far more evenly than n random ones (a low
discrepancy; tests/unit/test_so3.py measures it). A seed then turns the whole set by one
random rotation, ``q_i -> g * q_i`` (Hamilton's product: ``R(g) R(q_i)``): an isometry of
S^3, so the set stays as evenly spread while different seeds give different sets.
"""

from __future__ import annotations

import math
import operator

import numpy as np

# the real root of psi^4 = psi + 4 (Alexa 2022), and sqrt(2): the two turns of the spiral
_PSI = 1.533751168755204288118041
_PHI = math.sqrt(2.0)


def _count(n):
    try:
        k = operator.index(n)
    except TypeError:
        raise ValueError(f"n must be a whole number of rotations, got {n!r}") from None
    if isinstance(n, bool) or k <= 0:
        raise ValueError(f"n must be a positive number of rotations, got {n!r}")
    return k


def _from_cube(u1, u2, u3):
    """The unit quaternions (n, 4), w >= 0, of points of the unit cube (module docstring)."""
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    t2, t3 = 2.0 * math.pi * u2, 2.0 * math.pi * u3
    q = np.stack([b * np.cos(t3), a * np.sin(t2), a * np.cos(t2), b * np.sin(t3)], axis=1)
    return _canonical(q)


def _canonical(q):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return np.where(q[:, :1] < 0.0, -q, q)


def _multiply(g, q):
    """Hamilton's products g * q_i of one quaternion g (4,) with q (n, 4)."""
    gw, gx, gy, gz = g
    w, x, y, z = q.T
    return np.stack([gw * w - gx * x - gy * y - gz * z,
                     gw * x + gx * w + gy * z - gz * y,
                     gw * y - gx * z + gy * w + gz * x,
                     gw * z + gx * y - gy * x + gz * w], axis=1)


def uniform_rotations(n, rng=None):
    """``n`` independent rotations uniform over SO(3) (the Haar measure), as unit
    quaternions (n, 4), (w, x, y, z) with w >= 0 (Shoemake's method, the module's
    docstring). ``rng``: a ``numpy.random.Generator`` or a seed for one (None: fresh
    entropy)."""
    k = _count(n)
    u = np.random.default_rng(rng).random((3, k))
    return _from_cube(u[0], u[1], u[2])


def stratified_rotations(n, seed=0):
    """``n`` rotations evenly spread over SO(3), as unit quaternions (n, 4), w >= 0: the
    super-Fibonacci spiral (module docstring) turned as a whole by a random rotation drawn
    from ``seed`` (an integer; the same seed gives the same set to the bit). ``seed=None``:
    the spiral itself, not turned."""
    k = _count(n)
    s = np.arange(k) + 0.5
    base = _from_cube(1.0 - s / k, np.modf(s / _PHI)[0], np.modf(s / _PSI)[0])
    if seed is None:
        return base
    g = uniform_rotations(1, np.random.default_rng(seed))[0]
    return _canonical(_multiply(g, base))


def rotation_angles(q):
    """The rotation angles [rad] in [0, pi] of unit quaternions q (n, 4) (or one (4,)):
    ``2 atan2(|(x, y, z)|, |w|)``, accurate near 0 and pi alike."""
    q = np.asarray(q, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def haar_angle_cdf(omega):
    """The probability that a uniform rotation turns by at most ``omega`` [rad] in
    [0, pi]: ``(omega - sin omega) / pi`` (the density ``(1 - cos omega) / pi``)."""
    omega = np.asarray(omega, dtype=float)
    return (omega - np.sin(omega)) / math.pi
