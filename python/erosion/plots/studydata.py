"""What the study's figures read of a case: its folder's results.h5 (CaseData: the final nodes,
the crater profile, the particle's history) and its impact zone (erosion.plots.study)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..geometry.polygon import pose

MM, US = 1e3, 1e6  # m -> mm, s -> us


# ---------------------------------------------------------------- reading a case
class CaseData:
    """What the figures need from out/cases/<label>/results.h5 (read once)."""

    def __init__(self, folder: Path):
        import h5py

        self.folder = Path(folder)
        with h5py.File(self.folder / "results.h5", "r") as f:
            case = json.loads(f.attrs["case_json"]) if "case_json" in f.attrs else {}
            tgt = case.get("target", {})
            names = sorted(f["frames"])
            g0, g1 = f["frames"][names[0]], f["frames"][names[-1]]
            x0 = g0["x"][:]
            self.x = g1["x"][:, :2]
            self.eps_p = g1["eps_p"][:] if "eps_p" in g1 else np.zeros(len(self.x))
            self.itype = g1["itype"][:] if "itype" in g1 else np.ones(len(self.x), dtype=int)
            self.t_final_frame = float(g1.attrs.get("time", np.nan))
            self.d = float(tgt.get("spacing_mm", np.nan)) / MM
            if not np.isfinite(self.d):
                xs = np.unique(np.round(x0[:, 0], 12))
                self.d = float(np.median(np.diff(xs))) if xs.size > 1 else 1e-5
            self.length = float(tgt.get("length_mm", np.nan)) / MM
            if not np.isfinite(self.length):
                self.length = float(np.ptp(x0[:, 0]) + self.d)
            # the undeformed surface: top of the initial lattice + d/2 (0 when the lattice fits the depth)
            self.y_surface = float(x0[:, 1].max() + self.d / 2)
            self.x_impact = float(case.get("impact", {}).get("x_mm", np.nan)) / MM
            self.crater_x = f["crater/x"][:] if "crater" in f else np.array([])
            self.crater_y = f["crater/y"][:] if "crater" in f else np.array([])
            b = f["body"] if "body" in f else None
            if b is not None:
                fbs = b["frame_body_state"][:]
                cols = b.attrs["columns_frame_body_state"]
                slot = {k: i for i, k in enumerate((cols.decode() if isinstance(cols, bytes) else str(cols)).split())}
                self.body0 = fbs[0]
                self.verts = b["vertices_body_frame"][:]
                self.time = np.concatenate([[0.0], b["time"][:]])
                self.xc = np.concatenate([[fbs[0, slot["xc"]]], b["xc"][:]])
                self.yc = np.concatenate([[fbs[0, slot["yc"]]], b["yc"][:]])
                self.theta = np.concatenate([[fbs[0, slot["theta"]]], b["theta"][:]])
                self.omega = np.concatenate([[fbs[0, slot["omega"]]], b["omega"][:]])
                self.direction = 1.0 if fbs[0, slot["vx"]] >= 0 else -1.0
            else:
                self.body0 = None
            c = f["contact"] if "contact" in f else None
            self.direction_x = self.direction if self.body0 is not None else 1.0
            self.touched = (c["t_first"][:] >= 0) if c is not None and c["t_first"].shape[0] == len(self.x) \
                else np.zeros(len(self.x), bool)

    def outline(self, k: int) -> np.ndarray:
        """World vertices (nv, 2) at history row k."""
        return pose(self.verts, self.xc[k], self.yc[k], self.theta[k])

    def zone(self) -> tuple:
        """x span (m) of the impact zone: touched nodes, plastic zone, crater dip."""
        spans = []
        if self.touched.any():
            spans.append(self.x[self.touched, 0])
        ep = self.eps_p
        if ep.size and ep.max() > 1e-3:
            spans.append(self.x[ep > max(0.2 * ep.max(), 1e-3), 0])
        if self.crater_y.size:
            dip = self.crater_y < self.y_surface - self.d / 4
            if dip.any():
                xs = self.crater_x[dip]
                if np.ptp(xs) < 0.8 * self.length:  # a dip over the whole target says nothing about where
                    spans.append(xs)
        if spans:
            a = np.concatenate(spans)
            return float(a.min()), float(a.max())
        xi = self.x_impact if np.isfinite(self.x_impact) else 0.0
        return xi - 5 * self.d, xi + 5 * self.d

    def depth_window(self, x0, x1) -> tuple:
        """(deepest y of the plastic zone or crater, highest surface y) in [x0, x1], in m."""
        inx = (self.x[:, 0] >= x0) & (self.x[:, 0] <= x1)
        ep = self.eps_p
        lo = self.y_surface - 4 * self.d
        if ep.size and ep.max() > 1e-3:
            pl = inx & (ep > max(0.2 * ep.max(), 1e-3))
            if pl.any():
                lo = min(lo, float(self.x[pl, 1].min()) - 2 * self.d)
        hi = self.y_surface
        if self.crater_y.size:
            w = (self.crater_x >= x0) & (self.crater_x <= x1) & np.isfinite(self.crater_y)
            if w.any():
                lo = min(lo, float(self.crater_y[w].min()) - 3 * self.d)
                hi = max(hi, float(self.crater_y[w].max()))
        return lo, hi + 2 * self.d


def _load(out: Path, rows) -> dict:
    data = {}
    for r in rows:
        try:
            data[r["case_id"]] = CaseData(out / "cases" / str(r["label"]))
        except Exception as exc:  # noqa: BLE001 - a missing or broken file: that panel says so
            data[r["case_id"]] = exc
    return data
