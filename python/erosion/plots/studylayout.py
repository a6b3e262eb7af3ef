"""The study table sorted for the study's figures: the swept value along x and the columns that
tell groups apart (choose_keys), their labels, and the Layout of the cases in groups and x
values (erosion.plots.study)."""

from __future__ import annotations

import math

import numpy as np

from .common import plt

#: candidate x keys of the study figures, in order of preference
X_KEYS = ("orientation_deg", "angle_deg", "speed", "spacing_mm")
#: columns that can tell groups apart when they vary
GROUP_KEYS = ("particle", "material", "orientation_deg", "angle_deg", "speed", "spacing_mm")
KEY_TEXT = {"orientation_deg": ("initial orientation \u03b8$_i$ (deg)", "\u03b8$_i$", "\u00b0"),
            "angle_deg": ("impact angle \u03b1$_i$ (deg)", "\u03b1$_i$", "\u00b0"),
            "speed": ("impact speed V$_i$ (m/s)", "V$_i$", " m/s"),
            "spacing_mm": ("node spacing (mm)", "d", " mm"),
            "case_id": ("case", "case", "")}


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
