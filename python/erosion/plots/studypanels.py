"""The panels of the study's figures: a grid of equal-aspect panels laid out by hand, each case's
title, the failed or unreadable cases blanked, the figure titles (erosion.plots.study)."""

from __future__ import annotations

import numpy as np

from .common import plt
from .studylayout import Layout, _group_label, _num, _x_text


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
