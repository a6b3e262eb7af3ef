"""Checks of an impact case made before anything is allocated (docs/limits.md).

* :func:`check_keys` (defined in ``case``, which calls it from ``resolve``):
  a key that the chosen options ignore is an error that names it
  (data-driven: :data:`USED_WHEN`).
* :func:`estimate`: nodes, boundary points, pairs, memory, time steps and run
  time of a case, from its numbers alone (nothing of the size of the run is
  built); ``--dry-run`` prints it.
* :func:`check_case`: the physical sanity of a case (a particle that fits the
  target and can reach it, speeds well below the target's sound speed, enough
  free layers and nodes across the target) and the memory limit
  ``limits.memory_gib``; ``impact.setup`` calls it first.
* :func:`check_output_dir`: an output folder that can be made and written,
  checked before any work starts.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

from ..case import USED_WHEN, CaseError, check_keys  # noqa: F401  (the key check lives in case)

MM = 1.0e-3

#: the documented limits (docs/limits.md)
MAX_MACH = 0.2            # impact speed (and the spin's tip speed) / the target's bulk sound speed c0
MIN_FREE_LAYERS = 3       # node layers not held fixed, across the depth and (fixed sides) the length
MIN_NODES_ACROSS = 5      # nodes across the target's depth and length
BYTES_PER_NODE = 1400     # whole impact run, measured: 1,357-1,372 B per node at 102,209 nodes
BYTES_BASE = 40e6         # the interpreter with numpy and h5py
BYTES_PER_BODY_PAIR = 24  # set-up: boundary point x vertex distances (the corner tags)
BYTES_PER_FRAME_NODE = 170  # disk: one stored frame per node (frames.partial/ and results.h5)
NS_PER_PARTICLE_STEP = {1: 350.0, 2: 200.0}  # measured, docs/performance.md (bench_impact)


# ---------------------------------------------------------------- estimates
def _lattice(c: dict) -> tuple[int, int]:
    t = c["target"]
    d = t["spacing_mm"]
    # as lattice.target_block: whole numbers of nodes (floats here: no overflow for absurd sizes)
    return (max(round(min(t["length_mm"] / d, 1e18)), 1),  # capped: refused by the memory limit anyway
            max(round(min(t["depth_mm"] / d, 1e18)), 1))


def _particle(c: dict):
    """(number of vertices, perimeter [m], largest size [m], polygon or None) without building
    anything large: a regular polygon's numbers come from its formula."""
    p = c["particle"]
    if p["shape"] == "regular_polygon":
        n, r = p["n_sides"], p["circumradius_mm"] * MM
        return n, 2 * n * r * math.sin(math.pi / n), 2 * r, None
    from ..model.particle import build_polygon

    poly = build_polygon(p)
    return poly.n_vertices, float(poly.perimeter), float(max(poly.feret_diameters)), poly


def estimate(c: dict, threads: int = 1) -> dict:
    """What a case needs: nodes, boundary points, pairs, memory, steps and time (upper bounds)."""
    from ..model import materials

    t, p, im, nu = c["target"], c["particle"], c["impact"], c["numerics"]
    nx, ny = _lattice(c)
    nodes = float(nx) * float(ny)
    nv, perimeter, size, _ = _particle(c)
    bspacing = (p["boundary_spacing_mm"] or t["spacing_mm"]) * MM
    points = perimeter / bspacing + nv
    neighbours = math.pi * (2 * t["h_factor"]) ** 2  # nodes within 2h in 2D
    c0 = float(materials.target(t["material"])["c0"])
    d, h = t["spacing_mm"] * MM, t["h_factor"] * t["spacing_mm"] * MM
    tip = im["speed"] + abs(im["omega"]) * size / 2
    dt = nu["cfl"] * h / (c0 + tip)
    steps = nu["t_end"] / dt
    if nu["max_steps"]:
        steps = min(steps, nu["max_steps"])
    ns = NS_PER_PARTICLE_STEP[min(max(int(threads), 1), 2)]
    memory = BYTES_BASE + nodes * BYTES_PER_NODE + points * (nv * BYTES_PER_BODY_PAIR + 100)
    return {"nodes": nodes, "nx": nx, "ny": ny, "boundary_points": points, "vertices": nv,
            "pairs": nodes * neighbours / 2, "memory_bytes": memory, "memory_limit_bytes": c["limits"]["memory_gib"]
            * 2**30, "dt": dt, "steps": steps, "time_s": nodes * steps * ns * 1e-9, "threads": threads,
            "disk_bytes": nodes * (c["output"]["frames"] + 2) * BYTES_PER_FRAME_NODE * 2,
            "particle_size_m": size, "d": d, "c0": c0, "graded": t["grading"] == "graded"}


