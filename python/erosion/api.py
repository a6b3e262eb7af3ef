"""The public Python API: load a case, run it, read its results (docs/api.md).

    import erosion
    case = erosion.load_case("default", target={"spacing_mm": 0.2})
    res = erosion.run(case, out="runs/coarse", threads=2)
    res.summary["rebound_speed"], res.history["omega"], res.frames[-1]["eps_p"]
    res = erosion.open_results("runs/coarse")          # the same, later

    study = erosion.sweep("study", vary={"particle": ["B"], "impact.orientation_deg": [0, 30]},
                          sets={"target.spacing_mm": 0.02}, out="runs/s")
    study.table["energy_loss"], study.results(0).summary

Everything here is a thin layer over the modules that the command-line tools
use (``case``, ``impact``, ``sweep``), so a notebook and ``python -m
erosion.run`` give the same files and numbers. Errors in the input are
:class:`erosion.case.CaseError`; errors inside the core are
:class:`erosion.core.CoreError`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = ["load_case", "run", "open_results", "Results", "Frame", "sweep", "open_study", "Study"]


# ---------------------------------------------------------------- cases
def _flatten(overrides: dict) -> dict:
    """Keyword overrides as TABLE.KEY -> value.

    Accepted spellings: ``target={"spacing_mm": 0.1}`` (a table and its keys),
    ``target__spacing_mm=0.1`` (a double underscore for the dot) and
    ``**{"target.spacing_mm": 0.1}``. Top-level keys (``name``) stay as they are."""
    out = {}
    for k, v in overrides.items():
        if isinstance(v, Mapping):
            for kk, vv in v.items():
                out[f"{k}.{kk}"] = vv
        else:
            out[k.replace("__", ".", 1)] = v
    return out


def load_case(path_or_name="default", **overrides) -> dict:
    """The resolved impact case (every default filled in and checked) of a built-in
    case name (``erosion.run --list``) or a TOML case file, with overrides applied
    as ``--set`` does. Raises CaseError naming any bad key or value."""
    from . import case as casemod

    if isinstance(path_or_name, Mapping):
        c = casemod.resolve(json.loads(json.dumps(dict(path_or_name))))
    else:
        c = casemod.load(path_or_name)
    for k, v in _flatten(overrides).items():
        c = casemod.apply_set(c, k, v)
    return c


def run(case="default", out=None, threads: int | None = None, progress: bool = True, resume: bool = False,
        figures: bool = True) -> "Results":
    """Run an impact case (a dict from :func:`load_case`, a built-in name or a TOML
    path) into ``out`` (default ``runs/NAME``) and return its :class:`Results`.

    ``progress=False`` prints nothing; ``figures=False`` skips the PNG figures and
    the animation; ``resume=True`` continues from the checkpoint in ``out``."""
    from .impact import run_impact

    c = load_case(case) if not isinstance(case, Mapping) else load_case(case)
    if not figures:
        c["output"]["gif"] = None
    out = Path(out) if out is not None else Path("runs") / c["name"]
    run_impact(c, out, quiet=not progress, resume=resume, threads=threads)
    return Results(out)


# ---------------------------------------------------------------- results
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
        from .io import sequence_index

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
        from .case import CaseError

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

    def body_outline(self, k: int = -1) -> np.ndarray:
        """World coordinates (nv, 2) [m] of the particle's outline at frame k."""
        h = self._group("body")
        if "frame_body_state" not in h:
            raise ValueError(f"{self.path}: no rigid body (not an impact run)")
        from .geometry import pose

        b = h["frame_body_state"][k]
        return pose(h["vertices_body_frame"], b[0], b[1], b[4])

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


def open_results(dir_or_h5) -> Results:
    """The :class:`Results` of a finished run directory (or its results.h5)."""
    return Results(dir_or_h5)


# ---------------------------------------------------------------- studies
class Study:
    """A study directory written by ``erosion.sweep``: ``table`` (a numpy structured
    array, one row per case), ``rows`` (dicts), ``dataframe()`` (pandas, when
    installed) and ``results(case_id or label)``."""

    def __init__(self, out):
        from . import sweep as sweepmod
        from .case import CaseError

        self.dir = Path(out)
        csv = self.dir / "sweep.csv"
        if not csv.is_file():
            raise CaseError(f"{out}: no sweep.csv (is it a study directory?)")
        self.rows = sweepmod.read_table(csv)
        self.table = _structured(self.rows)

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
                    from .case import CaseError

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


def sweep(case="study", vary: dict | None = None, sets: dict | None = None, out=None, workers: int | None = None,
          threads: int = 1, figures: bool = True, progress: bool = True) -> Study:
    """Run (or resume) a study: one impact per combination of ``vary``'s values.

    ``vary`` maps a case key (``impact.orientation_deg``) or ``particle`` (A, B, C)
    to a list of values; ``sets`` applies to every case, as ``--set`` does.
    With no ``vary``, the paper's orientation sweep -180..180 step 30."""
    from . import sweep as sweepmod

    base = load_case(case)
    vary = {sweepmod.ALIASES.get(k, k): list(v) for k, v in (vary or {}).items()}
    if not any(k != "particle" for k in vary):
        vary["impact.orientation_deg"] = sweepmod.parse_values("orientation", "-180:180:30")
    cases = sweepmod.build_cases(base, vary, _flatten(sets or {}))
    out = Path(out) if out is not None else Path("runs") / f"sweep-{base['name']}"
    sweepmod.run_study(cases, out, workers=workers, threads=threads, quiet=not progress, figures=figures)
    return Study(out)


def open_study(out) -> Study:
    """The :class:`Study` of a study directory."""
    return Study(out)


def callable_module(module_name: str, target):
    """Make the module ``module_name`` callable as ``target`` (a function of this
    module): ``erosion.run`` is both the CLI module and :func:`run`."""
    import sys
    import types

    class _CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return target(*args, **kwargs)

    sys.modules[module_name].__class__ = _CallableModule
