"""Geometry of the rigid angular particle (paper section 2.2, Figs. 4, 5, 8).

Pure numpy, SI units (metres).  The particle is a simple polygon given by
its corner vertices; this module validates it, computes its section
properties, mass and moment of inertia, the boundary points with their
Surface_List neighbours and Eq. 7 normals, places it above the target
(surface Y = 0, target below) and computes the impact descriptors of
docs/definitions.md (rake angle, angularity, offset angle).

Conventions (drawn in ``docs/geometry.md``):

* Vertices are stored counter-clockwise (CCW); clockwise input is reversed
  keeping vertex 0 first, i.e. ``[0, N-1, N-2, ..., 1]``.
* Plane strain with a constant thickness B along z: section properties are
  per unit thickness (area A in m^2, polar second moment J in m^4); masses
  carry B: ``M = rho A B`` [kg], ``I_z = rho B J`` [kg m^2].
* Orientation theta_i: the particle-fixed reference line runs from the
  centroid to a reference vertex (vertex 0 by default).  theta_i is the
  angle from the downward vertical (-Y) to that line, counter-clockwise
  positive; theta_i = 0 puts the reference vertex straight below the
  centroid, theta_i = +90 points it in +x (the direction of travel).
* Impact: centroid velocity ``V (cos a, -sin a)``; a = 90 deg is a normal
  impact, a < 90 deg moves in +x ("forward").
* Rake angle: machining sign (Hutchings 1977).  Positive when the leading
  edge, followed up from the impacting vertex, leans back against the
  direction of travel (the vertex leads like the tip of a positive-rake
  tool); negative when it leans forward over the direction of travel (a
  blunt, ploughing face).  A corner-down square has rake -45 deg.
* Offset angle gamma: from the upward vertical through the impacting vertex
  to the line vertex -> centroid; positive when the centroid lies behind the
  vertex (against the direction of travel), negative when it lies ahead.
  Negative gamma: the contact force (up and backwards) turns the particle
  forwards (top moving in the direction of travel, clockwise for +x travel).

The parts: erosion.geometry.section (the polygon, its section properties, pose and
mass), .boundary (the boundary points) and .placement (the placement and the impact
descriptors); every name is importable from here.
"""

from __future__ import annotations

from .boundary import BoundaryPoints, boundary_points
from .placement import ImpactDescriptors, Placement, impact_descriptors, place, reference_angle
from .section import UNITS, GeometryError, MassProperties, Polygon, mass_properties, pose, rotate_points  # noqa: F401

__all__ = [
    "GeometryError",
    "Polygon",
    "MassProperties",
    "BoundaryPoints",
    "Placement",
    "ImpactDescriptors",
    "mass_properties",
    "boundary_points",
    "place",
    "reference_angle",
    "impact_descriptors",
    "rotate_points",
]
