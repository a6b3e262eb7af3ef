"""Post-processing: connected bodies, crater profile, rebound, energy (docs/definitions.md)."""

from __future__ import annotations

import numpy as np

from .components import connected_components, main_body  # noqa: F401  (erosion.analysis.main_body)

#: The definition of a summary's quantities, written to summary.json as `summary_version`. A study
#: or a convergence run keeps a finished case only when its summary has this version, so that
#: a changed definition is never mixed with the old one (raise it when a definition changes).
#: 2: crater_depth is the exposed floor's (floor_profile), crater_depth_stylus the profile's.
#: 3: both depths are the deepest level that two adjacent bins reach (crater_measures).
#: 4: removed_mass and chip_mass count only chips cut off through failed material; the chips that
#:    parted without failure are numerical_separation_mass (erosion.analysis.removal).
SUMMARY_VERSION = 4


def _cell_tops(x: np.ndarray, spacing, d: float):
    """A graded target's node of cell size k d as k points d apart across the top row of
    its cell: (points (2, m), the node each point came from (m,))."""
    k = np.maximum(np.rint(np.asarray(spacing) / d).astype(int), 1)
    rep = np.repeat(np.arange(k.size), k)
    sub = np.arange(rep.size) - np.repeat(np.cumsum(k) - k, k) - 0.5 * (k[rep] - 1)
    return np.stack([x[0][rep] + sub * d, x[1][rep] + 0.5 * (k[rep] - 1) * d]), rep


