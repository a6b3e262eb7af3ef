"""What the total-Lagrangian SPH bar reports (erosion_verification.tlsph): the neck's readings,
a section's strain and failure measures, the first failure, and the figure of the end states."""

from __future__ import annotations

import numpy as np

from . import febar, tensile


def _neck(x, X, mp, row, rows, bins, t, step) -> dict:
    """The readings of erosion_verification.neck for the material rows `rows` (the notch's section)."""
    sec = np.isin(row, rows)
    strains = [2.0 / np.sqrt(3.0) * np.log(tensile.section_width(X, row == r) / tensile.section_width(x, row == r))
               for r in rows]
    return {"time": t, "steps": step, "failed_nodes": int(mp.failed.sum()), "section_nodes": int(sec.sum()),
            "section_strain": float(np.mean(strains)), **tensile.section_stats(x[0][sec], mp.eps_p[sec], bins),
            "max_zone": tensile.zone_max(x, mp.eps_p, float(x[1][sec].mean()))}


def _row_width_strains(x, X, row, r, loose, failed) -> dict:
    """Material row r: its failed and loose particles, and its strain 2/sqrt(3) ln(W0/W) from the span
    of all its particles (x: the loose ones where they were cut loose) and of those not cut loose (nan
    with fewer than two)."""
    sec, keep = row == r, (row == r) & ~loose

    def strain(k):
        return (float(2.0 / np.sqrt(3.0) * np.log(tensile.section_width(X, k) / tensile.section_width(x, k)))
                if k.sum() > 1 else float("nan"))

    return dict(row=int(r), particles=int(sec.sum()), failed=int((sec & failed).sum()), loose=int((sec & loose).sum()),
                strain=strain(sec), strain_attached=strain(keep))


def _rows_report(mp, m, x, X, row, rows) -> dict:
    """The section through material rows `rows`: its strain (the rows' mean of 2/sqrt(3) ln(W0/W)),
    its particles' mean eps_p, the history averages of the triaxiality, rate and temperature over
    them (nan before any plastic strain), eps_f there and the ratio."""
    sec = np.isin(row, rows)
    strain = float(np.mean([2.0 / np.sqrt(3.0) * np.log(tensile.section_width(X, row == r)
                                                         / tensile.section_width(x, row == r)) for r in rows]))
    wsum = mp.eps_p[sec].sum()
    eta, rate, temp = (float(w[sec].sum() / wsum) if wsum > 0 else float("nan")
                       for w in (mp.w_eta, mp.w_rate, mp.w_temp))
    eps_f = float(febar.failure_strain(m, eta, rate, temp)[0])
    return dict(section_nodes=int(sec.sum()), section_strain=strain, section_eps_p_mean=float(mp.eps_p[sec].mean()),
                section_failed=int(mp.failed[sec].sum()), triaxiality=eta, plastic_rate=rate, temperature=temp,
                eps_f=eps_f, ratio=strain / eps_f)


def _failure_report(mp, m, x, X, row, failed, t, step) -> dict:
    """The section through the most strained failed particle's material row at the first failure,
    as tensile.run_bar reports it."""
    i = int(np.flatnonzero(failed)[np.argmax(mp.eps_p[failed])])
    sec = row == row[i]
    lo, hi = x[0][sec].min(), x[0][sec].max()
    out = dict(time=t, steps=step, failed_node=i, failed_row=int(row[i]), **_rows_report(mp, m, x, X, row, [row[i]]),
               failed_eps_p=float(mp.eps_p[i]),
               failed_x_fraction=float((x[0][i] - 0.5 * (lo + hi)) / (0.5 * (hi - lo))),
               failed_nodes=int(mp.failed.sum()))
    return out


def figure(path, runs: list, zoom: float = 0.4, vmax: float = 1.5) -> None:
    """Each run's end state (runs of run_tl_bar with fields) within zoom (mm) of its middle, side by
    side: the attached particles coloured by eps_p, those cut loose (failed or poorly supported)
    in grey."""
    from erosion.plots.common import _save, plt

    fig, axs = plt.subplots(1, len(runs), figsize=(3.6 * len(runs) + 1.0, 4.0), squeeze=False)
    im = None
    for ax, r in zip(axs[0], runs):
        f = r["fields"]
        x = f["x"] * 1e3
        yc = 0.5 * float(x[1].min() + x[1].max())
        near = np.abs(x[1] - yc) < zoom * 1.2
        size = 6.0 * (r["spacing_mm"] / 0.0125) ** 2
        on, off = near & ~f["loose"], near & f["loose"]
        im = ax.scatter(x[0][on], x[1][on] - yc, c=f["eps_p"][on], s=size, vmin=0, vmax=vmax, cmap="viridis",
                        linewidths=0)
        ax.scatter(x[0][off], x[1][off] - yc, c="0.6", s=size, linewidths=0)
        ax.set_xlim(-0.55, 0.55)
        ax.set_ylim(-zoom, zoom)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        what = "separated" if "fracture" in r else "not separated"
        ax.set_title(f"TL-SPH {r['spacing_mm'] * 1e3:g} um, {r['time'] * 1e6:.2f} us, {what}", fontsize=9)
    axs[0][0].set_ylabel("y from the middle (mm)")
    fig.colorbar(im, ax=list(axs[0]), label="plastic strain (grey: cut loose)", shrink=0.8)
    _save(fig, path)
