"""The on-disk frame store of impact runs (erosion.io.files.FrameStore)."""

import numpy as np
import pytest

from erosion.io import files as io


def _fields(k, n=50):
    rng = np.random.default_rng(k)
    return {"x": rng.random((2, n)), "eps_p": rng.random(n), "itype": np.ones(n, dtype=np.int32)}


def test_frames_round_trip_lazily(tmp_path):
    fs = io.FrameStore(tmp_path / "frames.partial")
    assert len(fs) == 0 and not (tmp_path / "frames.partial").exists()  # nothing on disk before a frame
    for k in range(4):
        fs.append(10 * k, 1e-6 * k, _fields(k), np.full(10, float(k)))
    assert len(fs) == 4
    step, t, f, b = fs[-1]
    assert (step, t) == (30, 3e-6) and b[0] == 3.0
    assert f._data is None  # not read yet
    np.testing.assert_array_equal(f["x"], _fields(3)["x"])
    assert f["itype"].dtype == np.int32 and set(f) == {"x", "eps_p", "itype"}
    assert [s for s, *_ in fs[1::2]] == [10, 30]
    assert [s for s, *_ in fs] == [0, 10, 20, 30]
    np.testing.assert_array_equal(io.body_states(fs)[:, 0], [0, 1, 2, 3])
    with pytest.raises(IndexError):
        fs[4]
    fs.clear()
    assert len(fs) == 0 and not (tmp_path / "frames.partial").exists()


def test_reopened_from_a_checkpoint_drops_later_frames(tmp_path):
    d = tmp_path / "frames.partial"
    fs = io.FrameStore(d)
    for k in range(3):
        fs.append(k, float(k), _fields(k), np.zeros(10))
    meta = fs.meta()[:2]  # the checkpoint was written before the third frame
    again = io.FrameStore(d, meta)
    assert len(again) == 2 and not (d / "frame_000002.npz").exists()
    np.testing.assert_array_equal(again[1][2]["eps_p"], _fields(1)["eps_p"])
    again.append(2, 2.0, _fields(7), np.zeros(10))
    np.testing.assert_array_equal(again[2][2]["eps_p"], _fields(7)["eps_p"])
    (d / "frame_000001.npz").unlink()
    with pytest.raises(FileNotFoundError, match="frame_000001"):
        io.FrameStore(d, meta)


def test_a_checkpoint_with_the_frames_inside_is_read(tmp_path):
    """Checkpoints of earlier versions kept (step, time, fields, body) tuples."""
    old = [(k, float(k), _fields(k), np.full(10, float(k))) for k in range(2)]
    fs = io.FrameStore(tmp_path / "f", old)
    assert len(fs) == 2
    np.testing.assert_array_equal(fs[1][2]["x"], _fields(1)["x"])
