"""Per-capture correlation: Pearson r with its Fisher-z 95% interval, and Spearman's rho.

Degenerate input gives ``None`` with a reason, never a number that is not there: a
constant column (a saturated confidence pinned at 1.0, the paper's key case) has no
correlation, and fewer than four points leave the Fisher-z interval undefined.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Fewest points with a Pearson r that is not forced to +-1.
MIN_N_R = 3
#: Fewest points with a Fisher-z interval (its standard error is 1 / sqrt(n - 3)).
MIN_N_CI = 4

#: |r| this close to 1 is 1 (floating-point rounding of an exact linear relation).
ROUNDING = 1e-12

Interval = tuple[float, float]


@dataclass(frozen=True)
class Correlation:
    """Pearson and Spearman on the complete (x, y) pairs of one sample."""

    n: int
    n_dropped: int
    pearson_r: float | None
    pearson_ci: Interval | None
    spearman_rho: float | None
    reason: str | None


def fisher_z(r: float) -> float:
    """Fisher's variance-stabilising transform atanh(r)."""
    return float(np.arctanh(r))


def fisher_variance(n: int) -> float:
    """The sampling variance of atanh(r) for n pairs: 1 / (n - 3)."""
    return 1.0 / (n - 3)


def fisher_ci(r: float, n: int, confidence: float = 0.95) -> Interval | None:
    """The Fisher-z interval tanh(atanh(r) +- z_crit / sqrt(n - 3)); None when undefined."""
    from scipy import stats  # imported here: scipy.stats costs 0.4 s to import

    if n < MIN_N_CI or not abs(r) < 1.0:
        return None
    crit = float(stats.norm.ppf(0.5 + confidence / 2))
    half = crit * math.sqrt(fisher_variance(n))
    z = fisher_z(r)
    return float(np.tanh(z - half)), float(np.tanh(z + half))


def complete_pairs(x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pairs where both values are present (finite)."""
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def constant_reason(values: NDArray[np.float64], label: str) -> str | None:
    """Why a column has no correlation with anything, if it is constant."""
    if values.size and np.ptp(values) == 0:
        return f"{label} is constant (all {values[0]:g}): correlation undefined"
    return None


def correlate(x: NDArray[np.float64], y: NDArray[np.float64], x_label: str = "x",
              y_label: str = "y") -> Correlation:
    """Pearson r, its Fisher-z 95% CI, and Spearman's rho, with the reason for any None."""
    from scipy import stats

    xs, ys = complete_pairs(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    n, dropped = int(xs.size), int(np.asarray(x).size - xs.size)
    if n < MIN_N_R:
        return Correlation(n, dropped, None, None, None, f"n = {n} complete pairs: fewer than {MIN_N_R}")
    reason = constant_reason(xs, x_label) or constant_reason(ys, y_label)
    if reason is not None:
        return Correlation(n, dropped, None, None, None, reason)
    r = float(np.clip(stats.pearsonr(xs, ys).statistic, -1.0, 1.0))
    if abs(r) > 1.0 - ROUNDING:
        r = math.copysign(1.0, r)
    rho = float(stats.spearmanr(xs, ys).statistic)
    ci = fisher_ci(r, n)
    if ci is None:
        reason = (f"n = {n}: the Fisher-z CI needs n >= {MIN_N_CI}" if n < MIN_N_CI
                  else "|r| = 1: the Fisher-z CI is undefined")
    return Correlation(n, dropped, r, ci, rho, reason)
