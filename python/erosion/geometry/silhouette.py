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
#: smallest particle accepted [pixels]
MIN_PIXELS = 50
#: vertices with an interior angle within this of 180 deg are dropped
COLLINEAR_DEG = 5.0

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_LUMA = np.array([0.299, 0.587, 0.114])


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class SilhouetteError(ValueError):
    """An image that gives no usable particle outline; the message names the file."""


class MissingExtraError(ImportError):
    """scikit-image, which the silhouette tools use, is not installed; the message names the extra."""


def _skimage():
    """scikit-image's filters and measure modules, or :class:`MissingExtraError`."""
    try:
        from skimage import filters, measure
    except ImportError as exc:
        raise MissingExtraError(f"the silhouette tools need scikit-image ({exc}): install the extra with "
                                "pip install 'erosion[silhouette]'") from None
    return filters, measure


# ------------------------------------------------------------------ image


@dataclass
class _Loaded:
    mask: np.ndarray          # (H, W) bool, the filled particle component
    grey: np.ndarray          # (H, W) float grey in 0..1 (transparent pixels: nan)
    particle: str             # "dark", "light" or "opaque" (alpha cut-out)
    threshold: float | None   # grey threshold used (None for an alpha cut-out)
    otsu: bool                # the threshold came from Otsu's method


def _read_png(path):
    """(grey, valid) from a PNG: grey in 0..1, valid = not transparent."""
    p = Path(path)
    if not p.exists():
        raise SilhouetteError(f"{path}: file not found")
    if not p.is_file():
        raise SilhouetteError(f"{path}: not a file")
    with open(p, "rb") as fh:
        head = fh.read(8)
    if head != _PNG_SIGNATURE:
        raise SilhouetteError(f"{path}: not a PNG file")
    import matplotlib.image as mpimg

    try:
        img = np.asarray(mpimg.imread(p))
    except Exception as exc:  # noqa: BLE001 - any decoder failure is a bad file
        raise SilhouetteError(f"{path}: cannot read the PNG: {exc}") from None
    if np.issubdtype(img.dtype, np.integer):
        img = img.astype(float) / np.iinfo(img.dtype).max
    img = img.astype(float)
    if img.size == 0 or img.ndim not in (2, 3) or min(img.shape[:2]) == 0:
        raise SilhouetteError(f"{path}: the image is empty")
    alpha = None
    if img.ndim == 2:
        grey = img
    elif img.shape[2] == 1:
        grey = img[..., 0]
    elif img.shape[2] == 2:
        grey, alpha = img[..., 0], img[..., 1]
    elif img.shape[2] in (3, 4):
        grey = img[..., :3] @ _LUMA
        alpha = img[..., 3] if img.shape[2] == 4 else None
    else:
        raise SilhouetteError(f"{path}: unsupported image with {img.shape[2]} channels")
    valid = np.ones(grey.shape, bool) if alpha is None else alpha >= 0.5
    return np.clip(grey, 0.0, 1.0), valid


def _otsu(values):
    """Otsu's threshold of the grey values (skimage.filters.threshold_otsu, 256 bins over the values'
    range): ``values <= t`` is the dark class."""
    filters, _ = _skimage()
    return float(filters.threshold_otsu(np.asarray(values, float), nbins=256))


def _largest_filled(mask):
    """The largest 4-connected component, its holes filled (None if empty).

    A hole is background not 4-connected to the outside of the image, so a
    pocket that reaches the outside only through a diagonal pinch is filled
    too: the outline then never touches itself.
    """
    from scipy import ndimage

    _, measure = _skimage()
    label = measure.label(np.asarray(mask, bool), connectivity=1)
    sizes = np.bincount(label.ravel())[1:]
    if sizes.size == 0:
        return None
    comp = label == 1 + int(np.argmax(sizes))
    return ndimage.binary_fill_holes(comp)  # its default structure: the background 4-connected