def with_nodes(e: dict, nodes: int) -> dict:
    """The estimate ``e`` of a graded case with the node count of its built target: the
    pairs, memory, disk and time that scale with the nodes scaled to it (the time step is the
    fine spacing's, as in the run: every node steps at it). ``uniform_nodes`` keeps the
    uniform block's count that ``estimate`` assumed (its upper bound)."""
    out = dict(e)
    ratio = nodes / e["nodes"]
    out.update(nodes=float(nodes), uniform_nodes=e["nodes"], pairs=e["pairs"] * ratio,
               time_s=e["time_s"] * ratio, disk_bytes=e["disk_bytes"] * ratio,
               memory_bytes=e["memory_bytes"] - (e["nodes"] - nodes) * BYTES_PER_NODE)
    return out


def _si(v: float, unit: str) -> str:
    for f, pre in ((1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(v) >= f:
            return f"{v / f:.3g} {pre}{unit}"
    return f"{v:.3g} {unit}"


def describe(e: dict) -> str:
    """The estimate as --dry-run prints it."""
    if "uniform_nodes" in e:
        lattice = f"graded; {e['uniform_nodes']:,.0f} on a uniform block at the surface spacing"
    elif e.get("graded"):
        lattice = f"{e['nx']:,} x {e['ny']:,} at the surface spacing: a graded target has fewer, this is a bound"
    else:
        lattice = f"{e['nx']:,} x {e['ny']:,}"
    return "\n".join([
        f"nodes: {e['nodes']:,.0f} ({lattice}); boundary points {e['boundary_points']:,.0f} "
        f"on {e['vertices']:,} vertices; neighbour pairs about {e['pairs']:,.0f}",
        f"memory: about {e['memory_bytes'] / 2**30:.3g} GiB (limit {e['memory_limit_bytes'] / 2**30:.3g} GiB, "
        f"limits.memory_gib); disk about {e['disk_bytes'] / 2**30:.3g} GiB",
        f"time step about {e['dt'] * 1e9:.3g} ns: at most {e['steps']:,.0f} steps (the run stops earlier when the "
        f"particle has left)",
        f"wall time at most about {_duration(e['time_s'])} on {e['threads']} thread(s) "
        f"({NS_PER_PARTICLE_STEP[min(max(e['threads'], 1), 2)]:.0f} ns per node and step)"])


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    if s < 2 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.3g} days"


# ---------------------------------------------------------------- checks
def check_case(c: dict, threads: int = 1) -> dict:
    """Refuse a case that is not physical or does not fit the limits; returns the estimate."""
    from ..model import materials

    t, p, im, nu = c["target"], c["particle"], c["impact"], c["numerics"]
    nx, ny = _lattice(c)
    for name, n, extent in (("depth", ny, "depth_mm"), ("length", nx, "length_mm")):
        if t[extent] / t["spacing_mm"] < MIN_NODES_ACROSS - 0.5:
            raise CaseError(f"target.spacing_mm = {t['spacing_mm']!r}: {t[extent] / t['spacing_mm']:.3g} nodes "
                            f"across the target's {name} (target.{extent} = {t[extent]!r}); at least "
                            f"{MIN_NODES_ACROSS} are needed")
    free = ny - t["fixed_layers"]
    if free < MIN_FREE_LAYERS:
        raise CaseError(f"target.fixed_layers = {t['fixed_layers']}: leaves {max(free, 0)} free node layers of "
                        f"{ny} across the depth; at least {MIN_FREE_LAYERS} must be free")
    if t["fixed_sides"] and nx - 2 * t["fixed_layers"] < MIN_FREE_LAYERS:
        raise CaseError(f"target.fixed_layers = {t['fixed_layers']}: with fixed sides it leaves "
                        f"{max(nx - 2 * t['fixed_layers'], 0)} free node columns of {nx}; at least "
                        f"{MIN_FREE_LAYERS} must be free (or target.fixed_sides = false)")
    c0 = float(materials.target(t["material"])["c0"])
    vmax = MAX_MACH * c0
    if im["speed"] > vmax:
        raise CaseError(f"impact.speed = {im['speed']!r}: beyond the model's range; at most {vmax:.0f} m/s "
                        f"({MAX_MACH} x the sound speed {c0:.0f} m/s of {t['material']})")
    length = t["length_mm"] * MM
    x0 = im["x_mm"] * MM
    if not (-length / 2 < x0 < length / 2):
        raise CaseError(f"impact.x_mm = {im['x_mm']}: the impacting vertex must start above the target "
                        f"(x from {-length / 2 / MM:.3f} to {length / 2 / MM:.3f} mm)")
    # the vertex count bounds the set-up's memory before a polygon is built
    e_mem = BYTES_BASE + float(nx) * float(ny) * BYTES_PER_NODE
    nv = p["n_sides"] if p["shape"] == "regular_polygon" else 0
    if e_mem + float(nv) ** 2 * BYTES_PER_BODY_PAIR > c["limits"]["memory_gib"] * 2**30:
        e = {"memory_bytes": e_mem + float(nv) ** 2 * BYTES_PER_BODY_PAIR}
        _refuse_memory(c, e, f"{nx * ny:,} nodes" + (f", {nv:,} vertices" if nv else ""),
                       {"nodes": float(nx) * float(ny) * BYTES_PER_NODE, "body": float(nv) ** 2 * BYTES_PER_BODY_PAIR})
    e = estimate(c, threads)
    size = e["particle_size_m"]
    if size > length:
        raise CaseError(f"particle: {size / MM:.4g} mm across, larger than the target (target.length_mm = "
                        f"{t['length_mm']!r}); make the target longer or the particle smaller")
    if abs(im["omega"]) * size / 2 > vmax:
        raise CaseError(f"impact.omega = {im['omega']!r}: the particle's corners would move at "
                        f"{abs(im['omega']) * size / 2:.0f} m/s; at most {vmax:.0f} m/s ({MAX_MACH} x the sound "
                        f"speed of {t['material']})")
    a = math.radians(im["angle_deg"])
    vy = im["speed"] * math.sin(a)
    reach = im["gap_mm"] * MM / vy
    if reach >= nu["t_end"]:
        raise CaseError(f"impact.gap_mm = {im['gap_mm']!r}: the particle needs {reach:.3g} s to reach the target, "
                        f"not less than numerics.t_end = {nu['t_end']!r}")
    xland = x0 + im["gap_mm"] * MM / math.tan(a)
    if not (-length / 2 < xland < length / 2):
        raise CaseError(f"impact.gap_mm = {im['gap_mm']!r}: the impacting vertex would reach the surface at "
                        f"x = {xland / MM:.3f} mm, beyond the target (x from {-length / 2 / MM:.3f} to "
                        f"{length / 2 / MM:.3f} mm)")
    if e["memory_bytes"] > e["memory_limit_bytes"]:
        _refuse_memory(c, e, f"{e['nodes']:,.0f} nodes, {e['boundary_points']:,.0f} boundary points on "
                             f"{e['vertices']:,} vertices",
                       {"nodes": e["nodes"] * BYTES_PER_NODE,
                        "body": e["boundary_points"] * (e["vertices"] * BYTES_PER_BODY_PAIR + 100)})
    return e


def _memory(c: dict) -> float:
    """The estimate's memory [bytes] of a case, from its numbers alone (for :func:`_fit`)."""
    t, p = c["target"], c["particle"]
    nx, ny = _lattice(c)
    nv, perimeter, _, _ = _particle(c)
    points = perimeter / ((p["boundary_spacing_mm"] or t["spacing_mm"]) * MM) + nv
    return BYTES_BASE + float(nx) * float(ny) * BYTES_PER_NODE + points * (nv * BYTES_PER_BODY_PAIR + 100)


#: the keys that make a case large: (table, key, part of the estimate, True where a larger value needs more)
_SIZE_KEYS = (("target", "spacing_mm", "nodes", False), ("target", "length_mm", "nodes", True),
              ("target", "depth_mm", "nodes", True), ("particle", "boundary_spacing_mm", "body", False),
              ("particle", "n_sides", "body", True))


def _fit(c: dict, table: str, key: str, grows: bool, limit: float):
    """The value of table.key nearest to the case's that fits the memory limit, everything
    else as it is (None where no value does)."""
    import copy

    v0 = c[table][key] or (c["target"]["spacing_mm"] if key == "boundary_spacing_mm" else 0)
    trial = copy.deepcopy(c)

    def fits(v):
        trial[table][key] = v
        try:
            return _memory(trial) <= limit
        except (ValueError, ZeroDivisionError, OverflowError):
            return False
    if key == "n_sides":
        lo, hi = 3, int(v0)
        if not fits(lo):
            return None
        while hi - lo > 1:  # the largest count that fits
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        return lo
    if grows:  # the largest value that fits, down from v0
        lo, hi = v0 * 1e-30, v0
    else:  # the smallest value that fits, up from v0
        lo, hi = v0, v0 * 1e30
    if not fits(lo if grows else hi):
        return None
    for _ in range(200):  # bisection in the logarithm
        mid = math.sqrt(lo * hi)
        if fits(mid) == grows:
            lo = mid
        else:
            hi = mid
        if hi / lo < 1 + 1e-4:
            break
    return lo if grows else hi


def _driver(c: dict, parts: dict) -> str:
    """Which key makes the case large, and what value of it would fit the limit."""
    from ..case import defaults

    d0 = defaults()
    t, p = c["target"], c["particle"]
    part = max(parts, key=parts.get)
    ratios = {}
    for table, key, where, grows in _SIZE_KEYS:
        if where != part or (key == "n_sides" and p["shape"] != "regular_polygon"):
            continue
        v, v0 = c[table][key], d0[table][key]
        if key == "boundary_spacing_mm":
            if not v:
                continue  # unset: the target's spacing, named with it
            v0 = v0 or d0["target"]["spacing_mm"]
        if v and v0:
            ratios[(table, key, grows)] = v / v0 if grows else v0 / v
    if part == "body" and not ratios and p["shape"] == "polygon":
        return (f"the particle's boundary points drive it: {parts['body'] / 2**30:.3g} GiB for its vertices "
                f"(particle.vertices_mm or particle.vertices_file); give fewer vertices")
    if not ratios:
        ratios[("target", "spacing_mm", False)] = 1.0
    table, key, grows = max(ratios, key=ratios.get)
    fit = _fit(c, table, key, grows, c["limits"]["memory_gib"] * 2**30)
    n = parts["nodes"] / BYTES_PER_NODE
    what = {"nodes": f"{n:,.0f} target nodes" if n < 1e15 else f"{n:.3g} target nodes",
            "body": f"{parts['body'] / 2**30:.3g} GiB for the particle's boundary points"}[part]
    head = f"{table}.{key} = {c[table][key]!r} drives it ({what})"
    if fit is None:
        return head + f"; no value of {table}.{key} alone fits the limit"
    fit_s = f"{fit:,}" if isinstance(fit, int) else f"{fit:.3g}"
    return head + f"; with everything else as it is, {table}.{key} {'<=' if grows else '>='} {fit_s} fits the limit"


def _refuse_memory(c, e, what, parts):
    raise CaseError(f"the case needs about {e['memory_bytes'] / 2**30:.3g} GiB ({what}), more than the limit "
                    f"limits.memory_gib = {c['limits']['memory_gib']!r} GiB; {_driver(c, parts)}; raise the limit "
                    "(--set limits.memory_gib=N or --max-memory-gib N) or coarsen the case")


def check_free_space(out, need_bytes: float, strict: bool = False) -> None:
    """The output folder's file system against the run's estimated output (the estimate's
    disk_bytes: frames x nodes): a warning on stderr where it has less free space, a
    MachineError with ``strict``."""
    import sys

    from ..errors import MachineError
    from ..io.faults import existing_parent, free_bytes, size_words

    free = free_bytes(out)
    if free is None or need_bytes <= free:
        return
    msg = (f"{out}: the run's output needs about {size_words(need_bytes)} (output.frames frames of every node), "
           f"and {existing_parent(out)} has {size_words(free)} free")
    if strict:
        raise MachineError(msg + "; free space, write elsewhere (--out) or store fewer frames (output.frames), "
                                 "or leave out --strict to start anyway")
    print(f"warning: {msg}; the run stops when the disk is full, and its last checkpoint is kept "
          "(free space, then run again with --resume)", file=sys.stderr)


def check_output_dir(path, what: str = "--out") -> None:
    """The folder can be made and written: no file in the way, the permission to write."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise CaseError(f"{what} {str(p)!r}: a file is in the way (it must be a directory)")
    a = p
    while not a.exists():
        if a.is_symlink():
            raise CaseError(f"{what} {str(p)!r}: {str(a)!r} is a broken link")
        a = a.parent
    if not a.is_dir():
        raise CaseError(f"{what} {str(p)!r}: {str(a)!r} is a file, not a directory")
    try:
        fd, probe = tempfile.mkstemp(prefix=".erosion-probe-", dir=a)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CaseError(f"{what} {str(p)!r}: cannot write in {str(a)!r} ({exc.strerror or exc})") from None
