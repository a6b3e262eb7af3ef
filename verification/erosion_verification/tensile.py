"""A plane-strain tensile bar of copper pulled to failure (Johnson-Cook damage).

The bar (width W, gauge length L, spacing d) may have a shallow notch at mid
length (one node column taken off each side over notch_rows rows), or two
semicircular notches of radius notch_radius at mid length, the same at every
spacing (the notched bar of docs/damage.md); by default the neck is seeded by
a band of warm_width at mid length warm_k warmer. The
bottom grip (grip_rows rows) is held fixed; the top grip is pulled at a
constant speed V: by default its nodes are driven (itype -1: they keep the
velocity (0, V) and move with it, the core's grip), else (driven=False, the
first version) their velocity is reset to (0, V) every `chunk` steps and they
move freely in between. The bar starts with the linear velocity ramp of a
uniform stretch so that no shock runs through it.

The numerics of the bar (docs/damage.md, where each was measured): h = 1.5 d,
the Gray-Monaghan-Swift artificial stress with epsilon 1.0 and the delta-SPH
density diffusion (delta = 0.1); the first version's are h_factor=1.2,
as_eps=0.3, delta=0.0, driven=False, warm_rows=4.

At the first failure (a node of the gauge reaching D = 1) the run stops (or, with
until = "fracture", goes on to the bar's fracture, when that section's force has
fallen below half its peak, and reports the same again then) and reports, for the
material section through that node (the nodes that started in its row):
* the section strain from the geometry: plane strain keeps the thickness,
  so the section's width W gives eps_1 = ln(W0 / W) and the equivalent
  strain 2 / sqrt(3) ln(W0 / W) (W from the span of the section's nodes
  times n / (n - 1), W0 = n d);
* the triaxiality, plastic strain rate and temperature of the section's
  nodes, averaged over their plastic history (weights: the plastic strain
  increments) and over the section;
* eps_f of the Johnson-Cook law at those averages.
"""

from __future__ import annotations

import numpy as np

from erosion.model import solid, stepping


def bar_state(cfg: solid.SolidConfig, width: float, length: float, d: float, grip_rows: int, notch_rows: int,
              speed: float, warm_rows: int = 0, warm_k: float = 0.0, h_factor: float = 1.2,
              driven: bool = False, notch_radius: float = 0.0):
    nx = int(round(width / d))
    ny = int(round(length / d)) + 2 * grip_rows
    x = solid.lattice(-nx * d / 2, nx * d / 2, 0.0, ny * d, d)
    col = np.rint((x[0] + nx * d / 2) / d - 0.5).astype(int)
    row = np.rint(x[1] / d - 0.5).astype(int)
    mid = (ny - 1) / 2
    notch = (np.abs(row - mid) < notch_rows / 2) & ((col == 0) | (col == nx - 1))
    if notch_radius > 0:  # two semicircular notches of that radius, at mid length, the same at every d
        ym = (mid + 0.5) * d
        notch |= np.minimum(np.hypot(x[0] - nx * d / 2, x[1] - ym), np.hypot(x[0] + nx * d / 2, x[1] - ym)) < notch_radius
    x, col, row = x[:, ~notch], col[~notch], row[~notch]
    n = x.shape[1]
    top = row >= ny - grip_rows
    itype = np.where(row < grip_rows, 0, np.where(top & driven, -1, 1))
    y0 = grip_rows * d
    span = (ny - 2 * grip_rows) * d
    v = np.zeros((2, n))
    v[1] = np.clip((x[1] - y0) / span, 0.0, 1.0) * speed
    st = solid.SolidState(x=x, v=v, mass=np.full(n, cfg.rho0 * d * d), rho=np.full(n, cfg.rho0),
                          h=np.full(n, h_factor * d), itype=itype, t_ref=cfg.t_ref)
    st.temp[np.abs(row - mid) < warm_rows / 2] += warm_k
    return st, top, row, col, grip_rows, ny


def section_width(x: np.ndarray, sec: np.ndarray) -> float:
    """The width of a material section (its nodes' span times n / (n - 1))."""
    ns = int(sec.sum())
    return float(x[0][sec].max() - x[0][sec].min()) * ns / (ns - 1)


def section_stats(x_now: np.ndarray, eps_p: np.ndarray, bins: int = 10) -> dict:
    """The profile of eps_p across a section: x_now the current x of its items (nodes or triangle
    centroids), eps_p theirs."""
    lo, hi = float(x_now.min()), float(x_now.max())
    frac = (x_now - 0.5 * (lo + hi)) / (0.5 * (hi - lo))
    k = np.clip(((frac + 1.0) * 0.5 * bins).astype(int), 0, bins - 1)
    prof = np.array([eps_p[k == b].mean() if np.any(k == b) else np.nan for b in range(bins)])
    mid = bins // 2

    def mean_of(b):  # of the bins b that hold items (nan if none does: a section too few items across)
        v = prof[b][~np.isnan(prof[b])]
        return float(v.mean()) if v.size else float("nan")
    return {"mean": float(eps_p.mean()), "max": float(eps_p.max()), "profile": [float(p) for p in prof],
            "surface": mean_of([0, bins - 1]), "centre": mean_of([mid - 1, mid] if bins % 2 == 0 else [mid])}