def _border_count(cls):
    return int(cls[0].sum() + cls[-1].sum() + cls[1:-1, 0].sum() + cls[1:-1, -1].sum())


def _load(path, invert=None, threshold=None, min_pixels=MIN_PIXELS):
    grey, valid = _read_png(path)
    if not valid.any():
        raise SilhouetteError(f"{path}: the image is empty (every pixel is transparent)")
    if threshold is not None:
        threshold = float(threshold)
        if not (0.0 <= threshold <= 1.0):
            raise SilhouetteError(f"{path}: threshold {threshold} is not in 0..1")
    transparent = not valid.all()
    cutout = (transparent and invert is None and threshold is None
              and _border_count(valid) == 0)
    otsu = False
    if cutout:
        # transparent background around an opaque particle: alpha is the silhouette
        part, side, thr = valid, "opaque", None
    else:
        g = grey[valid]
        if threshold is None:
            if float(g.max() - g.min()) < 1.0 / 512.0:
                raise SilhouetteError(
                    f"{path}: the image is uniform (grey {float(g.mean()):.3g} everywhere): "
                    "no particle to separate from the background")
            thr, otsu = _otsu(g), True
        else:
            thr = threshold
        dark = valid & (grey <= thr)
        light = valid & (grey > thr)
        if invert is None:
            nd, nl = _border_count(dark), _border_count(light)
            if nd != nl:
                side = "dark" if nd < nl else "light"
            else:
                side = "dark" if dark.sum() <= light.sum() else "light"
        else:
            side = "light" if invert else "dark"
        part = dark if side == "dark" else light
        if not part.any():
            raise SilhouetteError(f"{path}: threshold {thr:.4g} leaves no {side} particle pixels")
        if part.all():
            raise SilhouetteError(f"{path}: threshold {thr:.4g} makes the whole image {side}: "
                                  "no background around the particle")
    mask = _largest_filled(part)
    npix = int(mask.sum())
    if _border_count(mask):
        raise SilhouetteError(
            f"{path}: the particle ({side}, {npix} pixels) touches the image border, so it may "
            "be cut off; use an image with background all around the particle"
            + ("" if invert is not None or cutout else
               " (or pass invert if the wrong side was taken as the particle)"))
    if npix < min_pixels:
        raise SilhouetteError(
            f"{path}: the particle has only {npix} pixels (at least {min_pixels} needed); "
            "use a higher-resolution image")
    g = np.where(valid, grey, np.nan)
    return _Loaded(mask=mask, grey=g, particle=side, threshold=thr, otsu=otsu)


def load_mask(path, invert=None, threshold=None, *, min_pixels=MIN_PIXELS):
    """The particle of a PNG image as a boolean mask (H, W), True on the particle.

    * Grey, grey+alpha, RGB and RGBA PNGs; colour becomes grey by the BT.601
      luma 0.299 R + 0.587 G + 0.114 B.  Pixels with alpha < 0.5 are
      background.  If the image has transparent pixels and its opaque part
      does not reach the image border (a cut-out), the opaque part is the
      particle, unless ``invert`` or ``threshold`` is given.
    * ``threshold`` (grey, 0..1): pixels with grey <= threshold are "dark",
      the others "light".  Default: Otsu's method (maximum between-class
      variance, 256-bin histogram of the opaque pixels).
    * ``invert``: None (default) takes as the particle the class with fewer
      pixels on the image border (so dark-on-light and light-on-dark both
      work); False forces a dark particle, True a light one.
    * Only the largest 4-connected component is kept, with its holes filled.

    Raises :class:`SilhouetteError` naming the file when it is missing or
    not a PNG, the image is empty or uniform, the particle touches the image
    border (it may be cut off), or it has fewer than ``min_pixels`` pixels.
    """
    return _load(path, invert, threshold, min_pixels).mask


# ---------------------------------------------------------------- outline


