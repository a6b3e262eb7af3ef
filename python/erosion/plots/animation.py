"""Frames for the impact animation, taken over the contact, apart from results.h5.

results.h5 keeps ``output.frames`` frames spread over the whole run (the default
case's 40 frames over 1 ms put 3 in its 58 us run). The animation needs
many more over the contact. ``ContactFrames`` takes a light frame (positions and
plastic strain as float32, the body state) every few chunks from the first
contact to the end of the run, on disk in ``DIR/anim.partial/`` (one .npz per
frame, written atomically), and halves them whenever it holds more than twice
its target: it ends with between ``target`` and ``2 target`` frames evenly
spaced in steps, whatever the length of the contact, with one frame's fields
in memory at a time. A checkpoint keeps ``meta()``; resuming removes the
frames written after it (and does without those thinned out after it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import files as io


class ContactFrames:
    def __init__(self, directory, target: int = 80, meta: dict | None = None):
        self.dir = Path(directory)
        self.target = int(target)
        self.started = False
        self.stride = 1        # record every stride-th offer after the first contact
        self.offers = 0        # offers since the first contact
        self.steps: list[int] = []
        if meta is not None:
            self.started, self.stride, self.offers = bool(meta["started"]), int(meta["stride"]), int(meta["offers"])
            # frames thinned out after the checkpoint are gone: the animation keeps the others
            self.steps = [int(k) for k in meta["steps"] if self._path(int(k)).is_file()]
            for f in self.dir.glob("anim_*.npz"):
                if int(f.stem.split("_")[1]) not in self.steps:
                    f.unlink()  # written after the checkpoint

    def _path(self, step: int) -> Path:
        return self.dir / f"anim_{step:09d}.npz"

    def meta(self) -> dict:
        return {"started": self.started, "stride": self.stride, "offers": self.offers, "steps": list(self.steps)}

    def offer(self, step: int, time: float, x, eps_p, body_state, in_contact: bool) -> None:
        """Called after every chunk; records from the first chunk with a contact on."""
        if not self.started:
            if not in_contact:
                return
            self.started = True
        k = self.offers
        self.offers += 1
        if k % self.stride:
            return
        self.dir.mkdir(parents=True, exist_ok=True)
        with io.atomic_path(self._path(step)) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, x=np.asarray(x, dtype=np.float32), eps_p=np.asarray(eps_p, dtype=np.float32),
                         body=np.asarray(body_state, dtype=float), time=float(time))
        self.steps.append(int(step))
        if len(self.steps) > 2 * self.target:  # keep every other one, record half as often
            for s in self.steps[1::2]:
                self._path(s).unlink()
            self.steps = self.steps[0::2]
            self.stride *= 2

    def __len__(self) -> int:
        return len(self.steps)

    def __getitem__(self, k: int):
        """io.FrameRecord (step, time, {"x", "eps_p"}, body) of frame k (in step order), read from its file."""
        s = self.steps[k]
        with np.load(self._path(s)) as z:
            return io.FrameRecord(s, float(z["time"]), {"x": z["x"].astype(float), "eps_p": z["eps_p"].astype(float)},
                                  z["body"])

    def clear(self) -> None:
        for f in self.dir.glob("anim_*.npz"):
            f.unlink()
        self.steps = []
        try:
            self.dir.rmdir()
        except OSError:
            pass
