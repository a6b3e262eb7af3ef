"""Can a particle in free flight touch the target again? (the run's stop test)

The particle leaves the target moving up and spinning. In free flight (straight
line, constant spin) every point of its outline follows a known path. The run
may end when no point of the outline, over the whole future flight, comes within
the contact distance of the target's connected body.

Two tests, the second only where the first fails:

* against the target's highest point (a flat roof over the whole target): the
  particle's lowest point, over the flight, is above it;
* against the target's top, column by column (:func:`reach_profile`): every
  piece of the outline is above the highest node reach under the columns that
  piece spans, at every sampled time. This ends a run as soon as the particle
  has cleared its own crater and lip, instead of waiting until it has risen
  above the target's highest point anywhere.

Both are conservative: a piece is compared with its lowest end against the
highest reach under its whole span, and the reach of a node is a square of half
width r around it (r = its contact distance plus half the fine spacing), not a disc.
"""

from __future__ import annotations

import numpy as np


def reach_profile(x: np.ndarray, y: np.ndarray, reach: np.ndarray, x0: float, width: float, nbins: int) -> np.ndarray:
    """Highest y + reach of the nodes over each of nbins columns of the given width from x0.

    A node counts in every column within its reach to either side. Columns no
    node reaches hold -inf.
    """
    top = np.full(nbins, -np.inf)
    lo = np.clip(np.floor((x - reach - x0) / width).astype(np.int64), 0, nbins - 1)
    hi = np.clip(np.floor((x + reach - x0) / width).astype(np.int64), 0, nbins - 1)
    val = y + reach
    span = int((hi - lo).max(initial=0))
    for k in range(span + 1):
        m = lo + k <= hi
        np.maximum.at(top, lo[m] + k, val[m])
    return top


class RangeMax:
    """Maxima of an array over index ranges [i, j], many at once (a sparse table)."""

    def __init__(self, a: np.ndarray):
        self.levels = [np.asarray(a, dtype=float)]
        k = 1
        while 2 * k <= a.size:
            prev = self.levels[-1]
            self.levels.append(np.maximum(prev[:-k], prev[k:]))
            k *= 2

    def __call__(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        n = j - i + 1
        lev = np.floor(np.log2(np.maximum(n, 1))).astype(np.int64)
        out = np.empty(i.shape)
        for q in np.unique(lev):
            m = lev == q
            t = self.levels[q]
            out[m] = np.maximum(t[i[m]], t[j[m] - (1 << int(q)) + 1])
        return out


def outline_points(vertices: np.ndarray, piece: float) -> np.ndarray:
    """The closed outline (body frame) cut into pieces no longer than `piece`: their end points, in order
    (the first point repeated at the end)."""
    pts = []
    nv = len(vertices)
    for a in range(nv):
        p, q = vertices[a], vertices[(a + 1) % nv]
        m = max(1, int(np.ceil(np.hypot(*(q - p)) / piece)))
        s = np.arange(m)[:, None] / m
        pts.append(p[None, :] + s * (q - p)[None, :])
    pts.append(vertices[:1])
    return np.concatenate(pts)


def touches_in_flight(outline: np.ndarray, xc: float, yc: float, theta: float, vx: float, vy: float, omega: float,
                      roof: float, profile=None) -> bool:
    """True when the outline (body frame, closed: see :func:`outline_points`), flying freely from the
    given state, can come within reach of the target (:func:`first_touch` is not None)."""
    return first_touch(outline, xc, yc, theta, vx, vy, omega, roof, profile) is not None


def first_touch(outline: np.ndarray, xc: float, yc: float, theta: float, vx: float, vy: float, omega: float,
                roof: float, profile=None):
    """(t, dt) where the outline (body frame, closed: see :func:`outline_points`), flying freely from
    the given state, can come within reach of the target: t the first sampled time (from now) at
    which it can, dt the sampling interval (the touch may come up to dt before t); None where it
    never can. (0.0, 0.0) where the flight cannot be followed to an end (see below): it may touch now.

    roof: the highest reach of the target (y + contact distance of its highest node).
    profile: (x0, width, heights) of :func:`reach_profile`, for the column test; None: the roof alone.
    The flight is followed until the whole particle is above the roof (vy > 0) or, with a
    profile, has passed beyond the end of the target it moves towards (vx != 0; this also ends
    the flight of a particle that leaves moving slightly down), whichever comes first, in time
    steps of at most 0.02 rad of spin and half a column of travel. A particle that does
    neither (vy <= 0 and no way past the target's ends) can touch again.
    """
    radius = float(np.hypot(outline[:, 0], outline[:, 1]).max())
    horizons = []
    if vy > 0.0:
        horizons.append(max(0.0, (roof + radius - yc) / vy))
    if profile is not None and vx != 0.0:
        x0, width, heights = profile
        if vx > 0.0:  # until its left-most point is past the right end
            horizons.append(max(0.0, (x0 + heights.size * width + radius - xc) / vx))
        else:
            horizons.append(max(0.0, (xc + radius - x0) / -vx))
    if not horizons:
        return (0.0, 0.0)
    horizon = min(horizons)
    travel = 0.0 if profile is None else horizon * float(np.hypot(vx, vy)) / (0.5 * profile[1])
    nsamp = int(min(20000, max(200, horizon * abs(omega) / 0.02, travel)))
    tt = np.linspace(0.0, horizon, nsamp)
    table = None if profile is None else RangeMax(profile[2])
    # the sampled times in blocks, so that a fast spin over a long flight (up to 20,000 times
    # a few hundred outline points) never holds more than about a million points at once
    block = max(1, 1_000_000 // len(outline))
    step = float(tt[1] - tt[0]) if nsamp > 1 else 0.0
    for k in range(0, nsamp, block):
        i = _block_touches(outline, tt[k:k + block], xc, yc, theta, vx, vy, omega, roof, profile, table)
        if i >= 0:
            return (float(tt[k + i]), step)
    return None


def _block_touches(outline, tt, xc, yc, theta, vx, vy, omega, roof, profile, table) -> int:
    """The index in tt of the first sampled time at which a piece of the outline is within reach
    (-1: none)."""
    ang = theta + omega * tt
    c, s = np.cos(ang)[:, None], np.sin(ang)[:, None]
    py = yc + vy * tt[:, None] + s * outline[None, :, 0] + c * outline[None, :, 1]
    low = py.min(axis=1)
    if float(low.min()) > roof:
        return -1
    if profile is None:
        return int(np.argmax(low <= roof))
    px = xc + vx * tt[:, None] + c * outline[None, :, 0] - s * outline[None, :, 1]
    x0, width, heights = profile
    # the pieces (consecutive outline points) that dip below the roof at some sampled time
    lowy = np.minimum(py[:, :-1], py[:, 1:])
    cand = lowy <= roof
    rows = np.nonzero(cand)[0]  # the sampled time of each candidate piece
    xa, xb = px[:, :-1][cand], px[:, 1:][cand]
    lo = np.floor((np.minimum(xa, xb) - x0) / width).astype(np.int64)
    hi = np.floor((np.maximum(xa, xb) - x0) / width).astype(np.int64)
    n = heights.size
    inside = (hi >= 0) & (lo <= n - 1)  # pieces beyond both ends of the target touch nothing
    lo, hi = np.clip(lo[inside], 0, n - 1), np.clip(hi[inside], 0, n - 1)
    if lo.size == 0:
        return -1
    hit = lowy[cand][inside] <= table(lo, hi)
    return int(rows[inside][hit].min()) if np.any(hit) else -1
