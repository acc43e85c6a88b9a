"""Binomial intervals and the ROC area, shared by the package and the analysis layer."""

from __future__ import annotations

import numpy as np

Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson_interval(successes, n, z: float = Z95):
    """Wilson score interval of a binomial proportion; NaN where n == 0.

    Accepts scalars or arrays; returns (low, high) of the same shape.
    """
    k = np.asarray(successes, dtype=float)
    n = np.asarray(n, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        z2 = z * z
        denom = 1.0 + z2 / n
        centre = (p + z2 / (2.0 * n)) / denom
        half = z * np.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom
        # All or no successes: the bound at 1 or 0 is exact (the formula can land
        # an ulp inside it, below the rate itself).
        low = np.where(n > 0, np.where(k <= 0, 0.0, np.clip(centre - half, 0.0, 1.0)), np.nan)
        high = np.where(n > 0, np.where(k >= n, 1.0, np.clip(centre + half, 0.0, 1.0)), np.nan)
    if low.ndim == 0:
        return float(low), float(high)
    return low, high


def auc(score, positive) -> float:
    """Area under the ROC curve of `score` for the boolean `positive` (ties count
    half); NaN when either class is empty. 0.5: the score says nothing."""
    from scipy.stats import rankdata

    positive = np.asarray(positive, dtype=bool)
    n1, n0 = int(positive.sum()), int((~positive).sum())
    if n1 == 0 or n0 == 0:
        return float("nan")
    ranks = rankdata(np.asarray(score, dtype=float))
    return float((ranks[positive].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def auc_se(a: float, n1: int, n0: int) -> float:
    """Hanley and McNeil's (1982) standard error of an AUC `a` from n1 positives and
    n0 negatives; NaN without both."""
    if not (n1 > 0 and n0 > 0) or not np.isfinite(a):
        return float("nan")
    q1, q2 = a / (2 - a), 2 * a * a / (1 + a)
    var = (a * (1 - a) + (n1 - 1) * (q1 - a * a) + (n0 - 1) * (q2 - a * a)) / (n1 * n0)
    return float(np.sqrt(max(var, 0.0)))
