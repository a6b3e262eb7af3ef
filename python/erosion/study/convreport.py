"""A refinement study's results: convergence.json's content from the level records
(:func:`report`), its printed lines (:func:`format_line`, :func:`zone_warnings`) and
convergence.png (:func:`figure`)."""

from __future__ import annotations

import math

import numpy as np

from .gci import analyse, relative_change
from .levels import QUANTITIES

def report(levels: list, tolerances: dict, formal_order: float = 1.0, max_order: float = 2.0) -> dict:
    """convergence.json's content from the level records (coarsest first). Where the levels
    carry a perturbation spread (--perturb), each quantity also gets ``spread``, the larger of
    the two finest levels' spreads, ``within_spread``: change <= spread (the change
    between the levels is no larger than what round-off alone moves; ``converged`` is
    still change < tolerance), ``mean_change``: the relative change between the two
    finest levels' means over their run and its copies, ``mean_change_error``: its standard
    error (sqrt(s1^2/n1 + s2^2/n2) / |finest mean|, s the levels' sample deviations),
    ``runs_per_level`` and ``mean_converged``: mean_change < tolerance. Where the levels are
    ensembles (--realisations), each level's value is its mean, and each quantity also gets
    ``difference`` (finest mean minus the next, with Welch's 95 % interval), ``means_agree``
    (that interval holds 0), ``ci`` (each level's interval of its mean) and
    ``runs_per_level``."""
    d = [lv["spacing_mm"] for lv in levels]
    quantities = {}
    if len(levels) >= 2:
        for k, _, _ in QUANTITIES:
            vals = [lv[k] for lv in levels]
            if any(v is None or not math.isfinite(float(v)) for v in vals):
                continue
            quantities[k] = analyse(vals, d, tolerances.get(k), formal_order, max_order)
            sp = [lv.get("spread", {}).get(k) for lv in levels[-2:]]
            if all(v is not None for v in sp) and all("spread" in lv for lv in levels[-2:]):
                quantities[k]["spread"] = max(sp)
                quantities[k]["within_spread"] = bool(quantities[k]["change"] <= max(sp))
                # the change between the means of each level's run and its copies, the standard
                # error of that change (from each level's sample deviation; None with one run a
                # level) and the tolerance test applied to it
                runs = [[lv[k]] + [r[k] for r in lv.get("perturbed", [])] for lv in levels[-2:]]
                means = [float(np.mean(r)) for r in runs]
                mc = relative_change(means[1], means[0])
                quantities[k]["mean_change"] = mc
                err = None
                if all(len(r) > 1 for r in runs) and means[1] != 0.0:
                    err = math.sqrt(sum(float(np.var(r, ddof=1)) / len(r) for r in runs)) / abs(means[1])
                quantities[k]["mean_change_error"] = err
                quantities[k]["runs_per_level"] = min(len(r) for r in runs)
                tol_k = tolerances.get(k)
                quantities[k]["mean_converged"] = None if tol_k is None else bool(mc < tol_k)
            if all("realisations" in lv for lv in levels[-2:]):
                # the two finest levels' ensembles: the difference of their means with Welch's
                # interval; means_agree: the interval holds 0
                from .stats import difference_ci

                runs = [[r.get(k) for r in lv["realisations"]] for lv in levels[-2:]]
                runs = [[math.nan if v is None else float(v) for v in r] for r in runs]
                dif = difference_ci(runs[1], runs[0])  # finest minus the one before
                quantities[k]["difference"] = dif
                quantities[k]["means_agree"] = dif["agree"]
                quantities[k]["runs_per_level"] = min(int(np.isfinite(r).sum()) for r in map(np.array, runs))
                quantities[k]["ci"] = [[lv["ensemble"][f"{k}_ci_low"], lv["ensemble"][f"{k}_ci_high"]]
                                       for lv in levels]
    return {"levels": levels, "quantities": quantities,
            "tolerances": tolerances, "formal_order": formal_order, "max_order": max_order}


def zone_warnings(levels: list) -> list:
    """A line per graded level whose particle touched the surface outside the fine zone: its crater is
    read over the zone and what happened beyond it is not resolved at the level's spacing."""
    return [f"warning: at {lv['spacing_mm'] * 1e3:.4g} um the particle touched the surface outside the fine zone "
            f"({lv['footprints_outside_fine_zone']} footprint(s)); widen it (target.fine_from_mm, target.fine_to_mm)"
            for lv in levels if lv.get("footprints_outside_fine_zone")]


