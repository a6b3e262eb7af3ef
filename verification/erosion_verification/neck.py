"""The notched bar's neck before any failure: SPH against finite elements.

The notched copper bar of docs/damage.md (erosion_verification.tensile with
notch_radius = 0.25 mm, no warm seed) is pulled to a time before its first
failure (10 us by default; the finite elements fail at 12.0 to 12.5 us), once
by the SPH core at each spacing and artificial-stress epsilon asked for, once
by the finite elements of erosion_verification.febar at each mesh asked for,
and once by the total-Lagrangian SPH of erosion_verification.tlsph at each
spacing asked for (on the SPH bar's particles). For each run the plastic
strain across the notch's section is reported:

* ``mean``: the section's mean eps_p (SPH, both kinds: the nodes of the two material rows
  nearest the notch's centre plane; finite elements: the triangles of the two
  element rows beside the section's node row);
* ``profile``: the mean eps_p in ``bins`` equal bins of the section's current
  width, from one notch's surface to the other's, with ``surface`` (the two
  outer bins) and ``centre`` (the two middle bins);
* ``max_zone``: the largest eps_p within 0.5 mm of the section, and where
  (x from the bar's axis, y from the section, in the current configuration);
* ``section_strain``: the section's strain from its width, 2/sqrt(3) ln(W0/W)
  (SPH: the mean of the two rows' values, each as tensile.section_width gives
  it).

``python -m erosion_verification.neck [--spacings 0.05,0.025] [--as-eps 1.0,0.5]
[--fe 16] [--tlsph 0.05,0.025] [--alpha 0.01] [--time 1e-5] [--out DIR]`` writes ``neck.json`` and, with
matplotlib, ``neck.png`` (each run's eps_p near the notch) into DIR, and
prints one line a run.
"""

from __future__ import annotations

import argparse
import sys
import time as _time
from pathlib import Path

import numpy as np

from erosion.model import solid, stepping
from . import febar, tensile, tlsph

NOTCH_RADIUS = 2.5e-4
WIDTH, LENGTH = 1.0e-3, 3.0e-3


def sph_neck(d: float, time: float = 1.0e-5, as_eps: float = 0.5, bins: int = 10, fields: bool = False,
             h_factor: float = 1.5, **numerics) -> dict:
    """The SPH notched bar (the numerics of tensile.run_bar, with this epsilon and h = h_factor d; the
    core's other parameters in numerics, e.g. grad_corr=True) at spacing d (m) at `time`: the report
    of the module's docstring; fields: also "fields" (x, eps_p)."""
    numerics = {"delta": 0.1, **numerics}
    cfg = solid.SolidConfig.from_material("ofhc-copper", damage=1, art_stress=True, as_dp=d, as_eps=as_eps,
                                          **numerics)
    st, _, row, _, _, ny = tensile.bar_state(cfg, WIDTH, LENGTH, d, 3, 0, 20.0, 0, 0.0, h_factor, True,
                                               NOTCH_RADIUS)
    stepping.advance_in_chunks(st, lambda k: solid.advance(cfg, st, k), time, chunk=10)
    mid = (ny - 1) / 2
    rows = sorted({int(np.floor(mid)), int(np.ceil(mid))})
    sec = np.isin(row, rows)
    strains = [2.0 / np.sqrt(3.0) * np.log(int((row == r).sum()) * d / tensile.section_width(st.x, row == r))
               for r in rows]
    y_sec = float(st.x[1][sec].mean())
    out = {"method": "sph", "spacing_mm": d * 1e3, "as_eps": as_eps, "time": float(st.time), "steps": int(st.step),
           "nodes": int(st.n), "failed_nodes": int((st.damage >= 1.0).sum()),
           "section_nodes": int(sec.sum()), "section_strain": float(np.mean(strains)),
           **tensile.section_stats(st.x[0][sec], st.eps_p[sec], bins),
           "max_zone": tensile.zone_max(st.x, st.eps_p, y_sec)}
    out["numerics"] = dict(numerics, h_factor=h_factor)
    if fields:
        out["fields"] = {"x": st.x.copy(), "eps_p": st.eps_p.copy()}
    return out


