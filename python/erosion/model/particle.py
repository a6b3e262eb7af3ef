"""The particle's polygon from the [particle] table of a case (a shape of the
library, or vertices given in the case or in a vertex file)."""

from __future__ import annotations

import numpy as np

from ..geometry import fillet, polygon as geometry, shapes
from ..errors import CaseError

MM = 1.0e-3


def build_polygon(p: dict) -> geometry.Polygon:
    shape = p["shape"]
    try:
        if shape == "polygon":
            if p["vertices_mm"]:
                verts = np.asarray(p["vertices_mm"], dtype=float)
            else:
                verts = read_vertices(p["vertices_file"])
            return geometry.Polygon.from_vertices(verts, units="mm")
        params = {"square": {"side": p["side_mm"] * MM},
                  "rhombus": {"side": p["side_mm"] * MM, "acute_angle_deg": p["acute_angle_deg"]},
                  "triangle": {"side": p["side_mm"] * MM},
                  "regular_polygon": {"n": p["n_sides"], "circumradius": p["circumradius_mm"] * MM}}
        kw = params.get(shape, {"size": p["size_mm"] * MM} if p["size_mm"] > 0 else {})
        poly = shapes.get(shape, **kw)
        return poly if isinstance(poly, geometry.Polygon) else geometry.Polygon.from_vertices(poly)
    except geometry.GeometryError as exc:
        raise CaseError(f"particle: {exc}") from None


def round_corners(placed: geometry.Polygon, p: dict, step: float):
    """The outline of the particle with its corners rounded to particle.corner_radius_mm
    (erosion.geometry.fillet; arcs in chords of at most ``step``), and each corner's tangent
    length [m] (how far along its edges the arc reaches). A radius of 0 gives ``placed``
    itself and zeros. A radius that does not fit is a CaseError naming the limit."""
    r = p["corner_radius_mm"] * MM
    if r == 0.0:
        return placed, np.zeros(placed.n_vertices)
    try:
        return fillet.fillet(placed, r, step), fillet.tangent_lengths(placed, r)
    except geometry.GeometryError:
        r_max, i = fillet.max_radius(placed)
        n = placed.n_vertices
        raise CaseError(f"particle.corner_radius_mm = {p['corner_radius_mm']!r}: the fillets must fit the "
                        f"particle's edges: at most {r_max / MM:.6g} mm here (edge {i}-{(i + 1) % n}, "
                        f"{placed.edge_lengths[i] / MM:.6g} mm long, between corners of "
                        f"{placed.interior_angles[i]:.4g} and {placed.interior_angles[(i + 1) % n]:.4g} deg)") from None


def read_vertices(path: str) -> np.ndarray:
    """Vertices [mm] from a CSV (x,y per line; '#' comments) or JSON ([[x, y], ...]) file
    (erosion.io.readers: a malformed line or a file that is not UTF-8 is an error naming it)."""
    from ..io.readers import read_vertices as read

    return read(path)