def format_line(k: str, q: dict) -> str:
    unit, scale = next((u, s) for kk, u, s in QUANTITIES if kk == k)

    def val(v):
        return "-" if v is None else f"{v * scale:.4g}"

    ch = "inf" if not math.isfinite(q["change"]) else f"{100 * q['change']:.1f} %"
    tol = "" if q["tolerance"] is None else f" (tol {100 * q['tolerance']:.0f} %)"
    order = "-" if q["order"] is None else f"{q['order']:.2f}"
    g = "-" if q["gci"] is None or not math.isfinite(q["gci"]) else f"{100 * q['gci']:.1f} %"
    verdict = "" if q["converged"] is None else ("  converged" if q["converged"] else "  NOT converged")
    if q.get("spread") is not None:
        sp = "inf" if not math.isfinite(q["spread"]) else f"{100 * q['spread']:.1f} %"
        mc = q.get("mean_change")
        me = q.get("mean_change_error")
        me = "" if me is None or not math.isfinite(me) else f" +- {100 * me:.1f} %"
        mc = "" if mc is None else ("; of the means inf" if not math.isfinite(mc) else f"; of the means {100 * mc:.1f} %{me}")
        verdict += f"  (round-off spread {sp}{mc}" + (": change within it)" if q["within_spread"] else ")")
    if q.get("difference") is not None:
        dq = q["difference"]
        if math.isfinite(dq["ci_low"]):
            agree = "means agree" if dq["agree"] else "means DIFFER"
            verdict += (f"  (finest minus next {val(dq['diff'])} [{val(dq['ci_low'])}, {val(dq['ci_high'])}]: "
                        f"{agree}, {q['runs_per_level']} runs a level)")
    return (f"{k:18s} {val(q['finest']):>10s} {unit:6s} change {ch:>8s}{tol:11s} order {order:>5s}  "
            f"extrapolated {val(q['extrapolated']):>10s}  GCI {g:>8s}{verdict}")


def figure(path, rep: dict, title: str = "") -> None:
    from ..plots import impact as plots

    plt = plots.plt
    qs = [k for k, _, _ in QUANTITIES if k in rep["quantities"]]
    ncol = 3
    nrow = max(1, math.ceil(len(qs) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.9 * nrow), squeeze=False)
    d_um = np.array([lv["spacing_mm"] * 1e3 for lv in rep["levels"]])
    for ax in axs.flat[len(qs):]:
        ax.axis("off")
    for ax, k in zip(axs.flat, qs):
        unit, scale = next((u, s) for kk, u, s in QUANTITIES if kk == k)
        q = rep["quantities"][k]
        y = np.array([lv[k] for lv in rep["levels"]], dtype=float) * scale
        ax.plot(d_um, y, "o-", color="C0", lw=1.2, ms=4)
        for dd, lv in zip(d_um, rep["levels"]):  # --perturb: the perturbed copies of the level
            yp = [r[k] for r in lv.get("perturbed", []) if r.get(k) is not None]
            if yp:
                ax.plot([dd] * len(yp), np.array(yp, dtype=float) * scale, "x", color="C0", ms=5, mew=1)
            yr = [r[k] for r in lv.get("realisations", []) if r.get(k) is not None]
            if yr:  # --realisations: each run, and the level mean's 95 % interval
                ax.plot([dd] * len(yr), np.array(yr, dtype=float) * scale, ".", color="0.55", ms=4)
                lo, hi = lv["ensemble"][f"{k}_ci_low"], lv["ensemble"][f"{k}_ci_high"]
                if lo is not None and math.isfinite(lo):
                    ax.errorbar([dd], [lv[k] * scale], yerr=[[(lv[k] - lo) * scale], [(hi - lv[k]) * scale]],
                                color="C0", capsize=3, lw=1.2)
        if k == "crater_depth" and all(lv.get("crater_depth_single_bin") is not None for lv in rep["levels"]):
            yb = np.array([lv["crater_depth_single_bin"] for lv in rep["levels"]]) * scale
            ax.plot(d_um, yb, "s:", color="0.5", lw=1, ms=3, label="stylus, single bin")
            if all(lv.get("crater_depth_stylus") is not None for lv in rep["levels"]):
                yf = np.array([lv["crater_depth_stylus"] for lv in rep["levels"]]) * scale
                ax.plot(d_um, yf, "^--", color="C1", lw=1, ms=3, label="stylus (not under a lip)")
            ax.legend(fontsize=7)
        if q["tolerance"] is not None:
            ax.axhspan(y[-1] * (1 - q["tolerance"]), y[-1] * (1 + q["tolerance"]), color="C2", alpha=0.15, lw=0)
        if q["extrapolated"] is not None:
            ax.axhline(q["extrapolated"] * scale, color="C3", ls="--", lw=0.9)
        ax.set_xscale("log", base=2)
        ax.invert_xaxis()
        ax.set_xticks(d_um)
        ax.set_xticklabels([f"{v:.3g}" for v in d_um], fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel("surface spacing (um)", fontsize=8)
        ax.set_ylabel(f"{k} ({unit})" if unit else k, fontsize=8)
        ch = "inf" if not math.isfinite(q["change"]) else f"{100 * q['change']:.1f}%"
        ax.set_title(f"{k}: change {ch}" + ("" if q["order"] is None else f", p = {q['order']:.2f}"), fontsize=8)
        ax.tick_params(labelsize=8)
    fig.suptitle((title + ": " if title else "") + "each quantity against the surface spacing (finer to the right)\n"
                 "green band: tolerance about the finest, red dashed: Richardson extrapolation"
                 + (", x: speed perturbed by 1e-12" if any("perturbed" in lv for lv in rep["levels"]) else "")
                 + (", dots: realisations, bars: 95 % interval of the mean"
                    if any("realisations" in lv for lv in rep["levels"]) else ""),
                 fontsize=9)
    fig.tight_layout()
    plots._save(fig, path)