def _cell_points(x: np.ndarray, spacing, d: float):
    """A graded target's node of cell size k d as k x k points d apart filling its cell:
    (points (2, m), the node each point came from (m,)). The floor profile needs the whole
    cell: with its top row only, a coarse region is a stack of shelves with open bands
    between them, and air that enters one band through any gap reaches under every bin."""
    k = np.maximum(np.rint(np.asarray(spacing) / d).astype(int), 1)
    rep = np.repeat(np.arange(k.size), k * k)
    j = np.arange(rep.size) - np.repeat(np.cumsum(k * k) - k * k, k * k)  # 0 .. k^2 - 1 in each cell
    kr = k[rep]
    off_x = (j % kr - 0.5 * (kr - 1)) * d
    off_y = (j // kr - 0.5 * (kr - 1)) * d
    return np.stack([x[0][rep] + off_x, x[1][rep] + off_y]), rep


def crater_profile(x: np.ndarray, body: np.ndarray, d: float, x0: float, x1: float, spacing=None,
                   smooth: float = 0.0):
    """Surface profile y_s(x) of the connected body: top of the nodes + d/2, per bin of width d.

    The undeformed surface is y_s = 0 (the lattice's top edge). spacing (n,): a
    graded target's cell sizes; a node of cell size k d then stands for k points
    d apart across its cell, each with its top y + k d/2. smooth > 0 makes
    the profile robust at the node scale: each bin takes the median of the bin
    tops within +-smooth of its centre (empty bins left out), so that a feature
    narrower than the window (a missing lattice column, one node standing up)
    does not set the depth or the lips. The impact summary uses smooth = h
    (3 bins at h = 1.2 d; docs/model.md).
    """
    if spacing is not None:
        pts, rep = _cell_tops(x, spacing, d)
        return crater_profile(pts, body[rep], d, x0, x1, smooth=smooth)
    edges = np.arange(x0, x1 + d / 2, d)
    xc = 0.5 * (edges[:-1] + edges[1:])
    xb, yb = x[0][body], x[1][body]
    k = np.floor((xb - x0) / d).astype(int)
    ok = (k >= 0) & (k < xc.size)
    top = np.full(xc.size, -np.inf)
    np.maximum.at(top, k[ok], yb[ok])
    ys = np.where(np.isfinite(top), top + d / 2, np.nan)
    half = int(np.floor(smooth / d + 1e-9)) if smooth > 0 else 0
    if half > 0:
        ys = running_median(ys, half)
    return xc, ys


def _cover(shape, ix, iy, xs, ys, r: float, x0: float, y0: float, p: float) -> np.ndarray:
    """Raster pixels (size p, origin x0, y0) whose centres lie within r of a point (xs, ys); ix, iy:
    the points' pixels."""
    ny, nx = shape
    occ = np.zeros(shape, dtype=bool)
    m = int(np.ceil(r / p)) + 1
    for dy in range(-m, m + 1):
        for dx in range(-m, m + 1):
            jx, jy = ix + dx, iy + dy
            inside = ((jx >= 0) & (jx < nx) & (jy >= 0) & (jy < ny)
                      & ((x0 + (jx + 0.5) * p - xs) ** 2 + (y0 + (jy + 0.5) * p - ys) ** 2 <= r * r))
            occ[jy[inside], jx[inside]] = True
    return occ


def floor_profile(x: np.ndarray, body: np.ndarray, d: float, x0: float, x1: float, spacing=None,
                  smooth: float = 0.0, cover: float = 0.75, sub: int = 4, probe: float = 0.5):
    """Exposed floor y_f(x) of the connected body: like crater_profile, but it sees under an
    overhang (a lip that curls over the crater floor hides the floor from crater_profile).

    Each node covers a disc of radius cover x its spacing (0.75: more than the half
    diagonal of its cell, so an undeformed lattice has no holes). The air is reached by a
    probe, a disc of radius probe x d, moved from above the profile through the rest of a
    raster of d/sub pixels (4-connected): only air the probe can reach counts. A closed void
    inside the material is not the crater, nor is a crevice narrower than the probe (a
    node's width: a gap of one missing node under a node that stands over it, node-scale
    noise that the top profile's median would drop; probe = 0 lets every connected pixel
    of air in). Per bin of width d the floor is the top (+ d/2) of the highest node below
    the lowest air reached; where nothing overhangs this is crater_profile's top.
    smooth: the same running median. spacing (n,): a graded target's cell sizes; a node of
    cell size k d then stands for k x k points d apart filling its cell (the top profile
    of those is crater_profile's).
    """
    if spacing is not None:
        pts, rep = _cell_points(x, spacing, d)
        return floor_profile(pts, body[rep], d, x0, x1, smooth=smooth, cover=cover, sub=sub, probe=probe)
    xc, top = crater_profile(x, body, d, x0, x1)
    xb, yb = x[0][body], x[1][body]
    ok = np.isfinite(top)
    if not np.any(ok):
        return xc, top
    lo, hi = np.nanmin(top), np.nanmax(top)
    ybot = lo - (hi - lo) - 4 * d          # deep enough for any void under an overhang
    r, p, rp = cover * d, d / sub, probe * d
    keep = (xb >= x0 - r - rp) & (xb < x1 + r + rp) & (yb > ybot - r - rp)
    xb, yb = xb[keep], yb[keep]
    nx, ny = xc.size * sub, int(np.ceil((hi + d - ybot) / p))
    ix, iy = np.floor((xb - x0) / p).astype(int), np.floor((yb - ybot) / p).astype(int)
    # where the probe's centre may go: clear of every node's disc by the probe's radius
    free = ~_cover((ny, nx), ix, iy, xb, yb, r + rp, x0, ybot, p)
    # the free pixels above each bin's top are reached; grow them (4-connected) into what they touch
    ypix = ybot + (np.arange(ny) + 0.5) * p
    reach = free & (ypix[:, None] > np.repeat(np.nan_to_num(top, nan=-np.inf), sub)[None, :])
    while True:
        grow = reach.copy()
        grow[:-1] |= reach[1:]
        grow[1:] |= reach[:-1]
        grow[:, 1:] |= reach[:, :-1]
        grow[:, :-1] |= reach[:, 1:]
        grow &= free
        if np.array_equal(grow, reach):
            break
        reach = grow
    # the air the probe sweeps: within its radius of a centre it reached
    swept = reach.copy()
    m = int(np.floor(rp / p + 1e-9))
    for dy in range(-m, m + 1):
        for dx in range(-m, m + 1):
            if (dx, dy) != (0, 0) and (dx * dx + dy * dy) * p * p <= rp * rp * (1 + 1e-9):
                swept[max(0, dy):ny + min(0, dy), max(0, dx):nx + min(0, dx)] |= \
                    reach[max(0, -dy):ny - max(0, dy), max(0, -dx):nx - max(0, dx)]
    col_low = np.where(swept.any(axis=0), ybot + np.argmax(swept, axis=0) * p, np.inf)
    bin_low = col_low.reshape(xc.size, sub).min(axis=1)     # lowest air reached in each bin
    kb = np.floor((xb - x0) / d).astype(int)
    inb = (kb >= 0) & (kb < xc.size)
    kb, yk = kb[inb], yb[inb]
    below = yk < bin_low[kb]
    fl = np.full(xc.size, -np.inf)
    np.maximum.at(fl, kb[below], yk[below])
    ys = np.where(np.isfinite(fl), fl + d / 2, top)
    half = int(np.floor(smooth / d + 1e-9)) if smooth > 0 else 0
    if half > 0:
        ys = running_median(ys, half)
    return xc, ys


def running_median(y: np.ndarray, half: int) -> np.ndarray:
    """Median of y over the window [i - half, i + half] (NaN entries left out; a window
    of NaN only gives NaN; the window is cut at the ends)."""
    pad = np.concatenate([np.full(half, np.nan), np.asarray(y, dtype=float), np.full(half, np.nan)])
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * half + 1)
    out = np.full(win.shape[0], np.nan)
    some = np.any(np.isfinite(win), axis=1)
    out[some] = np.nanmedian(win[some], axis=1)
    return out


