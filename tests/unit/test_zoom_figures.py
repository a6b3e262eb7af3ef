"""Figures one can read: crater zoom with a stated exaggeration, animation frames over the contact."""

import numpy as np
import pytest

from erosion.plots import animation, impact as plots
from erosion import case
from erosion.impact import driver as impact


def test_nice_exaggeration_is_round_and_never_more_than_asked():
    assert plots.nice_exaggeration(100.0, 10.0, ratio=0.4) == 2      # asked 4
    assert plots.nice_exaggeration(1000.0, 1.0, ratio=0.4) == 200    # asked 400
    assert plots.nice_exaggeration(60e-6, 25e-6, ratio=0.4) == 1     # already tall enough
    assert plots.nice_exaggeration(1.0, 0.0) == 1
    for x, y in ((7.0, 0.013), (3e-3, 2e-6), (1.0, 0.3)):
        ve = plots.nice_exaggeration(x, y)
        assert ve >= 1 and ve * y <= 0.4 * x * (1 + 1e-9) or ve == 1
        assert str(ve).lstrip("0")[0] in "125"


def test_crater_window_holds_the_crater_with_margins():
    d = 5e-6
    xc = np.arange(-1e-3, 1e-3, d) + d / 2
    ys = np.zeros_like(xc)
    dip = (xc > -0.47e-3) & (xc < -0.43e-3)
    ys[dip] = -10e-6
    a, b = plots.crater_window(xc, ys, d)
    assert a < -0.47e-3 - 4 * d + 1e-12 and b > -0.43e-3 + 4 * d - 1e-12
    assert b - a < 0.1e-3  # zoomed: a tenth of the 2 mm strip
    a, b = plots.crater_window(xc, np.zeros_like(xc), d)  # flat: everything
    assert a <= xc[0] and b >= xc[-1]


def test_crater_figure_shows_the_floor_under_an_overhanging_lip(tmp_path, monkeypatch):
    """With a floor below the profile under a lip, the zoom draws it and its y range holds it;
    with no overhang (yf = ys) the figure is the profile's alone."""
    d = 5e-6
    xc = np.arange(-0.2e-3, 0.2e-3, d) + d / 2
    ys = np.where(np.abs(xc) < 20e-6, -10e-6, 0.0)
    yf = np.where((xc > 5e-6) & (xc < 40e-6), -25e-6, ys)  # the floor under a lip, deeper than ys
    summary = {"crater_depth": 25e-6, "crater_length": 40e-6, "crater_area": 1e-10, "lip_height": 0.0}
    seen = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: seen.append(fig))
    for floor, drawn in ((yf, True), (ys.copy(), False)):
        plots.crater_figure(tmp_path / "c.png", xc, ys, d, np.zeros((2, 0)), summary, yf=floor)
        ax = seen[-1].axes[1]
        labels = [ln.get_label() for ln in ax.get_lines()]
        assert any("floor" in lb for lb in labels) == drawn
        assert ax.get_ylim()[0] < (-25e-6 if drawn else -10e-6) * 1e6


def test_contact_frames_cover_the_contact_evenly_and_stay_bounded(tmp_path):
    cf = animation.ContactFrames(tmp_path / "anim", target=10)
    x, ep = np.zeros((2, 5)), np.zeros(5)
    for step in range(0, 5000, 50):
        cf.offer(step, step * 1e-9, x, ep, np.zeros(10), in_contact=step >= 1000)
    assert 10 <= len(cf) <= 20
    assert cf.steps[0] == 1000  # from the first contact on
    gaps = np.diff(cf.steps)
    assert np.all(gaps == gaps[0])  # evenly spaced
    assert sorted(p.name for p in (tmp_path / "anim").iterdir()) == [f"anim_{s:09d}.npz" for s in cf.steps]
    step, t, f, body = cf[3]
    assert step == cf.steps[3] and t == pytest.approx(step * 1e-9) and f["x"].shape == (2, 5)
    # a checkpoint's meta: frames written after it are removed when it is reopened
    meta = cf.meta()
    for step in range(5000, 8000, 50):
        cf.offer(step, step * 1e-9, x, ep, np.zeros(10), in_contact=True)
    again = animation.ContactFrames(tmp_path / "anim", target=10, meta=meta)
    assert set(again.steps) <= set(meta["steps"]) and len(again) >= len(meta["steps"]) // 2
    assert sorted(p.name for p in (tmp_path / "anim").iterdir()) == [f"anim_{s:09d}.npz" for s in again.steps]
    again.clear()
    assert not (tmp_path / "anim").exists()


def test_impact_gif_has_sixty_frames_or_more_over_the_contact(tmp_path):
    from PIL import Image

    c = case.load("study")
    # a frame is offered after each 50-step chunk from the first contact on; at 10 um this small
    # case ends 1 us after its contact (41 chunks): 3 us of flight after it give it > 60 chunks
    for k, v in {"target.spacing_mm": 0.01, "target.length_mm": 0.6, "target.depth_mm": 0.15,
                 "impact.x_mm": -0.2, "numerics.quiet_time": 3e-6}.items():
        c = case.apply_set(c, k, v)
    s = impact.run_impact(c, tmp_path, quiet=True, threads=1)
    with Image.open(tmp_path / "impact.gif") as im:
        assert im.n_frames >= 60
    assert not (tmp_path / "anim.partial").exists()
    assert s["n_steps"] > 0