def fe_neck(nx: int, time: float = 1.0e-5, bins: int = 10, fields: bool = False) -> dict:
    """The finite-element notched bar with nx elements across the ligament at `time`."""
    r = febar.run_fe_bar(nx, notch_radius=NOTCH_RADIUS, max_time=time, probe_times=(), until="first", fields=True)
    f = r["fields"]
    xc = f["x"][0][f["tri"]].mean(axis=1), f["x"][1][f["tri"]].mean(axis=1)
    sec = f["section"]
    y_sec = float(xc[1][sec].mean())
    out = {"method": "fe", "nx": nx, "element_mm": (WIDTH - 2 * NOTCH_RADIUS) / nx * 1e3, "time": float(r["time"]),
           "steps": int(r["steps"]), "triangles": int(r["n_triangles"]), "failed_triangles": int(r["failed_triangles"]),
           "section_triangles": int(sec.sum()), "section_strain": float(r["section_strain"]),
           **tensile.section_stats(xc[0][sec], f["eps_p"][sec], bins),
           "max_zone": tensile.zone_max(np.stack(xc), f["eps_p"], y_sec)}
    if fields:
        out["fields"] = {"x": f["x"], "tri": f["tri"], "eps_p": f["eps_p"]}
    return out


def tl_neck(d: float, time: float = 1.0e-5, alpha: float = tlsph.ALPHA, bins: int = 10, fields: bool = False,
            **kw) -> dict:
    """The total-Lagrangian SPH notched bar at spacing d (m) at `time` (tlsph.run_tl_bar's other
    keywords in kw)."""
    r = tlsph.run_tl_bar(d, max_time=time, alpha=alpha, until="time", bins=bins, fields=fields, **kw)
    out = {"method": "tlsph", "spacing_mm": d * 1e3, "alpha": alpha, "time": r["time"], "steps": r["steps"],
           "nodes": r["nodes"], **{k: v for k, v in r["neck"].items() if k not in ("time", "steps")},
           "energy": r["energy"], "numerics": dict(kw, alpha=alpha)}
    if fields:
        out["fields"] = {"x": r["fields"]["x"], "eps_p": r["fields"]["eps_p"]}
    return out


