"""The arithmetic of a grid-convergence study (docs/convergence.md): the relative change,
the observed order, Richardson's extrapolation and the grid convergence index of the three
finest levels (Roache; Celik et al. 2008), gathered by :func:`analyse`."""

from __future__ import annotations

import math


#: an observed order below this is taken for none (equal steps: no convergence, no extrapolation)
MIN_ORDER = 0.05


def relative_change(f1: float, f2: float) -> float:
    """|f1 - f2| / |f1| (0 when both are 0, inf when only f1 is)."""
    if f1 == f2:
        return 0.0
    if f1 == 0.0:
        return math.inf
    return abs(f1 - f2) / abs(f1)


def observed_order(f, d, tol: float = 1e-12, max_iter: int = 200):
    """Observed order of convergence from three levels.

    f = (f1, f2, f3) finest first, d = (d1, d2, d3) their spacings (increasing).
    Returns p, or None where the three values do not converge monotonically
    (0 < eps21/eps32 < 1 fails, or two values are equal).
    """
    f1, f2, f3 = (float(v) for v in f)
    d1, d2, d3 = (float(v) for v in d)
    if not (0 < d1 < d2 < d3):
        raise ValueError(f"spacings must increase from the finest: {d}")
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 or e32 == 0.0:
        return None
    ratio = e21 / e32
    if ratio <= 0.0:
        return None  # oscillating
    r21, r32 = d2 / d1, d3 / d2
    target = math.log(1.0 / ratio)  # ln(eps32 / eps21) > 0
    if abs(r21 - r32) < 1e-12 * r21:
        p = target / math.log(r21)
        return p if p > MIN_ORDER else None  # p <= 0: diverging; ~0: equal steps, no convergence

    def g(p):  # ln of the model's eps32/eps21 for f = a + C d^p, minus the data's; increases with p
        return p * math.log(r21) + math.log(math.expm1(p * math.log(r32)) / math.expm1(p * math.log(r21))) - target

    lo, hi = MIN_ORDER, 1.0
    if g(lo) >= 0:
        return None  # the data's ratio is below what any positive order gives
    while g(hi) < 0:
        hi *= 2.0
        if hi > 1e3:
            return None
    for _ in range(max_iter):  # bisection
        mid = 0.5 * (lo + hi)
        if g(mid) < 0:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol * hi:
            break
    return 0.5 * (lo + hi)


def richardson(f1: float, f2: float, r21: float, p: float) -> float:
    """Richardson-extrapolated value from the two finest levels, ratio r21 = d2/d1, order p."""
    rp = r21 ** p
    return (rp * f1 - f2) / (rp - 1.0)


def gci(f1: float, f2: float, r21: float, p: float, safety: float) -> float:
    """Roache's grid convergence index of the finest level (a fraction of |f1|)."""
    return safety * relative_change(f1, f2) / (r21 ** p - 1.0)


def analyse(values, spacings, tolerance: float | None = None, formal_order: float = 1.0,
            max_order: float = 2.0) -> dict:
    """Convergence of one quantity: values and spacings coarsest first (>= 2 levels)."""
    v = [float(a) for a in values]
    d = [float(a) for a in spacings]
    if len(v) < 2 or len(v) != len(d):
        raise ValueError("analyse: at least two levels, one spacing per value")
    f1, f2, d1, d2 = v[-1], v[-2], d[-1], d[-2]
    r21 = d2 / d1
    change = relative_change(f1, f2)
    out = {"finest": f1, "change": change, "order": None, "extrapolated": None, "gci": None,
           "gci_safety": None, "tolerance": tolerance,
           "converged": None if tolerance is None else bool(change < tolerance)}
    p = observed_order((f1, f2, v[-3]), (d1, d2, d[-3])) if len(v) >= 3 else None
    if p is not None:
        out["order"] = p
        out["extrapolated"] = richardson(f1, f2, r21, p)
        out["gci"], out["gci_safety"] = gci(f1, f2, r21, min(p, max_order), 1.25), 1.25
    else:
        out["gci"], out["gci_safety"] = gci(f1, f2, r21, formal_order, 3.0), 3.0
    if len(v) >= 4:  # the order from every three consecutive levels (coarsest triple first)
        out["orders"] = [observed_order((v[k + 2], v[k + 1], v[k]), (d[k + 2], d[k + 1], d[k]))
                         for k in range(len(v) - 2)]
    return out