def fine_zone_x(x_initial: np.ndarray, spacing, d: float):
    """(x0, x1): the x range of a graded target's finest cells on its initial lattice (their
    nodes' x -+ d/2), or None for a uniform target (spacing None)."""
    if spacing is None:
        return None
    fine = np.asarray(spacing) <= d * (1 + 1e-9)
    return float(x_initial[0][fine].min() - d / 2), float(x_initial[0][fine].max() + d / 2)


def crater_zone(xc: np.ndarray, zone) -> np.ndarray:
    """Mask of the profile bins (centres xc) inside zone = (x0, x1) (all of them for None): the
    crater measures of a graded target are read over its fine zone only (docs/definitions.md)."""
    if zone is None:
        return np.ones(np.shape(xc), dtype=bool)
    return (xc >= zone[0]) & (xc <= zone[1])


def target_crater(x: np.ndarray, body: np.ndarray, x_initial: np.ndarray, d: float, length: float, spacing=None,
                  smooth: float = 0.0):
    """The impact summary's crater: (xc, ys, yf, measures, zone). The profile (crater_profile, the
    stylus reading) spans the target; the measures (crater_measures) are read over zone =
    fine_zone_x (a graded target's finest cells; the whole target for a uniform one): a touch
    or a gap among the coarse cells outside it, 10 to 20 um wide at the study's 2.5 um, is not
    the crater. The depth is the exposed floor's (yf: floor_profile, with the same median: it
    sees under a lip that overhangs the crater, and is the stylus depth where nothing does);
    measures["crater_depth_stylus"] keeps the profile's own. Length, area and lips are the
    profile's (docs/definitions.md)."""
    xc, ys = crater_profile(x, body, d, -length / 2, length / 2, spacing=spacing, smooth=smooth)
    zone = fine_zone_x(x_initial, spacing, d)
    inz = crater_zone(xc, zone)
    m = crater_measures(xc[inz], ys[inz], d)
    _, yf = floor_profile(x, body, d, -length / 2, length / 2, spacing=spacing, smooth=smooth)
    m["crater_depth_stylus"] = m["crater_depth"]
    m["crater_depth"] = crater_measures(xc[inz], yf[inz], d)["crater_depth"]
    return xc, ys, yf, m, zone


def crater_measures(xc, ys, d: float, tol_frac: float = 0.25, pair: bool = True) -> dict:
    """Depth, length, area (per unit thickness), lips of a surface profile (bins of width d).

    pair: the depth is the deepest level that two adjacent bins both reach, so that a pit one
    bin wide does not set it. The profile's median (crater_profile's smooth) drops one such
    pit but keeps two of them one bin apart (two of any three bins), and on a ragged crater
    floor at the node scale one node missing here and there reads up to a node deeper from run
    to run (docs/definitions.md). A tip one bin wide reads at its shallower neighbour: at most
    the wall's slope times d shallower, which vanishes with d. pair = False: the deepest bin.
    """
    tol = tol_frac * d
    y = np.nan_to_num(ys, nan=0.0)
    below = y < -tol
    low = np.maximum(y[:-1], y[1:]) if pair and y.size > 1 else y
    depth = float(max(0.0, -low.min())) if low.size else 0.0
    if np.any(below):
        i0, i1 = np.flatnonzero(below)[[0, -1]]
        length = float(xc[i1] - xc[i0] + d)
        area = float(np.sum(np.where(below, -y, 0.0)) * d)
        lip_front = float(max(0.0, y[i1:].max()))
        lip_back = float(max(0.0, y[: i0 + 1].max()))
    else:
        length = area = 0.0
        lip_front = lip_back = float(max(0.0, y.max()))
    # separate craters: runs of the profile below -tol separated by >= 2 bins at or above it
    runs, inrun, gapn = 0, False, 0
    for b in below:
        if b:
            if not inrun and (runs == 0 or gapn >= 2):
                runs += 1
            inrun, gapn = True, 0
        else:
            if inrun:
                gapn = 0
            inrun = False
            gapn += 1
    return {"crater_depth": depth, "crater_length": length, "crater_area": area, "lip_front": lip_front,
            "lip_back": lip_back, "lip_height": max(lip_front, lip_back), "craters": runs}


