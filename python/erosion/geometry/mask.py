"""A particle image read into a clean mask (the first step of erosion.geometry.silhouette):
the PNG read and turned grey, thresholded (Otsu's method or a given threshold), the particle's
side picked, its largest component kept and its holes filled (:func:`load_mask`). Also the
silhouette tools' errors, and the check for their optional extra, scikit-image."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: smallest particle accepted [pixels]
MIN_PIXELS = 50

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_LUMA = np.array([0.299, 0.587, 0.114])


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
