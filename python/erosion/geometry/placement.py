"""The particle placed above the target (surface Y = 0) at its orientation, impact angle
and speed (:func:`place`), and the impact descriptors at its impacting vertex: rake angle,
angularity, offset angle (:func:`impact_descriptors`; docs/definitions.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .section import _REL_TOL, GeometryError, Polygon, _as_polygon, _check_positive, _fmt_point, rotate_points


@dataclass(frozen=True)
class ImpactDescriptors:
    """Descriptors at the impacting vertex (paper Fig. 8b; docs/definitions.md).

    vertex: index of the impacting vertex (first to reach Y = 0 under pure
    translation: the lowest vertex; ties go to the most forward one).
    point: its position [m].  leading_vertex: the other end of the leading
    edge.  rake_deg: rake angle (machining sign: positive when the leading
    edge leans back against the direction of travel, negative when it leans
    forward).  angularity_deg: interior angle at the vertex.  offset_deg:
    gamma, positive when the centroid lies behind the vertical through the
    vertex, negative when ahead (negative gamma drives forward rotation).
    direction: +1 when the particle travels in +x (also for vx = 0), -1 in -x.
    time_to_contact: y_vertex / (-v_y) [s].
    """

    vertex: int
    point: np.ndarray
    leading_vertex: int
    rake_deg: float
    angularity_deg: float
    offset_deg: float
    direction: int
    time_to_contact: float


@dataclass(frozen=True)
class Placement:
    """A particle placed above the target (surface Y = 0).

    vertices (N, 2) [m] in the same (CCW) order as the source polygon;
    centroid [m]; velocity of the centroid [m/s]; and the inputs.
    """

    vertices: np.ndarray
    centroid: np.ndarray
    velocity: np.ndarray
    orientation_deg: float
    impact_angle_deg: float
    speed: float
    gap: float
    reference_vertex: int

    @property
    def polygon(self):
        """The placed outline as a :class:`Polygon`."""
        return Polygon._trusted(self.vertices)

    def descriptors(self):
        """:func:`impact_descriptors` of this placement."""
        return impact_descriptors(self.vertices, self.velocity)


def reference_angle(polygon, reference_vertex=0):
    """Current orientation [deg] of the line centroid -> reference vertex.

    Measured from the downward vertical (-Y), counter-clockwise positive, in
    (-180, 180]: 0 means the vertex is straight below the centroid, +90
    that it points in +x.
    """
    poly = _as_polygon(polygon)
    r = poly.vertices[reference_vertex] - poly.centroid
    if np.hypot(*r) <= _REL_TOL * max(np.ptp(poly.vertices, axis=0)):
        raise GeometryError(
            f"reference vertex {reference_vertex} coincides with the centroid; "
            "choose another reference vertex"
        )
    return math.degrees(math.atan2(r[0], -r[1]))


def place(
    polygon,
    orientation_deg,
    impact_angle_deg,
    speed,
    gap,
    *,
    reference_vertex=0,
    x_centroid=0.0,
):
    """Place the particle above the target surface Y = 0.

    The polygon is rotated about its centroid so that the reference line
    (centroid -> vertex ``reference_vertex``) makes the angle
    ``orientation_deg`` (theta_i) with the downward vertical -Y,
    counter-clockwise positive; the orientation is absolute, whatever the
    input's rotation.  theta_i = 0: the reference vertex straight below the
    centroid; +90: pointing in +x; sweeping -180..180 turns the particle
    once about its centroid.  Then it is translated so that its lowest point
    is ``gap`` above Y = 0 (exactly) and its centroid is at x = ``x_centroid``.

    The centroid velocity is ``speed * (cos a, -sin a)`` with
    a = ``impact_angle_deg`` in (0, 180): 90 is a normal impact, a < 90
    moves in +x and -y.  Returns a :class:`Placement`.
    """
    poly = _as_polygon(polygon)
    n = poly.n_vertices
    if not (isinstance(reference_vertex, (int, np.integer)) and 0 <= reference_vertex < n):
        raise GeometryError(
            f"reference_vertex must be an integer in [0, {n - 1}], "
            f"got {reference_vertex!r}"
        )
    theta = float(orientation_deg)
    alpha = float(impact_angle_deg)
    if not math.isfinite(theta):
        raise GeometryError(f"orientation must be finite, got {orientation_deg!r}")
    if not (math.isfinite(alpha) and 0.0 < alpha < 180.0):
        raise GeometryError(
            f"impact angle must be in (0, 180) degrees, got {impact_angle_deg!r}"
        )
    v_mag = _check_positive("speed", speed, allow_zero=True)
    g = _check_positive("gap", gap, allow_zero=True)
    c = poly.centroid
    phi0 = reference_angle(poly, reference_vertex)
    v = rotate_points(poly.vertices, theta - phi0, c)
    shift = np.array([float(x_centroid) - c[0], g - v[:, 1].min()])
    v += shift
    # Round-off: make the lowest point exactly ``gap``, not gap +- 1 ulp.
    v[:, 1] = np.maximum(v[:, 1], g)
    v[np.argmin(v[:, 1]), 1] = g
    v.setflags(write=False)
    centroid = c + shift
    a = math.radians(alpha)
    vel = v_mag * np.array([math.cos(a), -math.sin(a)])
    if alpha == 90.0:
        vel[0] = 0.0
    return Placement(
        vertices=v,
        centroid=centroid,
        velocity=vel,
        orientation_deg=theta,
        impact_angle_deg=alpha,
        speed=v_mag,
        gap=g,
        reference_vertex=int(reference_vertex),
    )


def impact_descriptors(vertices, velocity):
    """Rake angle, angularity and offset angle at the impacting vertex.

    ``vertices``: (N, 2) placed vertices (or a :class:`Polygon`) above
    Y = 0; ``velocity``: centroid velocity with v_y < 0.

    * Impacting vertex: the vertex that reaches Y = 0 first under pure
      translation along ``velocity`` (t_k = y_k / -v_y): the lowest vertex
      for any downward velocity; among vertices level within 1e-9 of the
      particle size, the most forward one.
    * Direction of travel: s = sign(v_x) (+1 for a normal impact).  All
      angles are measured in the frame mirrored by s, so that "forward"
      always means along s x.
    * Leading edge: of the two edges at the impacting vertex, the one on
      the forward side (its direction, measured from the upward vertical,
      turned furthest towards +s x).
    * Rake angle (deg): minus the angle from the upward vertical to the
      leading edge, positive towards the direction of travel.  So the rake
      is negative when the leading edge leans forward over the direction of
      travel (blunt, ploughing: a corner-down square has -45), zero when it
      is vertical, positive when it leans back (the vertex leads like the
      tip of a positive-rake cutting tool).  For the lowest vertex of
      interior angle A the rake lies in [-90, 90 - A].
    * Angularity (deg): the interior angle at the impacting vertex.
    * Offset angle gamma (deg): the angle from the upward vertical through
      the vertex to the line vertex -> centroid, positive when the centroid
      lies behind the vertex, negative when ahead (negative gamma: the
      contact force, up and backwards, turns the particle forwards).
    """
    v = np.asarray(vertices, dtype=float)
    poly = _as_polygon(v)  # validates and gives the CCW order
    v = poly.vertices
    vel = np.asarray(velocity, dtype=float).reshape(2)
    speed = float(np.hypot(*vel))
    if not np.all(np.isfinite(vel)) or vel[1] >= -1e-12 * max(speed, 1e-300):
        raise GeometryError(
            f"velocity {_fmt_point(vel)} has no downward component: "
            "the particle never reaches the surface Y = 0"
        )
    s = 1 if vel[0] >= -1e-12 * speed else -1
    size = float(np.max(np.ptp(v, axis=0)))
    y = v[:, 1]
    level = np.flatnonzero(y <= y.min() + 1e-9 * size)
    k = int(level[np.argmax(s * v[level, 0])])
    n = len(v)
    kp, kn = (k - 1) % n, (k + 1) % n
    mirror = np.array([s, 1.0])
    e_prev = (v[kp] - v[k]) * mirror
    e_next = (v[kn] - v[k]) * mirror
    phi_prev = math.degrees(math.atan2(e_prev[0], e_prev[1]))
    phi_next = math.degrees(math.atan2(e_next[0], e_next[1]))
    if phi_next >= phi_prev:
        lead, phi = kn, phi_next
    else:
        lead, phi = kp, phi_prev
    dc = (poly.centroid - v[k]) * mirror
    gamma = math.degrees(math.atan2(-dc[0], dc[1]))
    if poly.was_clockwise:
        # report indices in the caller's (clockwise) order: CCW j <-> input -j
        to_input = lambda j: int((-j) % n)  # noqa: E731
    else:
        to_input = int
    return ImpactDescriptors(
        vertex=to_input(k),
        point=np.array(v[k]),
        leading_vertex=to_input(lead),
        rake_deg=0.0 - phi,  # 0.0 - x: no -0.0
        angularity_deg=float(poly.interior_angles[k]),
        offset_deg=gamma + 0.0,
        direction=s,
        time_to_contact=float(y[k] / -vel[1]),
    )