def contact_episodes(contacts: np.ndarray, time: np.ndarray, min_gap: float) -> list:
    """(start, end) times of the separate contact episodes (gaps shorter than min_gap merge)."""
    on = contacts > 0
    eps = []
    start = None
    last_on = None
    for k in range(on.size):
        if on[k]:
            if start is None:
                start = time[k]
            elif last_on is not None and time[k] - last_on > min_gap:
                eps.append((start, last_on))
                start = time[k]
            last_on = time[k]
    if start is not None:
        eps.append((start, last_on))
    return eps


def footprints(x0: np.ndarray, tcon: np.ndarray, d: float, min_gap_time: float = 5.0e-6) -> list:
    """Footprints: groups of target nodes touched by the particle.

    Nodes that were in contact are sorted by their initial x; a gap of more than
    2 d between touched nodes starts a new footprint, and within a footprint a
    pause of more than min_gap_time between contacts starts a new one.
    Returns [(x_from, x_to, t_from, t_to), ...] in time order.
    """
    hit = tcon[0] >= 0.0
    if not np.any(hit):
        return []
    order = np.argsort(x0[0][hit])
    xs = x0[0][hit][order]
    t0, t1 = tcon[0][hit][order], tcon[1][hit][order]
    groups, start = [], 0
    for k in range(1, xs.size + 1):
        if k == xs.size or xs[k] - xs[k - 1] > 2.0 * d:
            groups.append(slice(start, k))
            start = k
    out = []
    for g in groups:
        idx = np.argsort(t0[g])
        a, b, xa = t0[g][idx], t1[g][idx], xs[g][idx]
        cur = [xa[0], xa[0], a[0], b[0]]
        for k in range(1, a.size):
            if a[k] > cur[3] + min_gap_time:
                out.append(tuple(cur))
                cur = [xa[k], xa[k], a[k], b[k]]
            else:
                cur = [min(cur[0], xa[k]), max(cur[1], xa[k]), cur[2], max(cur[3], b[k])]
        out.append(tuple(cur))
    return sorted(out, key=lambda e: e[2])


def vertex_impacts(corners: np.ndarray, time: np.ndarray, min_gap: float = 5.0e-6,
                   merge: float = 5.0e-6) -> list:
    """Separate impacts, told apart by the corner of the particle that strikes.

    The paper counts impacts by vertex (its Fig. 15: "the sharper vertex
    contacts the surface ... for the second impact"). corners is the history's
    bit mask per step (bit v set: a boundary point within h of vertex v had a
    contact partner). A vertex's contact episode ends after a pause longer
    than min_gap; an episode that starts within `merge` of the start of the
    running impact, while it is still in contact, joins it (a face landing
    flat touches both its corners at once). Faces touching between corners
    (the particle rolling onto a face) do not start impacts.
    Returns [{"vertices": [v, ...] (0-based, the polygon's CCW order),
    "t_from", "t_to"}, ...] in time order.
    """
    mask = np.asarray(corners, dtype=np.int64)
    eps = []  # (t_from, t_to, vertex)
    if mask.size:
        nv = int(mask.max()).bit_length()
        for v in range(nv):
            on = (mask >> v) & 1
            for a, b in contact_episodes(on, time, min_gap):
                eps.append((a, b, v))
    eps.sort()
    out = []
    for a, b, v in eps:
        cur = out[-1] if out else None
        if cur is not None and a - cur["t_from"] <= merge and a <= cur["t_to"] + min_gap:
            cur["vertices"].append(v)
            cur["t_to"] = max(cur["t_to"], b)
        else:
            out.append({"vertices": [v], "t_from": float(a), "t_to": float(b)})
    return out


