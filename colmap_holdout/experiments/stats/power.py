"""Power of a correlation test (Fisher-z normal approximation, statsmodels' solver).

atanh(r) is approximately normal with variance 1 / (n - 3), so testing r = 0 is a
one-sample z test with effect size atanh(r) on n - 3 "observations":
``NormalIndPower`` with ``ratio=0`` solves it. Textbook values (Cohen 1988, and the
paper): at n = 35 the smallest |r| detectable at 80% power (alpha 0.05, two-sided) is
about 0.46, and r = 0.3 needs about 85 pairs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from colmap_holdout.experiments.stats.correlation import MIN_N_CI
from colmap_holdout.experiments.stats.meta import require_statsmodels

ALPHA = 0.05
POWER = 0.80


def _solver() -> Any:
    require_statsmodels("the power analysis")
    from statsmodels.stats.power import NormalIndPower

    return NormalIndPower()


def min_detectable_r(n: int, alpha: float = ALPHA, power: float = POWER) -> float | None:
    """The smallest |r| a two-sided test on n pairs detects with this power (None when n < 4)."""
    if n < MIN_N_CI:
        return None
    effect = _solver().solve_power(effect_size=None, nobs1=n - 3, alpha=alpha, power=power,
                                   ratio=0, alternative="two-sided")
    return float(np.tanh(float(effect)))


def n_for_r(r: float, alpha: float = ALPHA, power: float = POWER) -> int:
    """The number of pairs a two-sided test needs to detect correlation r with this power."""
    nobs = _solver().solve_power(effect_size=float(np.arctanh(abs(r))), nobs1=None, alpha=alpha,
                                 power=power, ratio=0, alternative="two-sided")
    return int(math.ceil(float(nobs) + 3 - 1e-9))