def zone_max(xy: np.ndarray, eps_p: np.ndarray, y_section: float) -> dict:
    """The largest eps_p within 0.5 mm of the section at height y_section, and where (mm, x from the
    bar's axis, y from the section)."""
    zone = np.abs(xy[1] - y_section) < 0.5e-3
    i = int(np.argmax(np.where(zone, eps_p, -np.inf)))
    return {"value": float(eps_p[i]), "x_mm": float(xy[0][i] * 1e3), "y_mm": float((xy[1][i] - y_section) * 1e3)}


def run_bar(d: float = 0.05e-3, width: float = 1.0e-3, length: float = 3.0e-3, speed: float = 20.0,
            grip_rows: int = 3, notch_rows: int = 0, warm_width: float = 0.2e-3, warm_k: float = 30.0,
            chunk: int = 10, art_stress: bool = True, max_time: float = 3.0e-4, material: str = "ofhc-copper",
            h_factor: float = 1.5, driven: bool = True, warm_rows: int | None = None, as_eps: float = 1.0,
            delta: float = 0.1, probe_times: tuple = (), torn_load: float = 0.1, notch_radius: float = 0.0,
            until: str = "first", fracture_load: float = 0.5, **numerics) -> dict:
    """The bar to its first failure (or max_time). probe_times: at each (s), before the failure, the
    largest section strain of the gauge and the largest plastic strain within 0.5 mm of mid length
    (res["probes"]). The run also stops when the bar has come apart with no node failed: the force
    across the section a quarter of the gauge above the bottom grip fallen below torn_load times its peak (res["torn"]; then "tear_time", the peak
    section strain and the largest damage then).

    until = "fracture": the run goes on past the first failure to the bar's fracture, when the force
    across the first failed node's section has fallen below fracture_load times its peak (the load
    drop of a tensile test: the crack has run through the section); res["fracture"] then gives that
    section's strain, averages and eps_f at that time, as res gives them at the first failure
    (which stays in res). That is the strain a tensile test reports as its fracture strain: that of
    the broken specimen's reduced section."""
    cfg = solid.SolidConfig.from_material(material, damage=1, art_stress=art_stress, as_dp=d, as_eps=as_eps,
                                          delta=delta, **numerics)
    if warm_rows is None:
        warm_rows = max(1, int(round(warm_width / d)))
    st, top, row, col, g, ny = bar_state(cfg, width, length, d, grip_rows, notch_rows, speed, warm_rows, warm_k,
                                          h_factor, driven, notch_radius)
    gauge = (row >= g) & (row < ny - g)
    n = st.n
    w_eta = np.zeros(n)
    w_rate = np.zeros(n)
    w_temp = np.zeros(n)
    eps_prev = st.eps_p.copy()
    res = {"failed": False, "torn": False, "probes": []}
    probes = sorted(probe_times)
    mid_zone = np.abs((row - (ny - 1) / 2) * d) < 0.5e-3
    hit = np.zeros(n, dtype=bool)
    load = [0.0]  # the peak force across the quarter section
    quarter = row == g + (ny - 2 * g) // 4
    if until not in ("first", "fracture"):
        raise ValueError(f"until {until!r}: 'first' or 'fracture'")
    nrow = int(row.max()) + 1
    row_peak = np.zeros(nrow)  # the peak force across each material row (until = fracture)
    crack = {"row": None}

    def advance(k: int) -> np.ndarray:
        if not driven:
            st.v[:, top] = [[0.0], [speed]]
        return solid.advance(cfg, st, k)

    def peak_section_strain() -> float:
        return float(max(2.0 / np.sqrt(3.0) * np.log(int((row == r).sum()) * d / section_width(st.x, row == r))
                         for r in range(g, ny - g)))

    def row_forces() -> np.ndarray:
        """The force (per thickness) across each material row: its nodes' sigma_yy times the row's
        current width over its node count."""
        syy = st.tau[1] - st.p
        tot = np.bincount(row, weights=syy, minlength=nrow)
        cnt = np.bincount(row, minlength=nrow)
        lo = np.full(nrow, np.inf)
        hi = np.full(nrow, -np.inf)
        np.minimum.at(lo, row, st.x[0])
        np.maximum.at(hi, row, st.x[0])
        width = np.where(cnt > 1, (hi - lo) * cnt / np.maximum(cnt - 1, 1), d)
        return tot * width / np.maximum(cnt, 1)

    def section_report(failed, r=None) -> dict:
        """The section through the most strained failed node (or material row r): its strain from the
        geometry, its nodes' history averages and eps_f there, and their ratio."""
        i = int(np.flatnonzero(failed)[np.argmax(st.eps_p[failed])]) if np.any(failed) else None
        r = int(row[i]) if r is None else r
        sec = row == r
        ns = int(sec.sum())
        w_now = section_width(st.x, sec)
        w0 = ns * d
        wsum = st.eps_p[sec].sum()
        eta_bar = float(w_eta[sec].sum() / wsum)
        rate_bar = float(w_rate[sec].sum() / wsum)
        temp_bar = float(w_temp[sec].sum() / wsum)
        t_star = min(max((temp_bar - cfg.t_ref) / (cfg.t_melt - cfg.t_ref), 0.0), 1.0)
        eps_f = ((cfg.jc_d1 + cfg.jc_d2 * np.exp(cfg.jc_d3 * eta_bar))
                 * (1.0 + cfg.jc_d4 * np.log(max(rate_bar / cfg.eps_rate_0, 1.0))) * (1.0 + cfg.jc_d5 * t_star))
        out = dict(failed_node=i, failed_row=r, mid_row=(ny - 1) / 2, section_nodes=ns, section_width=w_now,
                   section_width0=w0, section_strain=float(2.0 / np.sqrt(3.0) * np.log(w0 / w_now)),
                   section_eps_p_mean=float(st.eps_p[sec].mean()),
                   failed_eps_p=float(st.eps_p[i]) if i is not None else None,
                   # where the failed node lies across its section: 0 at the centre, -1 and 1 at the edges
                   failed_x_fraction=(float((st.x[0][i] - 0.5 * (st.x[0][sec].max() + st.x[0][sec].min()))
                                            / (0.5 * (st.x[0][sec].max() - st.x[0][sec].min())))
                                      if i is not None and sec[i] else None),
                   section_failed_nodes=int((sec & (st.damage >= 1)).sum()),
                   triaxiality=eta_bar, plastic_rate=rate_bar, temperature=temp_bar, eps_f=float(eps_f),
                   failed_nodes=int((st.damage >= 1).sum()))
        out["ratio"] = out["section_strain"] / out["eps_f"]
        return out

    def after(_rows) -> bool:  # the plastic history of each node, the first failure, the probes
        nonlocal eps_prev, hit
        de = st.eps_p - eps_prev
        eps_prev = st.eps_p.copy()
        vm = st.von_mises()
        eta = np.where(vm > 0, -st.p / np.where(vm > 0, vm, 1.0), 0.0)
        w_eta[:] += eta * de
        w_rate[:] += st.eps_rate * de
        w_temp[:] += st.temp * de
        failed_now = gauge & (st.damage >= 1.0)
        if until == "fracture":
            f_row = row_forces()
            np.maximum(row_peak, f_row, out=row_peak)
            if crack["row"] is None and np.any(failed_now):
                hit = failed_now
                res["failed"] = True
                res.update(section_report(hit), time_first_failure=st.time, steps_first_failure=st.step)
                crack["row"] = res["failed_row"]
            if crack["row"] is not None and f_row[crack["row"]] < fracture_load * row_peak[crack["row"]]:
                res["fracture"] = dict(section_report(failed_now, crack["row"]), time=st.time, steps=st.step,
                                       force_fraction=float(f_row[crack["row"]] / row_peak[crack["row"]]))
                return True
        elif np.any(failed_now):
            hit = failed_now
            res["failed"] = True
            return True
        force = float(np.sum(st.tau[1][quarter] - st.p[quarter]))  # sigma_yy over the section, / d
        load[0] = max(load[0], force)
        if force < torn_load * load[0]:
            res.update(torn=True, tear_time=st.time, tear_section_strain=peak_section_strain(),
                       tear_max_damage=float(st.damage[gauge].max()))
            return True
        while probes and st.time >= probes[0]:
            probes.pop(0)
            res["probes"].append({"time": st.time, "peak_section_strain": peak_section_strain(),
                                  "max_eps_p_mid": float(st.eps_p[mid_zone].max())})
        return False

    stepping.advance_in_chunks(st, advance, max_time, chunk=chunk, after=after)
    res.update(time=st.time, steps=st.step, n_nodes=n, elongation=st.x[1][top].mean() - (ny - g + (g - 1) / 2) * d
               - 0.5 * d)
    if not res["failed"] or until == "fracture":
        return res
    res.update(section_report(hit), time_first_failure=st.time, steps_first_failure=st.step)
    return res


if __name__ == "__main__":  # python -m erosion_verification.tensile [d_mm [JSON of run_bar's keywords]]
    import json
    import sys

    d_mm = float(sys.argv[1]) if len(sys.argv) > 1 else 0.05
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    print(json.dumps(run_bar(d=d_mm * 1e-3, **kw), indent=1))
