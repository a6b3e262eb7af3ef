"""Particles from images: the corner vertices of a real particle, measured.

The paper measures the corner vertices of real particles by hand; this
module does it from a PNG silhouette (a micrograph or a scan of one
particle, see ``docs/silhouette.md``).  The image steps and the
simplification are scikit-image's and scipy's (the optional extra
``erosion[silhouette]``: ``pip install 'erosion[silhouette]'``); without it the
functions raise :class:`MissingExtraError`, which names the extra.

Pipeline:

1. :func:`load_mask` reads the PNG (grey, grey+alpha, RGB or RGBA; matplotlib),
   converts it to grey (ITU-R BT.601 luma), thresholds it (Otsu's method,
   ``skimage.filters.threshold_otsu``, or a given threshold), picks the particle
   side (the class that touches the image border less, or ``invert``), keeps
   the largest 4-connected component (``skimage.measure.label``) and fills its
   holes (``scipy.ndimage.binary_fill_holes``).
2. :func:`trace_outline` walks the outer boundary: the marching-squares
   contour at level 1/2 of the binary mask (``skimage.measure.find_contours``),
   i.e. the polygon through the midpoints of the pixel edges that separate
   particle from background, counter-clockwise, in pixels with x to the right
   and y up (origin at the bottom-left corner of the image; pixel row r, column
   c has its centre at ``(c + 0.5, H - r - 0.5)``).
3. :func:`simplify` reduces the outline to its corners: Ramer-Douglas-Peucker
   (RDP, ``skimage.measure.approximate_polygon``) on the two halves between the
   two mutually farthest outline points; a clean-up that slides vertices onto
   the corners, drops redundant ones and merges two vertices straddling one
   corner; then vertices whose interior angle is within ``collinear_deg`` of
   180 are dropped.
4. :func:`corner_vertices` does all of it, refines each corner to the
   intersection of straight lines fitted to its two edges, scales to mm,
   centres the polygon on its centroid and validates it with
   :class:`erosion.geometry.polygon.Polygon`.  :func:`write_vertices` writes the file
   that a case uses as ``[particle] vertices_file``.

Command line::

    python -m erosion.geometry.silhouette IMAGE.png --pixel-size-mm 0.01 \\
        [--tolerance PX] [--invert | --no-invert] [--threshold T] \\
        [--out vertices.csv] [--plot outline.png]

Step 1 is erosion.geometry.mask, steps 2 and 3 erosion.geometry.trace; this module
measures the corners (step 4), writes and draws them, and is the command line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import polygon as geometry
from ..io import files as io
from .mask import MIN_PIXELS, MissingExtraError, SilhouetteError, _largest_filled, _load, load_mask  # noqa: F401
from .trace import COLLINEAR_DEG, _refine, _simplify_idx, _trace_dense, simplify, trace_outline  # noqa: F401

__all__ = [
    "SilhouetteError",
    "MissingExtraError",
    "CornerVertices",
    "load_mask",
    "trace_outline",
    "simplify",
    "corner_vertices",
    "write_vertices",
    "plot_outline",
    "main",
    "DEFAULT_TOLERANCE_FRACTION",
    "MIN_PIXELS",
]

#: default RDP tolerance: this fraction of the equivalent diameter ...
DEFAULT_TOLERANCE_FRACTION = 0.015
#: ... and at least this many pixels (the outline of a digitised straight edge
#: wanders by up to about 0.7 px, and a sharp corner is cut by about a pixel)
MIN_TOLERANCE_PX = 1.5


# --------------------------------------------------------------- result


@dataclass
class CornerVertices:
    """Corner vertices measured from a particle image (see :func:`corner_vertices`)."""

    source: str
    #: (N, 2) corner vertices [mm], CCW, centred on the polygon's centroid
    vertices_mm: np.ndarray
    #: (N, 2) the same vertices in image pixels (x right, y up, origin bottom-left)
    vertices_px: np.ndarray
    #: centroid of the polygon in image pixels
    centroid_px: np.ndarray
    shape_factor: float
    n_vertices: int
    #: RDP tolerance used [pixels]
    tolerance_px: float
    #: area of the corner-vertex polygon [mm^2]
    area_mm2: float
    #: area of the particle's pixels [mm^2]
    mask_area_mm2: float
    pixel_size_mm: float
    #: (width, height) of the image [pixels]
    image_size: tuple
    #: "dark", "light" (the grey class taken as the particle) or "opaque" (alpha cut-out)
    particle: str
    #: grey threshold (None for an alpha cut-out) and whether Otsu's method chose it
    threshold: float | None
    otsu: bool
    #: dense outline (marching squares) in image pixels
    outline_px: np.ndarray = field(repr=False)
    mask: np.ndarray = field(repr=False)
    grey: np.ndarray = field(repr=False)

    @property
    def tolerance_mm(self):
        return self.tolerance_px * self.pixel_size_mm

    @property
    def polygon(self):
        """The vertices as a validated :class:`erosion.geometry.polygon.Polygon` (metres)."""
        return geometry.Polygon.from_vertices(self.vertices_mm, units="mm")

    @property
    def image_orientation_deg(self):
        """theta_i of the particle as pictured: from the downward vertical to centroid -> vertex 0.

        ``[impact] orientation_deg`` equal to this (with ``reference_vertex = 0``)
        places the particle as it lies in the image.
        """
        return float(geometry.reference_angle(self.polygon, 0))

    def summary(self):
        w, h = self.image_size
        if self.particle == "opaque":
            how = "opaque on transparent"
        else:
            how = (f"{self.particle} particle, grey threshold {self.threshold:.3f}"
                   + (" (Otsu)" if self.otsu else ""))
        return "\n".join([
            f"image: {self.source} ({w} x {h} px, pixel {self.pixel_size_mm:g} mm; {how})",
            f"vertices: {self.n_vertices} (tolerance {self.tolerance_px:.3g} px = {self.tolerance_mm:.4g} mm)",
            f"shape factor: {self.shape_factor:.4f}",
            f"area: {self.area_mm2:.6g} mm^2 (pixels: {self.mask_area_mm2:.6g} mm^2)",
            f"orientation as pictured: {self.image_orientation_deg:.2f} deg (centroid -> vertex 0 "
            "from the downward vertical, CCW)",
        ])


def _start_vertex(v):
    """Index of the lowest vertex (then the leftmost): the new vertex 0."""
    return int(np.lexsort((v[:, 0], v[:, 1]))[0])


def corner_vertices(path, pixel_size_mm, tolerance=None, *, invert=None, threshold=None,
                    collinear_deg=COLLINEAR_DEG, refine=True, min_pixels=MIN_PIXELS):
    """Measure the corner vertices of the particle in a PNG image.

    ``pixel_size_mm``: the side of one pixel [mm].  ``tolerance``: the RDP
    tolerance [pixels]; default 1.5 % of the particle's equivalent diameter
    ``sqrt(4 A / pi)`` (A its pixel count), at least 1.5 pixels.  ``invert``,
    ``threshold``, ``min_pixels``: as :func:`load_mask`; ``collinear_deg``:
    as :func:`simplify`.  With ``refine`` each corner is moved to the
    intersection of straight lines fitted to its two edges (sub-pixel
    corners; a corner stays put where its edges are too short or nearly
    parallel).

    The vertices are CCW, vertex 0 is the lowest one in the image (then the
    leftmost), and they are centred on the polygon's centroid.  If the
    polygon fails :class:`erosion.geometry.polygon.Polygon` validation, the
    tolerance is reduced (by 1.5 times, down to 0.5 px) and tried again;
    then :class:`SilhouetteError` is raised.
    """
    try:
        px = float(pixel_size_mm)
    except (TypeError, ValueError):
        px = float("nan")
    if not (px > 0.0 and math.isfinite(px)):
        raise SilhouetteError(f"{path}: pixel size must be a positive number of mm, got {pixel_size_mm!r}")
    if tolerance is not None:
        try:
            tol = float(tolerance)
        except (TypeError, ValueError):
            tol = float("nan")
        if not (tol > 0.0 and math.isfinite(tol)):
            raise SilhouetteError(f"{path}: tolerance must be a positive number of pixels, got {tolerance!r}")
    ld = _load(path, invert, threshold, min_pixels)
    npix = int(ld.mask.sum())
    if tolerance is None:
        tol = max(MIN_TOLERANCE_PX, DEFAULT_TOLERANCE_FRACTION * math.sqrt(4.0 * npix / math.pi))
    dense = _trace_dense(ld.mask)
    err = None
    t = tol
    while True:
        idx = _simplify_idx(dense, t, collinear_deg)
        candidates = ([_refine(dense, idx, t)] if refine else []) + [dense[idx]]
        for v_px in candidates:
            try:
                poly = geometry.Polygon.from_vertices(v_px * px, units="mm")
            except geometry.GeometryError as exc:
                err = exc
                continue
            break
        else:
            poly = None
        if poly is not None:
            break
        if t <= 0.5:
            raise SilhouetteError(f"{path}: the simplified outline is not a valid polygon "
                                  f"even at tolerance {t:.3g} px: {err}")
        t = max(0.5, t / 1.5)
    v_px = np.array(geometry.Polygon.from_vertices(v_px).vertices)   # CCW (the walk already is)
    k0 = _start_vertex(v_px)
    v_px = np.roll(v_px, -k0, axis=0)
    poly = geometry.Polygon.from_vertices(v_px * px, units="mm")
    c_px = poly.centroid / (px * 1e-3)
    v_mm = v_px * px - c_px * px
    final = geometry.Polygon.from_vertices(v_mm, units="mm")
    h, w = ld.mask.shape
    return CornerVertices(
        source=str(path), vertices_mm=v_mm, vertices_px=v_px, centroid_px=c_px,
        shape_factor=float(final.shape_factor), n_vertices=len(v_mm), tolerance_px=float(t),
        area_mm2=float(final.area) * 1e6, mask_area_mm2=npix * px * px, pixel_size_mm=px,
        image_size=(w, h), particle=ld.particle, threshold=ld.threshold, otsu=ld.otsu,
        outline_px=dense, mask=ld.mask, grey=ld.grey)


# ---------------------------------------------------------------- output


def write_vertices(path, vertices_mm, *, comment=None):
    """Write a vertex file for ``[particle] vertices_file`` (atomically).

    ``.json``: ``[[x, y], ...]``; any other suffix: CSV, one ``x,y`` line per
    vertex [mm] after ``#`` comment lines (the format
    :func:`erosion.impact.driver.read_vertices` reads).  Coordinates are written
    with full precision, so they read back exactly.
    """
    v = np.asarray(vertices_mm, float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.isfinite(v).all():
        raise SilhouetteError(f"{path}: vertices must be a finite (N >= 3, 2) array, got shape {v.shape}")
    p = Path(path)
    if p.suffix.lower() == ".json":
        text = json.dumps([[float(x), float(y)] for x, y in v]) + "\n"
    else:
        lines = [f"# {ln}" for ln in (comment or "").splitlines()]
        lines.append("# x_mm,y_mm  (corner vertices, counter-clockwise)")
        lines += [f"{float(x)!r},{float(y)!r}" for x, y in v]
        text = "\n".join(lines) + "\n"
    io.write_text(p, text)
    return p


def plot_outline(result, path):
    """PNG: the image with the traced outline and the corner vertices (numbered)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = result.image_size
    fig = Figure(figsize=(6.0, 6.0 * h / w + 0.4), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(np.ma.masked_invalid(result.grey), cmap="gray", vmin=0, vmax=1,
              extent=(0, w, 0, h), origin="upper", interpolation="nearest")
    o = np.vstack([result.outline_px, result.outline_px[:1]])
    ax.plot(o[:, 0], o[:, 1], "-", color="tab:cyan", lw=0.8, label="outline")
    v = np.vstack([result.vertices_px, result.vertices_px[:1]])
    ax.plot(v[:, 0], v[:, 1], "-o", color="tab:red", lw=1.2, ms=4,
            label=f"{result.n_vertices} corners")
    for i, (x, y) in enumerate(result.vertices_px):
        ax.annotate(str(i), (x, y), textcoords="offset points", xytext=(4, 4), color="tab:red", fontsize=8)
    ax.plot(*result.centroid_px, "+", color="tab:red", ms=8)
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_xlabel("x [px]")
    ax.set_ylabel("y [px]")
    ax.set_title(f"{Path(result.source).name}: shape factor {result.shape_factor:.3f}", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return Path(path)


# ------------------------------------------------------------------- CLI


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="python -m erosion.geometry.silhouette",
        description="Corner vertices of a particle from a PNG silhouette (docs/silhouette.md).")
    ap.add_argument("image", help="PNG image of one particle with background all around it")
    ap.add_argument("--pixel-size-mm", type=float, required=True, help="side of one pixel [mm]")
    ap.add_argument("--tolerance", type=float, default=None,
                    help="simplification tolerance [pixels]; default 1.5%% of the equivalent diameter, >= 1.5")
    ap.add_argument("--invert", action=argparse.BooleanOptionalAction, default=None,
                    help="--invert: the particle is light on dark; --no-invert: dark on light; "
                         "default: the side that touches the border less")
    ap.add_argument("--threshold", type=float, default=None, help="grey threshold 0..1 (default: Otsu)")
    ap.add_argument("--out", default=None, help="vertex file, .csv or .json (default: IMAGE_vertices.csv)")
    ap.add_argument("--plot", default=None, help="also write a PNG with the outline and the corners")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path(args.image).with_name(Path(args.image).stem + "_vertices.csv")
    try:
        res = corner_vertices(args.image, args.pixel_size_mm, args.tolerance,
                              invert=args.invert, threshold=args.threshold)
        comment = (f"corner vertices of {Path(args.image).name} [mm], centred on the centroid\n"
                   f"pixel {res.pixel_size_mm:g} mm, tolerance {res.tolerance_px:.3g} px, "
                   f"{res.n_vertices} vertices, shape factor {res.shape_factor:.4f}, "
                   f"area {res.area_mm2:.6g} mm^2")
        for target, write in ((out, lambda f: write_vertices(f, res.vertices_mm, comment=comment)),
                              (args.plot, lambda f: plot_outline(res, f))):
            if target:
                try:
                    write(target)
                except OSError as exc:
                    raise SilhouetteError(f"{target}: cannot write: {exc.strerror or exc}") from None
    except (SilhouetteError, MissingExtraError) as exc:
        print(f"erosion.geometry.silhouette: error: {exc}", file=sys.stderr)
        return 2
    print(res.summary())
    print(f"wrote {out}" + (f" and {args.plot}" if args.plot else ""))
    print(f'case file: [particle] shape = "polygon", vertices_file = "{out.resolve()}"')
    return 0


if __name__ == "__main__":
    sys.exit(main())