def figure(path, runs: list, vmax: float = 0.8) -> None:
    """Each run's eps_p within 0.6 mm of the notch's section, side by side (runs with "fields")."""
    from matplotlib.tri import Triangulation

    from erosion.plots.common import _save, plt

    ncol = min(len(runs), 4)
    nrow = -(-len(runs) // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(3.0 * ncol + 1.0, 3.4 * nrow), squeeze=False)
    im = None
    for ax in axs.ravel()[len(runs):]:
        ax.set_axis_off()
    for ax, r in zip(axs.ravel(), runs):
        f = r["fields"]
        x = f["x"] * 1e3
        yc = float(np.median(x[1]))
        if r["method"] == "fe":
            im = ax.tripcolor(Triangulation(x[0], x[1], f["tri"]), facecolors=f["eps_p"], vmin=0, vmax=vmax,
                              cmap="viridis")
            ax.set_title(f"finite elements, {r['element_mm'] * 1e3:.1f} um", fontsize=9)
        else:
            m = np.abs(x[1] - yc) < 0.6
            im = ax.scatter(x[0][m], x[1][m], c=f["eps_p"][m], s=6.0 * (r["spacing_mm"] / 0.0125) ** 2,
                            vmin=0, vmax=vmax, cmap="viridis", linewidths=0)
            ax.set_title(f"SPH {r['spacing_mm'] * 1e3:g} um, eps {r['as_eps']:g}" if r["method"] == "sph" else
                         f"TL-SPH {r['spacing_mm'] * 1e3:g} um, alpha {r['alpha']:g}", fontsize=9)
        ax.set_ylim(yc - 0.6, yc + 0.6)
        ax.set_xlim(-0.55, 0.55)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
    fig.colorbar(im, ax=list(axs.ravel()), label="plastic strain", shrink=0.8)
    fig.suptitle(f"The notched bar at {runs[0]['time'] * 1e6:.1f} us, before any failure")
    _save(fig, path)


def _floats(s: str) -> list:
    return [float(v) for v in s.split(",") if v.strip()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m erosion_verification.neck", description=__doc__.split("\n\n")[0])
    ap.add_argument("--spacings", default="0.05,0.025", help="SPH spacings in mm, comma separated")
    ap.add_argument("--as-eps", default="1.0,0.5", help="artificial-stress epsilons, comma separated")
    ap.add_argument("--fe", default="16", help="finite-element meshes (elements across the ligament); '' for none")
    ap.add_argument("--tlsph", default="", help="total-Lagrangian SPH spacings in mm, comma separated (default none)")
    ap.add_argument("--alpha", type=float, default=None, help="the total-Lagrangian SPH's hourglass "
                    f"stiffness, a fraction of the Young's modulus (default {tlsph.ALPHA:g}; with --tlsph only)")
    ap.add_argument("--time", type=float, default=1.0e-5, help="the time of the report (s)")
    ap.add_argument("--out", default=None, help="folder for neck.json and neck.png (default: print only)")
    a = ap.parse_args(argv)
    try:
        spacings, epss, tl = _floats(a.spacings), _floats(a.as_eps), _floats(a.tlsph)
        meshes = [int(v) for v in a.fe.split(",") if v.strip()]
    except ValueError as e:
        ap.error(f"--spacings, --as-eps, --fe, --tlsph: comma-separated numbers ({e})")
    if any(d <= 0 for d in spacings + tl) or any(e < 0 for e in epss) or any(m < 2 for m in meshes):
        ap.error("--spacings and --tlsph must be > 0, --as-eps >= 0 and --fe >= 2")
    if a.alpha is not None and not tl:
        ap.error("--alpha is the total-Lagrangian SPH's: give --tlsph with it")
    alpha = tlsph.ALPHA if a.alpha is None else a.alpha
    if not alpha >= 0:
        ap.error(f"--alpha {alpha}: >= 0")
    if not 0 < a.time < 1.2e-5:
        ap.error(f"--time {a.time}: between 0 and 1.2e-5 s (the finite elements fail from 12.0 us)")
    runs = []
    jobs = ([("fe", m, None) for m in meshes] + [("sph", d, e) for e in epss for d in spacings]
            + [("tlsph", d, alpha) for d in tl])
    for kind, size, eps in jobs:
        t0 = _time.time()
        keep = bool(a.out)  # the fields only for the figure
        if kind == "fe":
            r = fe_neck(size, a.time, fields=keep)
        elif kind == "sph":
            r = sph_neck(size * 1e-3, a.time, eps, fields=keep)
        else:
            r = tl_neck(size * 1e-3, a.time, eps, fields=keep)
        r["wall_s"] = _time.time() - t0
        runs.append(r)
        if kind == "fe":
            label = f"fe NX {size}"
        else:
            label = f"sph {size:g} mm eps {eps:g}" if kind == "sph" else f"tlsph {size:g} mm alpha {eps:g}"
        print(f"{label}: section mean eps_p {r['mean']:.3f}, surface {r['surface']:.3f}, centre {r['centre']:.3f}, "
              f"largest {r['max_zone']['value']:.3f}; section strain {r['section_strain']:.3f} "
              f"({r['wall_s']:.0f} s)", flush=True)
    if a.out:
        from erosion.io.files import write_json

        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "neck.json", {"time": a.time, "runs": [{k: v for k, v in r.items() if k != "fields"}
                                                                 for r in runs]})
        figure(out / "neck.png", runs)
        print(f"wrote {out / 'neck.json'} and {out / 'neck.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
