"""Removed material and chips of an impact (docs/model.md, "Removed mass and chips").

* The target body: the nodes linked to the fixed layers by links between
  *intact* nodes closer than 1.5 d (a failed node, D >= 1, carries no
  tension, so it holds nothing to the body), plus the failed nodes that lie
  on it (linked to it through any nodes within 1.5 d) and are not moving
  away (upward speed below v_away).
* Removed: every other node: intact material cut off from the body
  (through a gap or through failed nodes), and failed nodes that are
  detached or moving away.
* Chips: the connected groups (1.5 d) of removed nodes. A chip *formed by
  the particle* has at least one node the particle touched; it belongs to
  the impact during which its first node was touched, and lies in front of
  or behind that impact's touched nodes (initial positions, along the
  direction of travel).
* How a chip parted (:func:`partings`): its *broken links* are the links of
  the initial lattice (1.5 d) from the piece it came from (the removed nodes
  it was joined to at the start) to the body. A chip is *cut off by failure*
  when every broken link has a failed node at one end: its piece parted from
  the target through failed material. Any other chip parted where intact
  nodes simply moved apart, which the material law did not allow but the
  SPH scheme did: a *numerical separation*. Only chips cut off by failure
  count as removed material (removed_mass, chip_mass); the others are
  reported apart (numerical_separation_mass, separated_chip_mass, with where
  they parted).

Without failed nodes the body is the connected group of the fixed layers, as
in analysis.main_body, nothing is removed, and whatever left the body is a
numerical separation.
"""

from __future__ import annotations

import numpy as np

from . import components

LINK = 1.5  # link length / d
V_AWAY = 0.05  # a failed node moving up faster than this fraction of the impact speed is moving away


def _labels(x: np.ndarray, mask: np.ndarray, d) -> np.ndarray:
    """Connected-group labels (1.5 d links) of the nodes in mask; -1 outside it (d: the
    spacing, or per node on a graded lattice)."""
    lab = np.full(mask.size, -1)
    idx = np.flatnonzero(mask)
    if idx.size:
        dd = np.asarray(d, dtype=float)
        sub = components.connected_components(np.asfortranarray(x[:, idx]), LINK * (dd[idx] if dd.ndim else dd))
        lab[idx] = idx[sub]
    return lab


def _group_of_fixed(lab: np.ndarray, itype: np.ndarray) -> np.ndarray:
    ok = lab >= 0
    fixed = ok & (itype <= 0)
    pick = lab[fixed] if np.any(fixed) else lab[ok]
    if pick.size == 0:
        return np.zeros(lab.size, dtype=bool)
    vals, counts = np.unique(pick, return_counts=True)
    return lab == vals[np.argmax(counts)]


def target_body(x: np.ndarray, v: np.ndarray, itype: np.ndarray, damage, d: float, v_away: float) -> np.ndarray:
    """Mask of the target body (module docstring); damage None or all < 1: components.main_body."""
    failed = np.zeros(x.shape[1], dtype=bool) if damage is None else np.asarray(damage) >= 1.0
    if not np.any(failed):
        return components.main_body(x, itype, d)
    intact = _group_of_fixed(_labels(x, ~failed, d), itype)
    attached = _group_of_fixed(_labels(x, np.ones(failed.size, dtype=bool), d), itype)
    resting = failed & attached & (v[1] <= v_away)
    # failed nodes resting on the body only through removed intact nodes (a chip) are not on the body
    lab = _labels(x, intact | resting, d)
    return _group_of_fixed(lab, itype)


