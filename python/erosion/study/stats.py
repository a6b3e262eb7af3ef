"""The statistics of an ensemble of runs: the mean with its 95 % interval, a probability
with its Wilson interval, and the bootstrap of quantities derived from a whole curve.

* a mean: mean +- t(0.975, n - 1) s / sqrt(n), Student's t interval of n runs with
  sample standard deviation s (scipy.stats.t); with one run the interval is not defined
  (nan);
* a probability k of n (a mechanism, a sense of rotation, a chip shed or not): the Wilson
  score interval (scipy.stats.binomtest), which stays inside [0, 1] and behaves at k = 0
  and k = n, where the normal interval does not;
* the difference of two ensembles' means (a refinement: the same case at two spacings):
  Welch's t interval (``difference_ci``);
* a quantity of the whole curve (the angle of the maximum, E(90) / E(max)): each angle's
  runs resampled with replacement, the quantity computed from the resampled means, and the
  2.5 and 97.5 percentiles of it (``bootstrap_curve``).
"""

from __future__ import annotations

import math

import numpy as np

LEVEL = 0.95  #: the confidence level of every interval


def mean_ci(values, level: float = LEVEL) -> dict:
    """n, mean, sample standard deviation and the t interval of the mean of the finite values."""
    from scipy import stats

    v = np.asarray([float(x) for x in values], dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "sd": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    mean = float(v.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "sd": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    sd = float(v.std(ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "sd": sd, "ci_low": mean - half, "ci_high": mean + half}


def difference_ci(a, b, level: float = LEVEL) -> dict:
    """The difference of two means, mean(a) - mean(b), with Welch's t interval (unequal
    variances; Welch-Satterthwaite degrees of freedom): ``agree`` is True where the interval
    holds 0 (the two ensembles' means agree at the level), False where it does not, None
    where it is not defined (fewer than two finite values on a side)."""
    from scipy import stats

    x = np.asarray([float(v) for v in a], dtype=float)
    y = np.asarray([float(v) for v in b], dtype=float)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if x.size == 0 or y.size == 0:
        return {"diff": math.nan, "ci_low": math.nan, "ci_high": math.nan, "dof": math.nan, "agree": None}
    diff = float(x.mean() - y.mean())
    if x.size < 2 or y.size < 2:
        return {"diff": diff, "ci_low": math.nan, "ci_high": math.nan, "dof": math.nan, "agree": None}
    vx, vy = float(x.var(ddof=1)) / x.size, float(y.var(ddof=1)) / y.size
    se = math.sqrt(vx + vy)
    if se == 0.0:
        return {"diff": diff, "ci_low": diff, "ci_high": diff, "dof": math.inf, "agree": diff == 0.0}
    dof = (vx + vy) ** 2 / ((vx ** 2 / (x.size - 1) if vx else 0.0) + (vy ** 2 / (y.size - 1) if vy else 0.0))
    half = float(stats.t.ppf(0.5 + level / 2, dof)) * se
    return {"diff": diff, "ci_low": diff - half, "ci_high": diff + half, "dof": dof,
            "agree": bool(diff - half <= 0.0 <= diff + half)}


def wilson(k: int, n: int, level: float = LEVEL) -> dict:
    """The probability k / n with its Wilson score interval (nan for n = 0)."""
    if n == 0:
        return {"k": 0, "n": 0, "p": math.nan, "ci_low": math.nan, "ci_high": math.nan}
    from scipy import stats

    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=level, method="wilson")
    return {"k": int(k), "n": int(n), "p": k / n, "ci_low": float(ci.low), "ci_high": float(ci.high)}


def bootstrap_curve(angles, samples, statistic, n_resamples: int = 2000, seed: int = 0,
                    level: float = LEVEL) -> dict:
    """The percentile bootstrap of ``statistic(angles, means)`` over a curve.

    samples: one array of run values per angle. Each resample draws every angle's runs with
    replacement and passes the resampled means to ``statistic``; the estimate is the
    statistic of the sample means. Non-finite statistics of a resample are left out
    (``n_valid`` counts the rest)."""
    angles = np.asarray(angles, dtype=float)
    samples = [np.asarray(s, dtype=float)[np.isfinite(np.asarray(s, dtype=float))] for s in samples]
    if any(s.size == 0 for s in samples):
        return {"value": math.nan, "ci_low": math.nan, "ci_high": math.nan, "n_valid": 0}
    rng = np.random.default_rng(seed)
    means = np.empty((n_resamples, len(samples)))
    for j, s in enumerate(samples):
        idx = rng.integers(0, s.size, size=(n_resamples, s.size))
        means[:, j] = s[idx].mean(axis=1)
    vals = np.array([statistic(angles, m) for m in means], dtype=float)
    vals = vals[np.isfinite(vals)]
    value = float(statistic(angles, np.array([s.mean() for s in samples])))
    if vals.size == 0:
        return {"value": value, "ci_low": math.nan, "ci_high": math.nan, "n_valid": 0}
    lo, hi = np.percentile(vals, [50 * (1 - level), 50 * (1 + level)])
    return {"value": value, "ci_low": float(lo), "ci_high": float(hi), "n_valid": int(vals.size)}


def angle_of_maximum(angles, means) -> float:
    """The angle whose mean is largest (the first of equal ones)."""
    return float(angles[int(np.argmax(means))])


def ratio_to_maximum(at: float):
    """statistic: the mean at angle ``at`` over the largest mean (nan if ``at`` is not an angle)."""

    def stat(angles, means):
        hit = np.flatnonzero(np.isclose(angles, at))
        top = float(np.max(means))
        return float(means[hit[0]]) / top if hit.size and top > 0 else math.nan

    return stat