def impact_summary(s, frames, hist) -> dict:
    """The impact's results (docs/definitions.md; summary keys in docs/results.md, SI units)."""
    step, t, f, b = frames[-1]
    from . import removal

    x, itype = f["x"], f["itype"]
    # without failed nodes the body is main_body's; with damage see erosion.analysis.removal
    body = removal.target_body(x, f["v"], itype, f.get("damage"), s.node_spacing,
                               removal.V_AWAY * s.case["impact"]["speed"])
    length = s.case["target"]["length_mm"] * 1e-3
    xc, ys, yf, m, zone = target_crater(x, body, frames[0].fields["x"], s.d, length, spacing=s.spacing,
                                        smooth=s.h)
    bt = s.thickness
    from ..model.solid import BODY as B

    b0 = frames[0].body
    v_i, w_i = np.hypot(b0[B.vx], b0[B.vy]), b0[B.omega]
    v_r, w_r = np.hypot(b[B.vx], b[B.vy]), b[B.omega]
    e_i = 0.5 * s.mass * v_i**2 + 0.5 * s.inertia * w_i**2
    e_r = 0.5 * s.mass * v_r**2 + 0.5 * s.inertia * w_r**2
    direction = 1.0 if b0[B.vx] >= 0 else -1.0
    eps = contact_episodes(hist["contacts"], hist["time"], min_gap=5e-6)
    feet = footprints(frames[0].fields["x"], s.state.tcon, s.d)
    hits = vertex_impacts(hist["corners"], hist["time"]) if "corners" in hist else []
    desc = s.descriptors
    e_target0 = float(hist["target_kinetic"][0] + hist["target_internal"][0]) if hist["time"].size else 0.0
    summary = {
        "rebound_speed": float(v_r),
        "rebound_angle_deg": float(np.degrees(np.arctan2(b[B.vy], direction * b[B.vx]))),
        "rebound_omega": float(direction * w_r),
        "rebound_velocity": [float(b[B.vx]), float(b[B.vy])],
        "energy_loss": float(1.0 - e_r / e_i),
        "particle_energy_initial_per_thickness": float(e_i),
        "particle_energy_final_per_thickness": float(e_r),
        "target_energy_gain_per_thickness": float(hist["target_kinetic"][-1] + hist["target_internal"][-1]
                                                  - e_target0) if hist["time"].size else 0.0,
        "crater_depth": m["crater_depth"], "crater_depth_stylus": m["crater_depth_stylus"],
        "crater_length": m["crater_length"], "crater_area": m["crater_area"],
        "crater_volume": m["crater_area"] * bt, "craters": m["craters"],
        "lip_front": m["lip_front"], "lip_back": m["lip_back"], "lip_height": m["lip_height"],
        "contact_episodes": len(hits) if hits else min(len(feet), 1),
        "impacts": hits,
        "footprints": [{"x_from": float(a), "x_to": float(b), "t_from": float(c), "t_to": float(e)}
                       for a, b, c, e in feet],
        "contact_intervals": [[float(a), float(c)] for a, c in eps],
        "max_contacts": int(hist["contacts"].max()) if hist["time"].size else 0,
        "rake_angle_deg": float(desc.rake_deg), "angularity_deg": float(desc.angularity_deg),
        "offset_angle_deg": float(desc.offset_deg), "impacting_vertex": int(desc.vertex),
        "particle_mass": float(s.mass * bt), "particle_inertia": float(s.inertia * bt), "thickness": bt,
        "max_plastic_strain": float(f["eps_p"].max()), "max_temperature": float(f["temperature"].max()),
        "_profile": (xc, ys, yf),
    }
    if zone is not None:  # graded: where the measures are read, and the touches outside it (coarse cells)
        summary["fine_zone_x"] = list(zone)
        summary["footprints_outside_fine_zone"] = sum(a < zone[0] or b > zone[1] for a, b, _, _ in feet)
    spans = [(e["t_from"], e["t_to"]) for e in hits] or [(e[2], e[3]) for e in feet]
    summary.update(removal.removal_summary(s, frames, hist, body, spans, direction))
    summary["mechanism"] = classify(summary)
    return summary


def classify(r: dict) -> str:
    """A first mechanism label from the run's own evidence (rules documented in docs/mechanisms.md).

    * prying-off: backward rotation and rebound angle above 90 deg (the particle levers back);
    * cutting-II (machining): backward rotation and a chip formed by the particle
      (chip_mass + separated_chip_mass > 0: material that the particle touched and that left
      the target, cut off by failure or parted by numerical separation; erosion.analysis.removal);
    * cutting-I: forward rotation and a front lip at least a third of the crater depth,
      or a chip formed in front of the impact that cut it;
    * ploughing: otherwise (material displaced to the lips, no chip).
    Summaries without chip_mass (older runs) use removed_mass.
    """
    backward = r["rebound_omega"] > 0
    chip = r.get("chip_mass", r["removed_mass"]) + r.get("separated_chip_mass", 0.0) > 0
    if backward and r["rebound_angle_deg"] > 90:
        return "prying-off"
    if backward and chip:
        return "cutting-II"
    if not backward and ((r["lip_front"] > r["crater_depth"] / 3 and r["crater_depth"] > 0)
                         or (chip and r.get("chip_side") == "front")):
        return "cutting-I"
    return "ploughing"