def _trace_dense(mask):
    """Closed CCW marching-squares outline (pixel-edge midpoints) of a clean mask.

    ``mask`` must be one 4-connected component without holes (as made by
    :func:`_largest_filled`).  One point per boundary pixel edge, in pixels,
    x right, y up, starting at the lowest (then leftmost) one.
    """
    _, measure = _skimage()
    m = np.asarray(mask, bool)
    h, w = m.shape
    pad = np.zeros((h + 2, w + 2))
    pad[1:-1, 1:-1] = m
    contours = measure.find_contours(pad, 0.5)
    if not contours:
        raise SilhouetteError("the mask is empty: no outline")
    if len(contours) > 1:
        raise SilhouetteError("the mask has several outlines (holes or pieces); clean it with load_mask")
    rc = contours[0][:-1]  # closed: the first point is repeated at the end
    # padded (row, column) -> x right, y up: pixel (r, c) has its centre at (c + 0.5, h - r - 0.5)
    p = np.stack([rc[:, 1] - 0.5, h + 0.5 - rc[:, 0]], axis=1)
    if np.unique(p, axis=0).shape[0] != p.shape[0]:
        raise SilhouetteError("the mask's outline touches itself (clean it with load_mask)")
    x, y = p[:, 0], p[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0.0:
        p = p[::-1]
    return np.roll(p, -int(np.lexsort((p[:, 0], p[:, 1]))[0]), axis=0)


def _drop_straight(points):
    """Remove points exactly on the line of their neighbours."""
    p = points
    while len(p) > 3:
        prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
        cr = _cross(p - prev, nxt - p)
        keep = np.abs(cr) > 1e-12
        if keep.all():
            break
        p = p[keep]
    return p


def trace_outline(mask):
    """Outer boundary of the particle as a closed CCW polygon (M, 2) [pixels].

    The marching-squares contour at level 1/2 of the binary mask: the
    polygon through the midpoints of the pixel edges between particle and
    background, with the points that lie on straight runs removed; x right,
    y up, origin at the image's bottom-left corner (pixel row r, column c is
    centred at ``(c + 0.5, H - r - 0.5)``).  The first point is not repeated
    at the end.  Only the largest 4-connected component is traced, its
    holes ignored.
    """
    m = _largest_filled(np.asarray(mask, bool))
    if m is None:
        raise SilhouetteError("the mask is empty: no outline")
    return _drop_straight(_trace_dense(m))


# ------------------------------------------------------------- simplify


def _seg_dist(p, a, b):
    """Distances of points p (K, 2) from the segment a-b."""
    d = b - a
    l2 = float(d @ d)
    if l2 == 0.0:
        return np.hypot(*(p - a).T)
    t = np.clip((p - a) @ d / l2, 0.0, 1.0)
    q = a + t[:, None] * d
    return np.hypot(*(p - q).T)


def _rdp_open(p, tol):
    """Indices kept by Ramer-Douglas-Peucker on the open chain p (skimage.measure.approximate_polygon,
    which returns a subset of the points themselves)."""
    _, measure = _skimage()
    kept = measure.approximate_polygon(p, tol)
    return np.flatnonzero((p[:, None, :] == kept[None, :, :]).all(axis=2).any(axis=1))


def _farthest_pair(p):
    """Indices of two mutually farthest points (exact: over the convex hull)."""
    order = np.lexsort((p[:, 1], p[:, 0]))

    def half(seq):
        out = []
        for i in seq:
            while len(out) >= 2:
                o, a = p[out[-2]], p[out[-1]]
                if (a[0] - o[0]) * (p[i][1] - o[1]) - (a[1] - o[1]) * (p[i][0] - o[0]) <= 0.0:
                    out.pop()
                else:
                    break
            out.append(int(i))
        return out

    lower, upper = half(order), half(order[::-1])
    hull = np.array(lower[:-1] + upper[:-1]) if len(order) > 2 else order
    hp = p[hull]
    d2 = np.sum((hp[:, None, :] - hp[None, :, :]) ** 2, axis=2)
    i, j = np.unravel_index(int(np.argmax(d2)), d2.shape)
    return int(hull[i]), int(hull[j])


def _angles(v):
    """Interior angles [deg] of the CCW polygon v (reflex > 180)."""
    e_next = np.roll(v, -1, axis=0) - v
    e_prev = np.roll(v, 1, axis=0) - v
    ang = np.degrees(np.arctan2(_cross(e_next, e_prev), np.sum(e_next * e_prev, axis=1)))
    return np.mod(ang, 360.0)


def _between(n, a, b):
    """Outline indices strictly between a and b, going forward (cyclic)."""
    return np.arange(a + 1, b) if b > a else np.r_[np.arange(a + 1, n), np.arange(0, b)]


def _chord_error(p, a, b):
    """Largest distance of the outline points from index a to b (cyclic) to the chord a-b."""
    seg = _between(len(p), a, b)
    if seg.size == 0:
        return 0.0
    return float(_seg_dist(p[seg], p[a], p[b]).max())


def _merge_cost(p, idx, j):
    """A single outline point m to replace vertices j and j+1, and its error.

    m is the point from vertex j to vertex j+1 farthest from the chord of
    vertices j-1 and j+2 (or one of its 3 neighbours on either side, the best
    of them); the error is the larger chord error of (j-1, m) and (m, j+2).
    """
    n, k = len(p), len(idx)
    a, b = idx[j - 1], idx[(j + 2) % k]
    span = np.r_[a, _between(n, a, b), b]
    lo = int(np.flatnonzero(span == idx[j])[0])
    hi = int(np.flatnonzero(span == idx[(j + 1) % k])[0])
    q = p[span]
    far = lo + int(np.argmax(_seg_dist(q[lo:hi + 1], q[0], q[-1])))
    best = (np.inf, 0)
    for c in range(max(1, far - 3), min(len(span) - 2, far + 3) + 1):
        d1 = _seg_dist(q[1:c], q[0], q[c]).max(initial=0.0)
        d2 = _seg_dist(q[c + 1:-1], q[c], q[-1]).max(initial=0.0)
        cost = max(float(d1), float(d2))
        if cost < best[0]:
            best = (cost, int(span[c]))
    return best


def _simplify_idx(points, tolerance, collinear_deg):
    p = np.asarray(points, float)
    n = len(p)
    if n <= 3:
        return np.arange(n)
    i0, i1 = sorted(_farthest_pair(p))
    chain_a = np.arange(i0, i1 + 1)
    chain_b = np.r_[np.arange(i1, n), np.arange(0, i0 + 1)]
    ka = chain_a[_rdp_open(p[chain_a], tolerance)]
    kb = chain_b[_rdp_open(p[chain_b], tolerance)]
    idx = np.r_[ka, kb[1:-1]]
    # back to outline order, starting where the outline starts
    idx = np.sort(idx)
    # RDP splits a chord nearly parallel to an edge at a point of that edge
    # rather than at the corner.  Repair: slide each vertex to the outline
    # point between its neighbours farthest from their chord (the corner), then
    # drop the vertices made redundant (the chord between the neighbours stays
    # within the tolerance of the outline between them, the best first).
    for _ in range(20):
        before = idx.copy()
        for j in range(len(idx)):
            a, b = idx[j - 1], idx[(j + 1) % len(idx)]
            seg = _between(n, a, b)
            if seg.size:
                idx[j] = seg[int(np.argmax(_seg_dist(p[seg], p[a], p[b])))]
        while len(idx) > 3:
            err = np.array([_chord_error(p, idx[j - 1], idx[(j + 1) % len(idx)]) for j in range(len(idx))])
            k = int(np.argmin(err))
            if err[k] > tolerance:
                break
            idx = np.delete(idx, k)
        # two vertices straddling one corner: merge them into the best single vertex
        while len(idx) > 3:
            best = (np.inf, 0, 0)
            for j in range(len(idx)):
                cost, m = _merge_cost(p, idx, j)
                if cost < best[0]:
                    best = (cost, j, m)
            cost, j, m = best
            if cost > tolerance:
                break
            idx[j] = m
            idx = np.delete(idx, (j + 1) % len(idx))
        if len(idx) == len(before) and np.array_equal(idx, before):
            break
    # drop (near-)collinear vertices, the straightest first
    while len(idx) > 3:
        dev = np.abs(_angles(p[idx]) - 180.0)
        k = int(np.argmin(dev))
        if dev[k] >= collinear_deg:
            break
        idx = np.delete(idx, k)
    return idx


def simplify(points, tolerance, *, collinear_deg=COLLINEAR_DEG):
    """Corner vertices of a closed outline (M, 2): Ramer-Douglas-Peucker.

    1. The closed curve is split at its two mutually farthest points (found
       exactly over the convex hull); RDP with ``tolerance`` (same units as
       the points, pixels for an outline) runs on each half.
    2. Clean-up, repeated until nothing changes: each vertex slides to the
       outline point between its two neighbours that is farthest from their
       chord (RDP splits a chord nearly parallel to an edge somewhere along
       that edge, not at the corner); vertices whose neighbours' chord stays
       within ``tolerance`` of the outline between them are dropped, the
       best first; two vertices that straddle one corner are merged into one
       where the two new chords stay within ``tolerance``.
    3. Vertices whose interior angle is within ``collinear_deg`` degrees of
       180 are dropped, the straightest first.

    Never fewer than 3 vertices.  Returns the kept points in outline order.
    """
    tol = float(tolerance)
    if not (tol > 0.0 and math.isfinite(tol)):
        raise SilhouetteError(f"tolerance must be a positive number, got {tolerance!r}")
    p = np.asarray(points, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise SilhouetteError(f"an outline needs at least 3 points (M, 2), got shape {p.shape}")
    if np.all(p[0] == p[-1]):
        p = p[:-1]
    return p[_simplify_idx(p, tol, collinear_deg)].copy()


def _fit_line(q):
    c = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - c, full_matrices=False)
    return c, vt[0]


def _refine(p, idx, tol):
    """Each corner moved to the intersection of lines fitted to its two edges.

    Per edge, the outline points farther than max(2 px, tol, 10 % of the
    edge) from both of its ends are fitted by total least squares; a corner
    keeps its RDP position where an edge has fewer than 3 such points, the
    two lines meet at less than 8 deg, or the intersection lies more than
    max(3 px, 2 tol) away.
    """
    n = len(p)
    k = len(idx)
    lines = []
    for e in range(k):
        a, b = int(idx[e]), int(idx[(e + 1) % k])
        seg = np.arange(a, b + 1) if b > a else np.r_[np.arange(a, n), np.arange(0, b + 1)]
        q = p[seg]
        length = float(np.hypot(*(p[b] - p[a])))
        trim = max(2.0, tol, 0.1 * length)
        far = (np.hypot(*(q - p[a]).T) > trim) & (np.hypot(*(q - p[b]).T) > trim)
        q = q[far]
        lines.append(_fit_line(q) if len(q) >= 3 and np.ptp(q, axis=0).max() >= 2.0 else None)
    out = p[idx].copy()
    limit = max(3.0, 2.0 * tol)
    sin_min = math.sin(math.radians(8.0))
    for v in range(k):
        l1, l2 = lines[v - 1], lines[v]        # edge into vertex v, edge out of it
        if l1 is None or l2 is None:
            continue
        (c1, u1), (c2, u2) = l1, l2
        den = u1[0] * u2[1] - u1[1] * u2[0]
        if abs(den) < sin_min:
            continue
        d = c2 - c1
        s = (d[0] * u2[1] - d[1] * u2[0]) / den
        x = c1 + s * u1
        if np.hypot(*(x - out[v])) <= limit:
            out[v] = x
    return out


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
