"""Interval estimates for few runs grouped by demonstration set (STYLE.md, rliable's advice).

A "run" is one flight; runs are grouped by the demonstration set whose policy flew
them, and the set is where the variance lives, so intervals are drawn over sets:

    completion   runs completed / runs, with a Wilson score interval
                 (``scipy.stats.binomtest(...).proportion_ci``)
    d-bar        the mean over sets of each set's mean d-bar over its completed runs,
                 with a percentile bootstrap interval over sets (``scipy.stats.bootstrap``)
    IQM          the interquartile mean over all completed runs (robust to one wild run)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple:
    """(low, high) of the Wilson score interval of a proportion; (nan, nan) with no trials."""
    if trials <= 0:
        return (math.nan, math.nan)
    ci = stats.binomtest(successes, trials).proportion_ci(confidence, method="wilson")
    return (float(ci.low), float(ci.high))


def bootstrap_mean_interval(
    values: Sequence[float], *, seed: int, confidence: float = CONFIDENCE, n_resamples: int = 9999
) -> tuple:
    """(low, high) percentile-bootstrap interval of the mean of ``values`` (NaNs dropped).
    One value gives (v, v); none gives (nan, nan)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return (math.nan, math.nan)
    if v.size == 1 or np.all(v == v[0]):
        return (float(v[0]), float(v[0]))
    res = stats.bootstrap(
        (v,),
        np.mean,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def iqm(values: Sequence[float]) -> float:
    """Interquartile mean (the mean of the middle 50 %); NaN when empty."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan
    return float(stats.trim_mean(v, 0.25))