def partings(x0: np.ndarray, lab: np.ndarray, failed: np.ndarray, d) -> dict:
    """How each chip parted from the target: {label: (broken, intact_broken, x, y)} for every
    chip label of lab (>= 0; -1: the body). The chip's *piece* is the connected group, on the
    initial lattice (x0, 1.5 d links), of the removed nodes it came from (a piece that broke up
    in flight gives several chips, each judged by its piece). broken: the links of the initial
    lattice from the piece to the body; intact_broken: those with no failed node at either end;
    x, y: the mean initial midpoint of the intact ones (where the piece parted from the target
    without failure; nan if none)."""
    n = lab.size
    radius = np.broadcast_to(LINK * np.asarray(d, dtype=float), (n,))
    from .. import core

    pairs = np.asarray(core.neighbour_pairs(np.asfortranarray(x0), np.ascontiguousarray(radius), 1.0, "cells"))
    pairs = pairs.reshape(-1, 2).astype(np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    off = lab >= 0
    inside = off[i] & off[j]
    piece = components.graph_components(n, i[inside], j[inside])  # nodes of the body: each its own
    cut = off[i] != off[j]  # a link from a removed node to the body
    i, j = i[cut], j[cut]
    owner = np.where(off[i], piece[i], piece[j])
    intact = ~(failed[i] | failed[j])
    mid = 0.5 * (x0[:, i] + x0[:, j])
    out = {}
    for g in np.unique(lab[off]):
        mine = np.isin(owner, np.unique(piece[lab == g]))
        ok = mine & intact
        xm = mid[:, ok].mean(axis=1) if np.any(ok) else (np.nan, np.nan)
        out[int(g)] = (int(mine.sum()), int(ok.sum()), float(xm[0]), float(xm[1]))
    return out


def chips(x0: np.ndarray, x: np.ndarray, removed: np.ndarray, mass: np.ndarray, tcon: np.ndarray, d: float,
          impacts: list, direction: float, failed: np.ndarray | None = None) -> list:
    """The chips (connected groups of removed nodes), largest first.

    Each: mass (per unit thickness), nodes, x0/y0 (initial centroid), touched
    (nodes the particle touched), impact (1-based, the impact during which its
    first node was touched; 0: never touched), side ("front"/"back" of that
    impact's touched nodes along the direction of travel; "" if untouched);
    how it parted (:func:`partings`): by ("failure": every broken link has a failed end;
    "separation": some do not), broken_links, intact_broken_links, and parted_x/parted_y
    (the mean initial midpoint of its intact broken links; None if none).
    """
    lab = _labels(x, removed, d)
    failed = np.zeros(removed.size, dtype=bool) if failed is None else np.asarray(failed, dtype=bool)
    how = partings(x0, lab, failed, d)
    out = []
    for g in np.unique(lab[lab >= 0]):
        m = lab == g
        w = mass[m]
        c0 = (x0[:, m] * w).sum(axis=1) / w.sum()
        t_first = tcon[0][m]
        hit = t_first >= 0.0
        impact, side = 0, ""
        if np.any(hit):
            t = float(t_first[hit].min())
            k = 0
            for j, imp in enumerate(impacts):
                if imp[0] <= t + 1e-12:
                    k = j
            impact = k + 1
            a, b = impacts[k]
            touched = (tcon[0] >= a - 1e-12) & (tcon[0] <= b + 1e-12)
            xt = x0[0][touched].mean() if np.any(touched) else c0[0]
            side = "front" if direction * (c0[0] - xt) > 0 else "back"
        broken, loose, px, py = how[int(g)]
        out.append({"mass": float(w.sum()), "nodes": int(m.sum()), "x0": float(c0[0]), "y0": float(c0[1]),
                    "touched": int(hit.sum()), "impact": impact, "side": side,
                    "by": "separation" if loose else "failure", "broken_links": broken,
                    "intact_broken_links": loose, "parted_x": px if loose else None,
                    "parted_y": py if loose else None})
    out.sort(key=lambda c: -c["mass"])
    return out


def removal_summary(s, frames, hist, body: np.ndarray, impacts: list, direction: float) -> dict:
    """Summary entries of the damage and the removed material (SI; masses and energies in kg and J)."""
    _, _, f, _ = frames[-1]
    bt = s.thickness
    dmg = f.get("damage")
    failed = np.zeros(body.size, dtype=bool) if dmg is None else np.asarray(dmg) >= 1.0
    removed = ~body
    x0 = frames[0].fields["x"]
    ch = chips(x0, f["x"], removed, f["mass"], s.state.tcon, s.node_spacing, impacts, direction, failed)
    cut = [c for c in ch if c["by"] == "failure"]
    loose = [c for c in ch if c["by"] == "separation"]
    formed = [c for c in cut if c["impact"] > 0]
    touched = [c for c in ch if c["impact"] > 0]  # by failure or by separation: the mechanism's evidence
    m = f["mass"]
    ke = 0.5 * m * np.sum(np.asarray(f["v"]) ** 2, axis=0)
    ie = m * np.asarray(f["e"])
    e0 = frames[0].fields
    ke0 = 0.5 * m * np.sum(np.asarray(e0["v"]) ** 2, axis=0)
    ie0 = m * np.asarray(e0["e"])
    out = {
        "removed_mass": float(sum(c["mass"] for c in cut) * bt),
        "removed_nodes": int(sum(c["nodes"] for c in cut)),
        "numerical_separation_mass": float(sum(c["mass"] for c in loose) * bt),
        "numerical_separation_nodes": int(sum(c["nodes"] for c in loose)),
        "separated_chip_mass": float(sum(c["mass"] for c in loose if c["impact"] > 0) * bt),
        "failed_nodes": int(failed.sum()),
        "removed_failed_nodes": int((failed & removed).sum()),
        "chip_mass": float(sum(c["mass"] for c in formed) * bt),
        "chip_impact": int(touched[0]["impact"]) if touched else 0,
        "chip_side": touched[0]["side"] if touched else "",
        "chips": [{**c, "mass": c["mass"] * bt} for c in ch[:10]],
        "removed_kinetic_energy": float(ke[removed].sum() * bt),
        "removed_energy_gain": float((ke + ie - ke0 - ie0)[removed].sum() * bt),
        "body_energy_gain": float((ke + ie - ke0 - ie0)[~removed].sum() * bt),
    }
    return out

