"""The results readers: a run's directory (:class:`Results`, lazy :class:`Frame` records)
and a study's (:class:`Study`). ``erosion.open_results`` and ``erosion.open_study``
(docs/api.md) are these; they read only files, so they sit below the drivers
(``impact``, ``run``, ``sweep``), which return them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .errors import CaseError
from .io.studytable import read_table


class Frame(Mapping):
    """One stored frame: ``.step``, ``.time`` and its fields by name (``frame["x"]``,
    read from results.h5 when first used). Vectors are (n, 3)."""

    def __init__(self, path: Path, group: str):
        import h5py

        self._path, self._group = path, group
        with h5py.File(path, "r") as f:
            g = f[group]
            self.step = int(g.attrs["step"])
            self.time = float(g.attrs["time"])
            self._names = list(g)
        self._cache: dict = {}

    def __getitem__(self, name):
        if name not in self._cache:
            if name not in self._names:
                raise KeyError(f"no field {name!r} in frame {self._group}; fields: {', '.join(self._names)}")
            import h5py

            with h5py.File(self._path, "r") as f:
                self._cache[name] = f[self._group][name][...]
        return self._cache[name]

    def __iter__(self):
        return iter(self._names)

    def __len__(self):
        return len(self._names)

    def __repr__(self):
        return f"Frame(step={self.step}, time={self.time:.4g}, fields={self._names})"


class _Frames(Sequence):
    def __init__(self, path: Path, names: list):
        self._path, self._names = path, names
        self._frames: dict = {}

    def __len__(self):
        return len(self._names)

    def __getitem__(self, k):
        from .io.files import sequence_index

        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        k = sequence_index(k, len(self))
        if k not in self._frames:
            self._frames[k] = Frame(self._path, f"frames/{self._names[k]}")
        return self._frames[k]


class Results:
    """The results of one run, from its directory (or its results.h5).

    * ``summary``: summary.json as a dict (None when there is none);
    * ``case``: the resolved case the run was made with;
    * ``history``: per-step columns by name (impact runs: the rigid body's
      ``time``, ``xc``, ``omega``, ... of ``/body``; solid cases: ``/history``);
    * ``frames``: a lazy sequence of :class:`Frame`;
    * ``crater_profile()``, ``body_outline(k)`` and the figure methods
      ``plot_crater(ax)``, ``plot_trajectory(ax)``, ``plot_field(name, ax)``.
    """

    def __init__(self, dir_or_h5):
        p = Path(dir_or_h5)
        h5 = p if p.suffix == ".h5" else p / "results.h5"
        if not h5.is_file():
            raise CaseError(f"{dir_or_h5}: no results.h5 (is it a finished run directory?)")
        self.path = h5
        self.dir = h5.parent
        import h5py

        try:
            with h5py.File(h5, "r") as f:
                self.case = json.loads(f.attrs["case_json"]) if "case_json" in f.attrs else {}
                self._frame_names = sorted(f["frames"]) if "frames" in f else []
                self._groups = set(f)
        except (OSError, ValueError, KeyError) as exc:
            raise CaseError(f"{h5}: not a readable erosion results file ({exc})") from None
        s = self.dir / "summary.json"
        self.summary = json.loads(s.read_text()) if s.is_file() else None
        self.frames = _Frames(h5, self._frame_names)
        self._history = None

    def __repr__(self):
        name = self.case.get("name", self.case.get("case", "?"))
        return f"Results({str(self.dir)!r}, case={name!r}, frames={len(self.frames)})"

    def _group(self, name) -> dict:
        import h5py

        with h5py.File(self.path, "r") as f:
            return {k: f[name][k][...] for k in f[name]} if name in f else {}

    @property
    def history(self) -> dict:
        """Per-step columns by name (see docs/results.md)."""
        if self._history is None:
            g = self._group("body" if "body" in self._groups else "history")
            n = len(g.get("time", ()))
            # per-step columns only (/body also holds the outline and the frames' body states)
            self._history = {k: a for k, a in g.items()
                             if k not in ("vertices_body_frame", "frame_body_state") and a.shape[:1] == (n,)}
        return self._history

    def crater_profile(self):
        """(x, y) of the final surface profile [m]; y = 0 is the undeformed surface."""
        c = self._group("crater")
        if not c:
            raise ValueError(f"{self.path}: no crater profile (not an impact run)")
        return c["x"], c["y"]

    def crater_floor(self):
        """(x, y) of the final exposed floor [m]: the profile, except under a lip that overhangs
        the crater, where it is the floor beneath the lip (the summary's crater_depth is read
        from it; docs/model.md). Runs made before it was written have none."""
        c = self._group("crater")
        if "y_floor" not in c:
            raise ValueError(f"{self.path}: no crater floor (an impact run made before it was written)")
        return c["x"], c["y_floor"]

    def body_outline(self, k: int = -1) -> np.ndarray:
        """World coordinates (nv, 2) [m] of the particle's outline at frame k."""
        h = self._group("body")
        if "frame_body_state" not in h:
            raise ValueError(f"{self.path}: no rigid body (not an impact run)")
        import h5py

        from .geometry.polygon import pose

        with h5py.File(self.path, "r") as f:  # the slots' names, as the run wrote them
            b = dict(zip(_text(f["body"].attrs["columns_frame_body_state"]).split(), h["frame_body_state"][k]))
        return pose(h["vertices_body_frame"], b["xc"], b["yc"], b["theta"])

    # -- figures (matplotlib axes in, axes out)
    def plot_crater(self, ax=None, exaggeration: float = 1.0):
        """The final surface profile against the initial surface, in mm."""
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(8, 3))[1]
        x, y = self.crater_profile()
        ax.plot(x * 1e3, y * 1e3, "k-", lw=1.2, label="final surface")
        ax.axhline(0.0, color="0.6", ls="--", lw=0.8, label="initial surface")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)" + (f", x{exaggeration:g} vertical" if exaggeration != 1 else ""))
        ax.set_aspect(exaggeration)
        return ax

    def plot_trajectory(self, ax=None, n: int = 10):
        """The particle's outline at n frames and its centroid path, in mm."""
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(8, 5))[1]
        nf = len(self.frames)
        picks = sorted(set(list(range(0, nf, max(1, nf // n))) + [nf - 1]))
        cmap = plt.get_cmap("viridis")
        for j, k in enumerate(picks):
            v = self.body_outline(k)
            v = np.vstack([v, v[:1]])
            ax.plot(v[:, 0] * 1e3, v[:, 1] * 1e3, color=cmap(j / max(len(picks) - 1, 1)), lw=1)
        h = self.history
        ax.plot(h["xc"] * 1e3, h["yc"] * 1e3, "k:", lw=0.8)
        x, y = self.crater_profile()
        ax.plot(x * 1e3, y * 1e3, "k-", lw=1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        return ax

    def plot_field(self, name: str = "eps_p", frame: int = -1, ax=None, **scatter):
        """A nodal field of one frame as coloured nodes (mm)."""
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(8, 4))[1]
        f = self.frames[frame]
        x = f["x"]
        sc = ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, c=f[name], s=scatter.pop("s", 2), **scatter)
        ax.figure.colorbar(sc, ax=ax, label=name)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{name}, t = {f.time * 1e6:.1f} us")
        return ax


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def open_results(dir_or_h5) -> Results:
    """The :class:`Results` of a finished run directory (or its results.h5)."""
    return Results(dir_or_h5)


class Study:
    """A study directory written by ``erosion.sweep``: ``table`` (a numpy structured
    array, one row per case), ``rows`` (dicts), ``dataframe()`` (pandas, when
    installed) and ``results(case_id or label)``."""

    def __init__(self, out):
        self.dir = Path(out)
        csv = self.dir / "sweep.csv"
        if not csv.is_file():
            raise CaseError(f"{out}: no sweep.csv (is it a study directory?)")
        self.rows = read_table(csv)
        self.table = _structured(self.rows)
        ens = self.dir / "ensemble.csv"
        #: with realisations (--realisations N > 1): a row per case and model with the means,
        #: 95 % intervals and probabilities of its realisations (docs/sweep.md); else None
        self.ensemble = _structured(read_table(ens)) if ens.is_file() else None

    def __len__(self):
        return len(self.rows)

    def __repr__(self):
        return f"Study({str(self.dir)!r}, cases={len(self.rows)})"

    def dataframe(self):
        """The table as a pandas DataFrame (pandas must be installed)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Study.dataframe() needs pandas (pip install pandas); "
                              "Study.table is the same data as a numpy structured array") from None
        return pd.DataFrame(self.rows)

    def results(self, which) -> Results:
        """The Results of one case, by case_id (int) or label (str)."""
        for r in self.rows:
            if r["case_id"] == which or r["label"] == which:
                if r.get("status") != "done":
                    raise CaseError(f"case {r['label']} of {self.dir} has no results: {r.get('error', '')}")
                return Results(self.dir / "cases" / str(r["label"]))
        raise KeyError(f"no case {which!r} in {self.dir}")


def _structured(rows: list) -> np.ndarray:
    cols = list(dict.fromkeys(k for r in rows for k in r))
    dtype = []
    for c in cols:
        vals = [r.get(c, "") for r in rows]
        if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in vals):
            dtype.append((c, np.int64))
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            dtype.append((c, np.float64))
        else:
            dtype.append((c, f"U{max([len(str(v)) for v in vals] + [1])}"))
    return np.array([tuple(r.get(c, "") for c in cols) for r in rows], dtype=dtype)


def open_study(out) -> Study:
    """The :class:`Study` of a study directory."""
    return Study(out)
