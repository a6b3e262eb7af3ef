"""Tests of erosion.geometry.silhouette: corner vertices measured from particle images.

Images are drawn here from known polygons (a pixel is particle when its
centre lies inside the polygon) and written as PNGs into tmp_path.
"""

import math
import struct
import subprocess
import sys
import zlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from erosion import case  # noqa: E402
from erosion.geometry import polygon as geometry, silhouette  # noqa: E402
from erosion.impact import driver as impact  # noqa: E402
from erosion.geometry.polygon import Polygon  # noqa: E402
from erosion.geometry.silhouette import SilhouetteError  # noqa: E402

W = H = 240
PX_MM = 0.01


def rotate(v, deg, about):
    t = math.radians(deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    return (np.asarray(v, float) - about) @ rot.T + about


SHAPES = {
    # (vertices in image pixels: x right, y up, origin at the bottom-left corner)
    "square": rotate([[60, 60], [180, 60], [180, 180], [60, 180]], 20.0, (120, 120)),
    "triangle": rotate([[30, 70], [210, 70], [120, 70 + 90 * math.sqrt(3.0)]], 7.0, (120, 120)),
    "rhombus": rotate([[0, 0], [110, 0], [165, 55 * math.sqrt(3.0)], [55, 55 * math.sqrt(3.0)]], -12.0,
                      (82.5, 27.5 * math.sqrt(3.0))) + [120 - 82.5, 120 - 27.5 * math.sqrt(3.0)],
    "pentagon": np.array([[45.0, 55.0], [185.0, 40.0], [205.0, 140.0], [118.0, 205.0], [38.0, 162.0]]),
}


def raster(vertices, w=W, h=H):
    """(h, w) bool: pixel centres inside the polygon (row 0 at the top)."""
    c, r = np.meshgrid(np.arange(w), np.arange(h))
    centres = np.stack([c.ravel() + 0.5, h - r.ravel() - 0.5], axis=1)
    return Polygon.from_vertices(vertices).contains(centres).reshape(h, w)


def save(path, img):
    plt.imsave(path, img, cmap="gray", vmin=0.0, vmax=1.0)
    return path


def draw(tmp_path, name, vertices, light_on_dark=False):
    m = raster(vertices)
    img = np.where(m, 0.85, 0.1) if light_on_dark else np.where(m, 0.15, 0.9)
    return save(tmp_path / f"{name}.png", img)


def write_grey_png(path, grey8):
    """A true 8-bit greyscale PNG (colour type 0), written by hand."""
    h, w = grey8.shape

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    raw = b"".join(b"\x00" + bytes(row) for row in grey8.astype(np.uint8))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    path.write_bytes(png)
    return path


def nearest(found, true):
    """For each found vertex, the distance to the nearest true vertex."""
    d = np.hypot(*(np.asarray(found)[:, None, :] - np.asarray(true)[None, :, :]).transpose(2, 0, 1))
    return d.min(axis=1)


def check_result(res, true_px):
    true = Polygon.from_vertices(true_px)
    assert res.n_vertices == len(true_px)
    assert res.vertices_mm.shape == (len(true_px), 2)
    # every recovered vertex near a true one, and each true vertex found once
    # measured over the images of this file: 0.37 px (vertices), 1.5e-3 (area), 8.3e-4 (mask area),
    # 1.8e-4 (shape factor); the bounds are 3x that
    assert nearest(res.vertices_px, true_px).max() < 1.1
    assert len(set(np.argmin(np.hypot(*(res.vertices_px[:, None] - true_px[None]).transpose(2, 0, 1)),
                             axis=1))) == len(true_px)
    # vertices_mm: the same polygon, centred on its centroid; compared up to translation
    poly = Polygon.from_vertices(res.vertices_mm, units="mm")
    np.testing.assert_allclose(poly.centroid, 0.0, atol=1e-12)
    assert not poly.was_clockwise
    centred_true = (np.asarray(true_px) - true.centroid) * PX_MM
    assert nearest(res.vertices_mm, centred_true).max() < 1.1 * PX_MM
    np.testing.assert_allclose(res.vertices_mm / PX_MM + res.centroid_px, res.vertices_px, atol=1e-9)
    # area (mm^2) and shape factor
    assert res.area_mm2 == pytest.approx(true.area * PX_MM**2, rel=4.5e-3)
    assert res.mask_area_mm2 == pytest.approx(true.area * PX_MM**2, rel=2.5e-3)
    assert res.shape_factor == pytest.approx(true.shape_factor, abs=5.5e-4)
    assert res.shape_factor == pytest.approx(poly.shape_factor)
    # vertex 0 is the lowest
    assert np.argmin(res.vertices_mm[:, 1]) == 0
    assert res.image_size == (W, H)
    # placed at the pictured orientation, the particle is not rotated
    placed = geometry.place(res.polygon, res.image_orientation_deg, 90.0, 1.0, 0.0)
    shift = placed.vertices - res.vertices_mm * 1e-3
    np.testing.assert_allclose(shift, shift[:1].repeat(len(shift), axis=0), atol=1e-12)
    assert res.pixel_size_mm == PX_MM
    assert res.tolerance_px >= silhouette.MIN_TOLERANCE_PX


@pytest.mark.parametrize("light", [False, True], ids=["dark-on-light", "light-on-dark"])
@pytest.mark.parametrize("name", list(SHAPES))
def test_known_polygons(tmp_path, name, light):
    true_px = SHAPES[name]
    res = silhouette.corner_vertices(draw(tmp_path, name, true_px, light), PX_MM)
    check_result(res, true_px)
    assert res.particle == ("light" if light else "dark")
    # two grey levels: Otsu's threshold separates them (grey <= threshold is the dark class)
    dark, bright = np.unique(res.grey)
    assert res.otsu and dark <= res.threshold < bright


def test_default_tolerance(tmp_path):
    res = silhouette.corner_vertices(draw(tmp_path, "sq", SHAPES["square"]), PX_MM)
    d_eq = math.sqrt(4.0 * res.mask_area_mm2 / PX_MM**2 / math.pi)
    assert res.tolerance_px == pytest.approx(max(1.5, 0.015 * d_eq))
    res2 = silhouette.corner_vertices(tmp_path / "sq.png", PX_MM, tolerance=3.0)
    assert res2.tolerance_px == 3.0 and res2.n_vertices == 4


def test_concave_and_holes(tmp_path):
    """An L-shape (one reflex corner) with a hole and specks: the hole is filled, specks dropped."""
    ell = np.array([[40, 40], [200, 40], [200, 100], [110, 100], [110, 200], [40, 200]], float)
    m = raster(ell)
    m[60:70, 60:70] = False           # a hole inside
    m[5:8, 220:223] = True            # specks of particle colour
    m[230:232, 10:12] = True
    path = save(tmp_path / "ell.png", np.where(m, 0.2, 0.8))
    mask = silhouette.load_mask(path)
    assert mask.sum() == raster(ell).sum()
    res = silhouette.corner_vertices(path, PX_MM)
    check_result(res, ell)
    assert sorted(np.round(res.polygon.interior_angles).astype(int)) == [90] * 5 + [270]


def test_rgba_transparent_background(tmp_path):
    """A cut-out: opaque particle, transparent background whose colour is the particle's."""
    true_px = SHAPES["pentagon"]
    m = raster(true_px)
    rgba = np.zeros((H, W, 4))
    rgba[..., :3] = 0.3
    rgba[..., 3] = np.where(m, 1.0, 0.0)
    path = tmp_path / "cutout.png"
    plt.imsave(path, rgba)
    res = silhouette.corner_vertices(path, PX_MM)
    assert res.particle == "opaque"
    check_result(res, true_px)


def test_rgba_transparent_pixels_are_background(tmp_path):
    """Dark particle on a light card; dark but transparent margins on three sides are ignored."""
    true_px = SHAPES["pentagon"]
    m = raster(true_px)
    rgba = np.ones((H, W, 4))
    rgba[..., :3] = np.where(m, 0.1, 0.9)[..., None]
    margin = np.zeros((H, W), bool)
    margin[:, :30] = margin[:30] = margin[-30:] = True
    assert not (margin & m).any()
    rgba[margin] = 0.0                # black, alpha 0
    path = tmp_path / "margins.png"
    plt.imsave(path, rgba)
    res = silhouette.corner_vertices(path, PX_MM)
    assert res.particle == "dark"
    check_result(res, true_px)
    # taken as opaque, the black margins would make the dark side the background
    rgba[..., 3] = 1.0
    plt.imsave(path, rgba)
    with pytest.raises(SilhouetteError, match="touches the image border"):
        silhouette.corner_vertices(path, PX_MM)


def test_greyscale_png(tmp_path):
    true_px = SHAPES["rhombus"]
    grey = np.where(raster(true_px), 40, 220)
    res = silhouette.corner_vertices(write_grey_png(tmp_path / "grey.png", grey), PX_MM)
    check_result(res, true_px)


def test_invert_and_threshold(tmp_path):
    path = draw(tmp_path, "sq", SHAPES["square"])            # dark on light
    auto = silhouette.load_mask(path)
    assert np.array_equal(silhouette.load_mask(path, invert=False), auto)
    assert np.array_equal(silhouette.load_mask(path, threshold=0.3), auto)
    # forcing the light side takes the background, which touches the border
    with pytest.raises(SilhouetteError, match="touches the image border"):
        silhouette.load_mask(path, invert=True)
    with pytest.raises(SilhouetteError, match="threshold"):
        silhouette.load_mask(path, threshold=1.5)


def test_trace_outline_rectangle():
    mask = np.zeros((10, 12), bool)
    mask[2:6, 3:9] = True                                    # rows 2-5, columns 3-8
    out = silhouette.trace_outline(mask)
    # marching squares: the four corners cut, 8 points, CCW, x right / y up
    assert out.shape == (8, 2)
    assert out[:, 0].min() == 3 and out[:, 0].max() == 9
    assert out[:, 1].min() == 10 - 6 and out[:, 1].max() == 10 - 2
    x, y = out[:, 0], out[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(mask.sum() - 0.5)            # positive: CCW
    assert not Polygon.from_vertices(out).was_clockwise


def test_a_pocket_open_only_through_a_diagonal_pinch_is_filled():
    """A ring whose right wall steps out by a pixel, touching the step only at a corner: the inside
    reaches the outside only diagonally, so it is a hole and is filled; the outline goes once round the
    filled block (52 pixels; marching squares cuts 1/8 px^2 at each of its 5 convex corners and adds
    1/8 at its concave one)."""
    m = np.zeros((12, 12), bool)
    m[2, 2:9] = m[2:9, 2] = m[8, 2:10] = m[2:6, 8] = m[6:9, 9] = True
    filled = np.zeros_like(m)
    filled[2:9, 2:9] = filled[6:9, 9] = True
    assert np.array_equal(silhouette._largest_filled(m), filled)
    out = silhouette.trace_outline(m)
    x, y = out[:, 0], out[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == 52 - 5 / 8 + 1 / 8
    assert len(np.unique(out, axis=0)) == len(out)


def test_simplify_closed_outline():
    rng = np.random.default_rng(3)
    corners = np.array([[0, 0], [100, 0], [100, 60], [0, 60]], float)
    dense = np.concatenate([np.linspace(a, b, 80, endpoint=False)
                            for a, b in zip(corners, np.roll(corners, -1, axis=0))])
    dense = np.roll(dense + rng.uniform(-0.4, 0.4, dense.shape), 37, axis=0)   # start mid-edge
    v = silhouette.simplify(dense, 1.5)
    assert len(v) == 4
    assert nearest(v, corners).max() < 1.0
    # a point with an interior angle within a few degrees of 180 is dropped
    tri = np.array([[0, 0], [50, 1.5], [100, 0], [50, 80]], float)
    assert len(silhouette.simplify(tri, 1.0)) == 3
    assert len(silhouette.simplify(tri, 1.0, collinear_deg=1.0)) == 4


def test_refused_images(tmp_path):
    # particle touching the border
    shifted = SHAPES["square"] - [55, 0]
    path = draw(tmp_path, "cut", shifted)
    with pytest.raises(SilhouetteError, match="cut.png.*touches the image border.*cut off"):
        silhouette.corner_vertices(path, PX_MM)
    # uniform image
    path = save(tmp_path / "flat.png", np.full((50, 60), 0.4))
    with pytest.raises(SilhouetteError, match="flat.png.*uniform"):
        silhouette.load_mask(path)
    # fully transparent
    path = tmp_path / "clear.png"
    plt.imsave(path, np.zeros((20, 20, 4)))
    with pytest.raises(SilhouetteError, match="clear.png.*empty"):
        silhouette.load_mask(path)
    # missing file, not a PNG
    with pytest.raises(SilhouetteError, match="nothere.png: file not found"):
        silhouette.load_mask(tmp_path / "nothere.png")
    (tmp_path / "text.png").write_text("not an image\n")
    with pytest.raises(SilhouetteError, match="text.png: not a PNG"):
        silhouette.load_mask(tmp_path / "text.png")
    # too small
    m = np.zeros((40, 40), bool)
    m[18:24, 18:24] = True
    path = save(tmp_path / "tiny.png", np.where(m, 0.0, 1.0))
    with pytest.raises(SilhouetteError, match="tiny.png.*36 pixels.*at least 50"):
        silhouette.load_mask(path)
    # bad pixel size, bad tolerance
    good = draw(tmp_path, "sq", SHAPES["square"])
    with pytest.raises(SilhouetteError, match="pixel size"):
        silhouette.corner_vertices(good, 0.0)
    with pytest.raises(SilhouetteError, match="tolerance"):
        silhouette.corner_vertices(good, PX_MM, tolerance=-1.0)
    assert issubclass(SilhouetteError, ValueError)


def test_invalid_polygon_fallbacks(tmp_path, monkeypatch):
    path = draw(tmp_path, "sq", SHAPES["square"])
    # a refinement that crosses two vertices: the unrefined corners are used instead
    monkeypatch.setattr(silhouette, "_refine", lambda p, idx, tol: p[idx][[0, 2, 1, 3]])
    res = silhouette.corner_vertices(path, PX_MM)
    check_result(res, SHAPES["square"])
    monkeypatch.undo()
    # a simplification that is never valid: smaller tolerances are tried, then a clear error
    tried = []

    def bow_tie(p, tol, collinear_deg):
        tried.append(tol)
        return np.array([0, len(p) // 2, len(p) // 4, 3 * len(p) // 4])

    monkeypatch.setattr(silhouette, "_simplify_idx", bow_tie)
    with pytest.raises(SilhouetteError, match="sq.png: the simplified outline is not a valid polygon.*intersect"):
        silhouette.corner_vertices(path, PX_MM, tolerance=2.0)
    assert tried[0] == 2.0 and tried[-1] == 0.5 and tried == sorted(tried, reverse=True)


@pytest.mark.parametrize("suffix", [".csv", ".json"])
def test_vertex_file_round_trip(tmp_path, suffix):
    res = silhouette.corner_vertices(draw(tmp_path, "pent", SHAPES["pentagon"]), PX_MM)
    out = silhouette.write_vertices(tmp_path / f"sub/vertices{suffix}", res.vertices_mm, comment="from pent.png")
    v = impact.read_vertices(str(out))
    np.testing.assert_array_equal(v, res.vertices_mm)
    assert list(tmp_path.joinpath("sub").iterdir()) == [out]         # no temporary file left
    # a case file that uses it, the path relative to the case file
    toml = tmp_path / "sub" / "case.toml"
    toml.write_text(f'[particle]\nshape = "polygon"\nvertices_file = "vertices{suffix}"\n')
    poly = impact.build_polygon(case.load(toml)["particle"])
    assert poly.shape_factor == pytest.approx(res.shape_factor)
    np.testing.assert_allclose(poly.vertices, res.vertices_mm * 1e-3)


def test_cli(tmp_path, capsys):
    img = draw(tmp_path, "rh", SHAPES["rhombus"], light_on_dark=True)
    out, plot = tmp_path / "v.csv", tmp_path / "outline.png"
    rc = silhouette.main([str(img), "--pixel-size-mm", "0.01", "--out", str(out), "--plot", str(plot)])
    text = capsys.readouterr().out
    assert rc == 0
    assert "vertices: 4" in text and "shape factor: 0.68" in text and "mm^2" in text
    assert "orientation as pictured" in text
    assert len(impact.read_vertices(str(out))) == 4
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # forcing the wrong side: a one-line error, exit 2
    rc = silhouette.main([str(img), "--pixel-size-mm", "0.01", "--no-invert", "--out", str(tmp_path / "x.csv")])
    cap = capsys.readouterr()
    assert rc == 2 and cap.err.count("\n") == 1 and "touches the image border" in cap.err
    assert not (tmp_path / "x.csv").exists()


def test_cli_subprocess(tmp_path):
    img = draw(tmp_path, "tri", SHAPES["triangle"])
    out = tmp_path / "tri.csv"
    cmd = [sys.executable, "-m", "erosion.geometry.silhouette"]
    ok = subprocess.run(cmd + [str(img), "--pixel-size-mm", "0.02", "--out", str(out)],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert "vertices: 3" in ok.stdout and out.is_file()
    bad = subprocess.run(cmd + [str(tmp_path / "missing.png"), "--pixel-size-mm", "0.02"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert "missing.png: file not found" in bad.stderr
    assert "Traceback" not in bad.stderr and bad.stderr.count("\n") == 1


def test_without_scikit_image_the_error_names_the_extra(tmp_path, monkeypatch, capsys):
    img = draw(tmp_path, "sq", SHAPES["square"])
    for name in ("skimage", "skimage.filters", "skimage.measure"):
        monkeypatch.setitem(sys.modules, name, None)  # an import of it raises ImportError
    with pytest.raises(silhouette.MissingExtraError, match=r"scikit-image.*pip install 'erosion\[silhouette\]'"):
        silhouette.corner_vertices(img, PX_MM)
    with pytest.raises(ImportError, match="silhouette"):
        silhouette.trace_outline(np.ones((3, 3), bool))
    assert silhouette.main([str(img), "--pixel-size-mm", "0.01", "--out", str(tmp_path / "v.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "erosion[silhouette]" in err and not (tmp_path / "v.csv").exists()
