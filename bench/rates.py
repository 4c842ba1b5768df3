"""Rates of a blind-validation benchmark: Wilson intervals and the threshold frozen from null runs.

Shared by :mod:`bench.diagnosis_bench` (the tiny damper) and
:mod:`bench.monotube_validation` (the paper's monotube).
"""

from __future__ import annotations

import math

import numpy as np


def wilson(successes: int, trials: int) -> tuple[float, float]:
    """The Wilson score 95 % interval of ``successes`` out of ``trials`` (nan, nan for none)."""
    from scipy.stats import binomtest

    if trials == 0:
        return (math.nan, math.nan)
    interval = binomtest(successes, trials).proportion_ci(method="wilson")
    return (float(interval.low), float(interval.high))


def rate(successes: int, trials: int) -> str:
    """``k/n [low, high]`` with the Wilson 95 % interval, or ``–`` for no trials."""
    if trials == 0:
        return "–"
    low, high = wilson(successes, trials)
    return f"{successes}/{trials} [{low:.2f}, {high:.2f}]"


def null_threshold(best_gains) -> float:
    """τ frozen from null runs: 95 % of them stay at or below it.

    ``best_gains`` holds, per null run, the held-out ΔL of the candidate that
    would have been credited with no threshold at all (−inf when none could be).
    The smallest gain that 95 % of the runs do not exceed (the inverse of their
    empirical distribution, no interpolation), and no lower than 0: a held-out
    improvement of nothing never credits an effect.
    """
    gains = list(best_gains)
    if not gains:
        return 0.0
    return max(0.0, float(np.quantile(gains, 0.95, method="inverted_cdf")))
