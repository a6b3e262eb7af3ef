"""Figures of a parameter study (the paper's Figs. 10-14), drawn from the case folders.

``study_figures(out, table)`` writes into the study folder ``out``:

* ``sweep_morphology.png``  final surface of every case, nodes coloured by plastic strain (Figs. 10-11)
* ``sweep_profiles.png``    crater profiles y_s(x) overlaid, a panel per particle (group)
* ``sweep_energy_rake.png`` energy loss and rake angle against the swept value
* ``sweep_mechanisms.png``  mechanism map, marker shape = sense of the rebound rotation
* ``sweep_trajectories.png`` particle outlines over the final surface, coloured by time (Fig. 13)
* ``sweep_omega.png``       angular velocity against time (Fig. 14)

The x axis / legend key is the first of orientation_deg, angle_deg, speed (then
spacing_mm and any other swept column) that takes more than one value, else
case_id; the cases are grouped (rows, panels, series) by the other columns that
vary (normally the particle). Failed rows are shown as "failed" where a case
has a place of its own (morphology, trajectories, mechanism map) and left out
elsewhere.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ..geometry.polygon import pose  # noqa: E402
from .common import _save  # noqa: E402

MM, US = 1e3, 1e6  # m -> mm, s -> us

#: candidate x keys of the study figures, in order of preference
X_KEYS = ("orientation_deg", "angle_deg", "speed", "spacing_mm")
#: columns that can tell groups apart when they vary
GROUP_KEYS = ("particle", "material", "orientation_deg", "angle_deg", "speed", "spacing_mm")
KEY_TEXT = {"orientation_deg": ("initial orientation \u03b8$_i$ (deg)", "\u03b8$_i$", "\u00b0"),
            "angle_deg": ("impact angle \u03b1$_i$ (deg)", "\u03b1$_i$", "\u00b0"),
            "speed": ("impact speed V$_i$ (m/s)", "V$_i$", " m/s"),
            "spacing_mm": ("node spacing (mm)", "d", " mm"),
            "case_id": ("case", "case", "")}
MECHANISMS = ("cutting-I", "cutting-II", "ploughing", "prying-off")
MECH_COLOURS = {"cutting-I": "tab:red", "cutting-II": "tab:orange", "ploughing": "tab:blue",
                "prying-off": "tab:green", "unclassified": "0.55"}
STRAIN_CMAP = "inferno"


# ---------------------------------------------------------------- table helpers
def _num(v) -> float:
    """A table value as a float (NaN for '', None, text)."""
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _is_num_col(rows, key) -> bool:
    vals = [r.get(key, "") for r in rows]
    return all(isinstance(v, (int, float, np.integer, np.floating)) or v in ("", None) for v in vals) and \
        any(isinstance(v, (int, float, np.integer, np.floating)) for v in vals)


def _distinct(rows, key) -> list:
    seen = []
    for r in rows:
        v = r.get(key, "")
        v = _num(v) if isinstance(v, (int, float, np.integer, np.floating)) else v
        if not any(_same(v, s) for s in seen):
            seen.append(v)
    return seen


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return (a == b) or (a != a and b != b) or abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1.0)
    return a == b


def _extra_keys(rows) -> list:
    """Swept columns that are not table columns (row() adds them for --vary keys)."""
    from ..io.studytable import COLUMNS

    known = {c for c, _, _ in COLUMNS}
    keys = []
    for r in rows:
        for k in r:
            if k not in known and k not in keys:
                keys.append(k)
    return keys


def choose_keys(rows) -> tuple:
    """(x key, group keys): the swept value along x and the columns telling groups apart."""
    extra = _extra_keys(rows)
    varying = [k for k in (*GROUP_KEYS, *extra) if len(_distinct(rows, k)) > 1]
    xkey = "case_id"
    for k in (*X_KEYS, *[e for e in extra if _is_num_col(rows, e)]):
        if k in varying and _is_num_col(rows, k):
            xkey = k
            break
    groups = [k for k in varying if k != xkey]
    # an extra column that only repeats a table column (e.g. impact_orientation_deg) is no group of its own
    known = [xkey, *[g for g in groups if g in GROUP_KEYS]]
    groups = [k for k in groups if k in GROUP_KEYS or not _tied(rows, k, known)]
    return xkey, groups


def _tied(rows, key, others) -> bool:
    """Is the value of key fixed by the values of the other columns?"""
    seen = {}
    for r in rows:
        sig = tuple(str(r.get(o, "")) for o in others)
        v = str(r.get(key, ""))
        if seen.setdefault(sig, v) != v:
            return False
    return True


def _fmt_value(key, v) -> str:
    if key in KEY_TEXT:
        f = _num(v)
        if f != f:
            return "?"
        s = f"{f:g}"
        return s if key == "case_id" else f"{s}{KEY_TEXT[key][2]}"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _x_text(key, v) -> str:
    """'θi = 60°' for a panel title."""
    if key == "case_id":
        return ""
    if key in KEY_TEXT:
        return f"{KEY_TEXT[key][1]} = {_fmt_value(key, v)}"
    return f"{key} = {_fmt_value(key, v)}"


def _group_label(r, gkeys, sep=" ") -> str:
    parts = []
    for k in gkeys:
        v = r.get(k, "")
        if k == "particle":
            parts.append(str(v).replace("particle_", "particle "))
        elif k == "material" and "particle" in gkeys:
            parts.append(f"({v})")
        elif k in KEY_TEXT:
            parts.append(_x_text(k, v))
        else:
            parts.append(f"{k} = {_fmt_value(k, v)}")
    if not parts:  # nothing tells the groups apart: name the particle
        return f"{str(r.get('particle', '')).replace('particle_', 'particle ')} ({r.get('material', '')})"
    return sep.join(parts)


def _x_label(key) -> str:
    return KEY_TEXT[key][0] if key in KEY_TEXT else key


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


# ---------------------------------------------------------------- layout helpers
class Layout:
    """Cases sorted into groups (rows) and x values (columns)."""

    def __init__(self, table):
        self.all = sorted(table, key=lambda r: _num(r.get("case_id", 0)))
        self.done = [r for r in self.all if r.get("status") == "done"]
        self.xkey, self.gkeys = choose_keys(self.done if len(self.done) > 1 else self.all)
        self.groups = []  # (label, [rows sorted by x])
        for r in self.all:
            lab = _group_label(r, self.gkeys)
            for g in self.groups:
                if g[0] == lab:
                    g[1].append(r)
                    break
            else:
                self.groups.append((lab, [r]))
        for _, rs in self.groups:
            rs.sort(key=lambda r: (_num(r.get(self.xkey)), _num(r.get("case_id"))))
        xs = sorted({_num(r.get(self.xkey)) for r in self.all if np.isfinite(_num(r.get(self.xkey)))})
        self.xvalues = xs
        # what all the cases share (for the titles of a one-group study)
        ref = (self.done or self.all)[0]
        parts = []
        if "particle" not in self.gkeys:
            parts.append(_group_label(ref, ["particle", "material"] if "material" not in self.gkeys else ["particle"]))
        parts += [_x_text(k, ref.get(k)) for k in ("angle_deg", "speed") if k != self.xkey and k not in self.gkeys]
        self.fixed = ", ".join(parts)

    def colour(self, r):
        """A colour per x value (the same in every panel)."""
        n = len(self.xvalues)
        v = _num(r.get(self.xkey))
        i = next((k for k, x in enumerate(self.xvalues) if _same(x, v)), 0)
        if n <= 10:
            return plt.get_cmap("tab10")(i)
        if n <= 20:
            return plt.get_cmap("tab20")(i)
        return plt.get_cmap("viridis")(i / max(n - 1, 1))

    def grid(self, max_cols_multi=6, max_cols_single=6):
        """[(group label, [row or None, ...]), ...] per grid row, and the number of columns."""
        multi = len(self.groups) > 1
        longest = max(len(rs) for _, rs in self.groups)
        ncols = min(longest, max_cols_multi if multi else max_cols_single)
        out = []
        for lab, rs in self.groups:
            for k in range(0, len(rs), ncols):
                chunk = rs[k:k + ncols]
                out.append((lab if k == 0 else lab + " (cont.)", chunk + [None] * (ncols - len(chunk))))
        return out, ncols


def _panel_title(r, lay: Layout, data=None) -> str:
    head = f"#{int(_num(r['case_id']))}"
    xt = _x_text(lay.xkey, r.get(lay.xkey))
    if xt:
        head += "  " + xt
    if r.get("status") != "done":
        return head + "\nfailed"
    if isinstance(data, Exception):
        return head + "\nno results"
    mech = r.get("mechanism") or "unclassified"
    return f"{head}\n{mech}"


def _blank(ax, text):
    ax.set_xticks([])
    ax.set_yticks([])
    for sp in ax.spines.values():
        sp.set_color("0.8")
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=6.5, color="0.4",
            clip_on=True)


def _short_error(r) -> str:
    """The failure, wrapped to fit a small panel."""
    import textwrap

    e = str(r.get("error", "") or "failed")
    lines = textwrap.wrap(e, 26)
    if len(lines) > 4:
        lines = lines[:4]
        lines[-1] = lines[-1][:23] + "..."
    return "\n".join(lines)


def _sup(lay, text: str, one_group: bool = True) -> str:
    """A figure title, with what the cases share on a second line (one_group=False: the panel titles say it
    when there is only one group)."""
    if lay.fixed and (one_group or lay.gkeys):
        return f"{text}\n{lay.fixed}"
    return text


def _panel_grid(nrows: int, ncols: int, aspect: float, title: str, max_width: float = 15.5):
    """A figure of nrows x ncols equal-aspect panels laid out by hand (inches), with a colorbar axis.

    aspect = panel height / width. Returns fig, axs (nrows, ncols), cax, the panel width (in).
    """
    import textwrap

    L, gap, R, row_t, row_b, B = 0.85, 0.5, 1.05, 0.4, 0.42, 0.05
    pw = float(np.clip((max_width - L - R - (ncols - 1) * gap) / ncols, 1.1, 2.8 if ncols > 2 else 4.2))
    ph = pw * aspect
    if ph > 2.6:  # a tall panel: keep the height in bounds
        pw, ph = pw * 2.6 / ph, 2.6
    ph = max(ph, 0.25)
    W = L + ncols * pw + (ncols - 1) * gap + R
    if W < 6.5:  # room for the title: widen the margins
        L += (6.5 - W) / 2
        W = 6.5
    chars = max(int(W * 13.5), 30)  # what fits on a line at 10 pt
    title = "\n".join(textwrap.fill(line, chars) for line in title.split("\n"))
    T = 0.3 + 0.17 * (title.count("\n") + 1)
    H = T + nrows * (row_t + ph + row_b) + B
    fig = plt.figure(figsize=(W, H))
    axs = np.empty((nrows, ncols), dtype=object)
    for i in range(nrows):
        bottom = H - T - i * (row_t + ph + row_b) - row_t - ph
        for j in range(ncols):
            axs[i, j] = fig.add_axes(((L + j * (pw + gap)) / W, bottom / H, pw / W, ph / H))
    grid_top, grid_bot = H - T - row_t, B + row_b
    ch = min(grid_top - grid_bot, 4.0)
    cx = L + ncols * pw + (ncols - 1) * gap + 0.2
    cax = fig.add_axes((cx / W, (0.5 * (grid_top + grid_bot) - ch / 2) / H, 0.13 / W, ch / H))
    cax.tick_params(labelsize=7)
    cax.yaxis.label.set_size(8)
    fig.suptitle(title, fontsize=10, y=1 - 0.12 / H, va="top")
    return fig, axs, cax, pw


def _panels(axs, grid, lay, data, usable, nrows):
    """The panels of a case grid: empty cells off, titles set, failed or unreadable
    cases blanked; yields (ax, row, case data) of the others, with the shared axes
    style and the outer labels already set."""
    for i, (glab, rs) in enumerate(grid):
        for j, r in enumerate(rs):
            ax = axs[i, j]
            if r is None:
                ax.set_axis_off()
                continue
            cd = data.get(r["case_id"])
            ax.set_title(_panel_title(r, lay, cd), fontsize=7.5)
            if r.get("status") != "done" or r["case_id"] not in usable:
                _blank(ax, _short_error(r) if r.get("status") != "done" else "no results")
                continue
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6, length=2)
            if j == 0:
                ax.set_ylabel(("" if len(lay.groups) == 1 else _group_label(r, lay.gkeys, "\n") + "\n") + "y (mm)",
                              fontsize=7)
            if i == nrows - 1 or grid[i + 1][1][j] is None:
                ax.set_xlabel("x (mm)", fontsize=7)
            yield ax, r, cd


def _marker_size(w_in, d, width_m) -> float:
    """Scatter size (points^2) for nodes of spacing d in an axis of w_in inches showing width_m metres."""
    pts = d / max(width_m, 1e-12) * w_in * 72.0
    return float(np.clip((pts * 1.06) ** 2, 0.2, 1e4))


# ---------------------------------------------------------------- 1 morphology
def morphology(out: Path, lay: Layout, data: dict):
    """Every case's final surface, zoomed to its crater, all panels at one scale and one
    vertical exaggeration (stated in the title)."""
    from .impact import crater_window, nice_exaggeration

    grid, ncols = lay.grid()
    good = {k: v for k, v in data.items() if isinstance(v, CaseData)}
    zones = {}
    for k, cd in good.items():
        if cd.crater_y.size:
            a, b = crater_window(cd.crater_x, cd.crater_y - cd.y_surface, cd.d, margin=0.0)
            zones[k] = (a, b) if b - a < 0.8 * cd.length else cd.zone()
        else:
            zones[k] = cd.zone()
    dmax = max([v.d for v in good.values()] or [1e-5])
    lmin = min([v.length for v in good.values()] or [1e-3])
    widths = np.array([b - a for a, b in zones.values()] or [1e-4])
    marg = max(0.25 * float(np.median(widths)), 4 * dmax)
    # one window width for all panels (same scale): the widest crater, but no more than 0.6 target
    # lengths; a zone wider than that is shown from its start (where the particle strikes first)
    width = min(float(widths.max()) + 2 * marg, 0.6 * lmin)
    wins = {}
    for k, (a, b) in zones.items():
        cd = good[k]
        lo_x = 0.5 * (a + b) - width / 2
        if b - a + 2 * marg > width:
            lo_x = a - marg if cd.direction_x >= 0 else b + marg - width
        lo_x = float(np.clip(lo_x, -cd.length / 2, cd.length / 2 - width))
        wins[k] = (lo_x, lo_x + width)
    lo, hi = 0.0, 0.0
    for k, cd in good.items():
        a, b = wins[k]
        w = (cd.crater_x >= a) & (cd.crater_x <= b) & np.isfinite(cd.crater_y) if cd.crater_y.size else None
        if w is not None and w.any():
            lo = min(lo, float(cd.crater_y[w].min()) - cd.y_surface)
            hi = max(hi, float(cd.crater_y[w].max()) - cd.y_surface)
    lo, hi = lo - max(0.6 * (hi - lo), 3 * dmax), hi + 2 * dmax
    ve = nice_exaggeration(width, hi - lo, ratio=0.45)
    ys0 = float(np.median([cd.y_surface for cd in good.values()])) if good else 0.0
    lo, hi = lo + ys0, hi + ys0
    vmax = 0.0
    for k, cd in good.items():
        a, b = wins[k]
        m = (cd.x[:, 0] >= a) & (cd.x[:, 0] <= b) & (cd.x[:, 1] >= lo)
        if m.any():
            vmax = max(vmax, float(np.percentile(cd.eps_p[m], 99.5)))
    vmax = vmax if vmax > 0 else 1.0
    nrows = len(grid)
    sc, unit = (1e6, "um") if width < 2e-3 else (MM, "mm")
    fig, axs, cax, pw = _panel_grid(nrows, ncols, (hi - lo) * ve / width,
                                    _sup(lay, f"Final surface morphology, zoomed to the craters, vertical exaggeration "
                                         f"{ve}x: nodes coloured by plastic strain; cyan: crater below the initial "
                                         "surface (dashed)"))
    pending = []
    usable = {k for k, cd in data.items() if isinstance(cd, CaseData)}
    for ax, r, cd in _panels(axs, grid, lay, data, usable, nrows):
        a, b = wins[r["case_id"]]
        m = (cd.x[:, 0] >= a - cd.d) & (cd.x[:, 0] <= b + cd.d) & (cd.x[:, 1] >= lo - cd.d) & \
            (cd.x[:, 1] <= hi + cd.d)
        pending.append((ax, cd, m))
        ax.set_aspect(ve)
        ax.set_xlim(a * sc, b * sc)
        ax.set_ylim(lo * sc, hi * sc)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.axhline(cd.y_surface * sc, color="0.5", ls="--", lw=0.6, zorder=3)
        if ax.get_ylabel():
            ax.set_ylabel(ax.get_ylabel().replace("(mm)", f"({unit})"), fontsize=7)
        if ax.get_xlabel():
            ax.set_xlabel(f"x ({unit})", fontsize=7)
        if cd.crater_y.size:
            cx, cy = cd.crater_x * sc, cd.crater_y * sc
            ys = cd.y_surface * sc
            ax.fill_between(cx, cy, ys, where=cy < ys - cd.d / 4 * sc, color="tab:cyan", alpha=0.45, lw=0,
                            interpolate=True, step="mid", zorder=2)
            ax.step(cx, cy, where="mid", color="tab:cyan", lw=0.9, zorder=3)
    norm = matplotlib.colors.Normalize(0.0, vmax)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=STRAIN_CMAP), cax=cax, label="equivalent plastic strain")
    for ax, cd, m in pending:
        ax.scatter(cd.x[m, 0] * sc, cd.x[m, 1] * sc, c=cd.eps_p[m], s=_marker_size(pw, cd.d, width), marker="s",
                   cmap=STRAIN_CMAP, norm=norm, linewidths=0, zorder=1)
    _save(fig, out / "sweep_morphology.png")


# ---------------------------------------------------------------- 2 profiles
def profiles(out: Path, lay: Layout, data: dict):
    groups = [(lab, [r for r in rs if r.get("status") == "done" and isinstance(data.get(r["case_id"]), CaseData)])
              for lab, rs in lay.groups]
    groups = [g for g in groups if g[1]]
    good = [data[r["case_id"]] for _, rs in groups for r in rs]
    a = min(cd.zone()[0] for cd in good)
    b = max(cd.zone()[1] for cd in good)
    dmax = max(cd.d for cd in good)
    marg = max(0.3 * (b - a), 6 * dmax, 1e-4)
    half = max(cd.length for cd in good) / 2
    a, b = max(a - marg, -half), min(b + marg, half)
    n = len(groups)
    fig, axs = plt.subplots(n, 1, figsize=(9.5, 1.1 + 2.3 * n), sharex=True, sharey=True, squeeze=False,
                            layout="constrained")
    handles = {}
    for ax, (lab, rs) in zip(axs[:, 0], groups):
        for r in rs:
            cd = data[r["case_id"]]
            w = (cd.crater_x >= a - cd.d) & (cd.crater_x <= b + cd.d)
            (ln,) = ax.step(cd.crater_x[w] * MM, cd.crater_y[w] * 1e6, where="mid", color=lay.colour(r), lw=1.1)
            key = _fmt_value(lay.xkey, r.get(lay.xkey)) if lay.xkey != "case_id" else f"#{int(_num(r['case_id']))}"
            handles.setdefault(key, ln)
        ys = np.median([data[r["case_id"]].y_surface for r in rs])
        ax.axhline(ys * 1e6, color="0.4", ls="--", lw=0.8)
        ax.set_ylabel("y$_s$ (\u00b5m)")
        ax.set_title(lab if lay.gkeys else lay.fixed, fontsize=9)
        ax.grid(alpha=0.3)
    axs[-1, 0].set_xlim(a * MM, b * MM)
    axs[-1, 0].set_xlabel("x (mm)")
    handles["initial surface"] = Line2D([], [], color="0.4", ls="--", lw=0.8)
    title = KEY_TEXT.get(lay.xkey, (lay.xkey, lay.xkey))[1]
    fig.legend(list(handles.values()), list(handles), loc="outside right upper", fontsize=7.5, title=title,
               title_fontsize=8)
    fig.suptitle(_sup(lay, "Final crater profiles y$_s$(x) (y exaggerated)", one_group=False), fontsize=10)
    _save(fig, out / "sweep_profiles.png")


# ---------------------------------------------------------------- 3 energy loss and rake angle
def energy_rake(out: Path, lay: Layout):
    fig, axs = plt.subplots(2, 1, figsize=(7.5, 6.2), sharex=True, layout="constrained")
    markers = "osD^v<>pX*"
    for k, (lab, rs) in enumerate(lay.groups):
        rs = [r for r in rs if r.get("status") == "done"]
        if not rs:
            continue
        x = np.array([_num(r.get(lay.xkey)) for r in rs])
        for ax, col in zip(axs, ("energy_loss", "rake_angle_deg")):
            y = np.array([_num(r.get(col)) for r in rs])
            ax.plot(x, y, "-", marker=markers[k % len(markers)], ms=5, lw=1.2, label=lab)
    axs[0].set_ylabel("energy loss 1 \u2212 E$_r$/E$_i$")
    axs[1].set_ylabel("rake angle at first contact (deg)")
    axs[1].axhline(0, color="k", lw=0.6)
    axs[1].set_xlabel(_x_label(lay.xkey))
    _angle_ticks(axs[1], lay)
    for ax in axs:
        ax.grid(alpha=0.3)
    if len(lay.groups) > 1:
        axs[0].legend(fontsize=8)
    axs[0].set_title("Energy loss and rake angle" + ("" if lay.gkeys else f": {lay.fixed}"),
                     fontsize=10)
    _save(fig, out / "sweep_energy_rake.png")


def _angle_ticks(ax, lay: Layout):
    if lay.xkey in ("orientation_deg", "angle_deg") and lay.xvalues:
        span = max(lay.xvalues) - min(lay.xvalues)
        if span >= 120:
            ax.xaxis.set_major_locator(matplotlib.ticker.MultipleLocator(60 if span > 240 else 30))
    if lay.xkey == "case_id":
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    if len(lay.xvalues) == 1:  # one value: a tick on it, not a range of 0.1 around it
        v = lay.xvalues[0]
        w = max(1.0, 0.1 * abs(v))
        ax.set_xlim(v - w, v + w)
        ax.set_xticks([v])


# ---------------------------------------------------------------- 4 mechanism map
def mechanisms(out: Path, lay: Layout):
    ng = len(lay.groups)
    fig, ax = plt.subplots(figsize=(max(7.5, 0.6 * len(lay.xvalues) + 4.0), 2.0 + 0.75 * ng), layout="constrained")
    seen = set()
    xs_all = lay.xvalues or [0.0]
    dx = (max(xs_all) - min(xs_all)) / max(len(xs_all) - 1, 1) if len(xs_all) > 1 else 1.0
    for k, (lab, rs) in enumerate(lay.groups):
        yk = ng - 1 - k
        for r in rs:
            x = _num(r.get(lay.xkey))
            if r.get("status") != "done":
                ax.plot(x, yk, "x", color="0.3", ms=8, mew=1.5)
                seen.add("failed")
                continue
            mech = r.get("mechanism") or "unclassified"
            mech = mech if mech in MECH_COLOURS else str(mech)
            col = MECH_COLOURS.get(mech, "tab:purple")
            seen.add(mech)
            w = _num(r.get("rebound_omega"))
            mk = "^" if w > 0 else ("v" if w < 0 else "s")
            ax.plot(x, yk, mk, color=col, ms=11, mec="k", mew=0.6)
            if np.isfinite(w):
                ax.annotate(f"{w / 1e3:.0f}", (x, yk), xytext=(0, -12), textcoords="offset points", ha="center",
                            va="top", fontsize=6.5, color="0.25")
    ax.set_yticks(range(ng))
    ax.set_yticklabels([lab for lab, _ in lay.groups][::-1], fontsize=8)
    ax.set_ylim(-0.7, ng - 0.4)
    ax.set_xlim(min(xs_all) - 0.6 * dx, max(xs_all) + 0.6 * dx)
    ax.set_xlabel(_x_label(lay.xkey))
    if lay.xkey in ("orientation_deg", "angle_deg") or len(xs_all) <= 16:
        ax.set_xticks(xs_all)
        ax.tick_params(axis="x", labelsize=7 if len(xs_all) > 12 else 8)
    ax.grid(alpha=0.3)
    h = [Line2D([], [], ls="", marker="o", color=MECH_COLOURS[m], mec="k", mew=0.6, ms=8, label=m)
         for m in MECHANISMS]
    h += [Line2D([], [], ls="", marker="o", color=MECH_COLOURS.get(m, "tab:purple"), mec="k", mew=0.6, ms=8,
                 label=m) for m in sorted(seen - set(MECHANISMS) - {"failed"})]
    h += [Line2D([], [], ls="", marker="^", color="w", mec="k", ms=8, label="rebound \u03c9 > 0 (backward)"),
          Line2D([], [], ls="", marker="v", color="w", mec="k", ms=8, label="rebound \u03c9 < 0 (forward)")]
    if "failed" in seen:
        h.append(Line2D([], [], ls="", marker="x", color="0.3", ms=8, mew=1.5, label="failed"))
    fig.legend(handles=h, loc="outside right center", fontsize=7.5, title="mechanism / rotation", title_fontsize=8)
    fig.suptitle(_sup(lay, "Mechanism map (numbers: rebound \u03c9 in 10$^3$ rad/s, + = backward)"), fontsize=10)
    _save(fig, out / "sweep_mechanisms.png")


# ---------------------------------------------------------------- 5 trajectories
def trajectories(out: Path, lay: Layout, data: dict, n_outlines: int = 8):
    grid, ncols = lay.grid()
    good = {k: v for k, v in data.items() if isinstance(v, CaseData) and v.body0 is not None}
    if not good:
        raise ValueError("no case with a body history")
    picks = {}
    xs, ys = [], []
    tmax = max(float(cd.time[-1]) for cd in good.values()) or 1.0
    for k, cd in good.items():
        t_targets = np.linspace(0.0, cd.time[-1], n_outlines)
        idx = np.unique(np.clip(np.searchsorted(cd.time, t_targets), 0, cd.time.size - 1))
        picks[k] = idx
        v = np.vstack([cd.outline(i) for i in idx])
        xs += [v[:, 0].min(), v[:, 0].max()]
        ys.append(v[:, 1].max())
    x0, x1 = min(xs), max(xs)
    y1 = max(ys)
    surf = min(cd.y_surface for cd in good.values())
    y0 = surf - max(0.15 * (y1 - surf), 2 * max(cd.d for cd in good.values()))
    padx, pady = 0.04 * (x1 - x0), 0.06 * (y1 - y0)
    x0, x1, y0, y1 = x0 - padx, x1 + padx, y0 - pady, y1 + pady
    nrows = len(grid)
    fig, axs, cax, _ = _panel_grid(nrows, ncols, (y1 - y0) / (x1 - x0),
                                   _sup(lay, f"Particle trajectories: outlines at {n_outlines} times over the final "
                                        "surface; grey: centroid path"))
    cmap = plt.get_cmap("viridis")
    # square-root time scale: the short runs still get more than the first shades
    norm = matplotlib.colors.PowerNorm(0.5, 0.0, tmax * US)
    for ax, r, cd in _panels(axs, grid, lay, data, good, nrows):
        ax.set_xlim(x0 * MM, x1 * MM)
        ax.set_ylim(y0 * MM, y1 * MM)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
        if cd.crater_y.size:
            ax.fill_between(cd.crater_x * MM, cd.crater_y * MM, y0 * MM, color="0.85", lw=0, step="mid")
            ax.step(cd.crater_x * MM, cd.crater_y * MM, where="mid", color="k", lw=0.8)
        ax.plot(cd.xc * MM, cd.yc * MM, "-", color="0.6", lw=0.6)
        for k in picks[r["case_id"]]:
            v = cd.outline(k)
            v = np.vstack([v, v[:1]])
            ax.plot(v[:, 0] * MM, v[:, 1] * MM, "-", color=cmap(norm(cd.time[k] * US)), lw=0.9)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax, label="t (\u00b5s)")
    _save(fig, out / "sweep_trajectories.png")


# ---------------------------------------------------------------- 6 angular velocity
def omega(out: Path, lay: Layout, data: dict):
    groups = [(lab, [r for r in rs if r.get("status") == "done" and isinstance(data.get(r["case_id"]), CaseData)
                     and data[r["case_id"]].body0 is not None]) for lab, rs in lay.groups]
    groups = [g for g in groups if g[1]]
    n = len(groups)
    ncols = 1 if n <= 3 else 2
    nrows = math.ceil(n / ncols)
    fig, axs = plt.subplots(nrows, ncols, figsize=(8.5 if ncols == 1 else 12, 1.0 + 2.4 * nrows), sharex=True,
                            sharey=True, squeeze=False, layout="constrained")
    handles = {}
    for ax, (lab, rs) in zip(axs.flat, groups):
        for r in rs:
            cd = data[r["case_id"]]
            (ln,) = ax.plot(cd.time * US, cd.direction * cd.omega / 1e3, "-", lw=1.1, color=lay.colour(r))
            key = _fmt_value(lay.xkey, r.get(lay.xkey)) if lay.xkey != "case_id" else f"#{int(_num(r['case_id']))}"
            handles.setdefault(key, ln)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_title(lab if lay.gkeys else lay.fixed, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axs.flat[n:]:
        ax.set_axis_off()
    for ax in axs[:, 0]:
        ax.set_ylabel("\u03c9 (10$^3$ rad/s), + = backward", fontsize=8)
    for j in range(ncols):
        col = [axs[i, j] for i in range(nrows) if i * ncols + j < n]
        if col:
            col[-1].set_xlabel("t (\u00b5s)")
            col[-1].tick_params(labelbottom=True)
    title = KEY_TEXT.get(lay.xkey, (lay.xkey, lay.xkey))[1]
    fig.legend(list(handles.values()), list(handles), loc="outside right upper", fontsize=7.5, title=title,
               title_fontsize=8)
    fig.suptitle(_sup(lay, "Angular velocity of the particle", one_group=False), fontsize=10)
    _save(fig, out / "sweep_omega.png")


# ---------------------------------------------------------------- all of them
FIGURES = ("sweep_morphology.png", "sweep_profiles.png", "sweep_energy_rake.png", "sweep_mechanisms.png",
           "sweep_trajectories.png", "sweep_omega.png")


def study_figures(out, table) -> list:
    """Draw the study's figures into out; returns the paths written.

    A figure that cannot be drawn is reported on stderr and the others are
    still drawn; with no finished case nothing is drawn.
    """
    out = Path(out)
    lay = Layout(list(table))
    if not lay.done:
        print("sweep figures: no finished case, nothing drawn", file=sys.stderr)
        return []
    data = _load(out, lay.done)
    jobs = [("sweep_morphology.png", lambda: morphology(out, lay, data)),
            ("sweep_profiles.png", lambda: profiles(out, lay, data)),
            ("sweep_energy_rake.png", lambda: energy_rake(out, lay)),
            ("sweep_mechanisms.png", lambda: mechanisms(out, lay)),
            ("sweep_trajectories.png", lambda: trajectories(out, lay, data)),
            ("sweep_omega.png", lambda: omega(out, lay, data))]
    return draw(out, jobs)


def draw(out: Path, jobs) -> list:
    """Run the figure jobs [(file name, callable), ...]; a failure is reported and the rest drawn."""
    written = []
    for name, job in jobs:
        try:
            job()
            written.append(out / name)
        except Exception as exc:  # noqa: BLE001 - one figure's failure must not lose the others
            plt.close("all")
            print(f"sweep figures: {name} not drawn: {type(exc).__name__}: {exc}", file=sys.stderr)
    return written
