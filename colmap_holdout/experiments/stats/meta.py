"""Pooling per-capture correlations: naive (all rows as one sample) and random-effects.

The random-effects pool is DerSimonian-Laird on Fisher-z (variance 1 / (n - 3)) from
statsmodels' ``combine_effects(method_re="dl")``, with I^2 and the
Hartung-Knapp-Sidik-Jonkman interval (t with k - 1 degrees of freedom on the
WLS-scaled variance). statsmodels does not truncate the DL between-capture variance
at zero; the textbook estimator does, and with tau^2 = 0 the random-effects pool is the
fixed-effect one, so that case reads the fixed-effect columns of the same result.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.stats.correlation import Interval, fisher_variance, fisher_z
from colmap_holdout.meta import install_hint


@dataclass(frozen=True)
class RandomEffectsPool:
    """A DL random-effects pool of correlations, back-transformed to r."""

    k: int
    re_r: float
    re_ci: Interval
    hksj_ci: Interval
    i2: float
    tau2: float
    q: float


def require_statsmodels(what: str) -> None:
    """Bad input (with the extra to install) when statsmodels is absent."""
    try:
        import statsmodels  # noqa: F401
    except ImportError:
        raise BadInputError(f"{what} needs statsmodels (the 'stats' extra): {install_hint('stats')}") from None


def back(interval: Sequence[float]) -> Interval:
    """A Fisher-z interval as an interval on r."""
    return float(np.tanh(interval[0])), float(np.tanh(interval[1]))


def dersimonian_laird(rs: Sequence[float], ns: Sequence[int], confidence: float = 0.95) -> RandomEffectsPool:
    """Pool correlations ``rs`` from samples of sizes ``ns`` (each n >= 4, |r| < 1, k >= 2)."""
    require_statsmodels("the random-effects pool")
    from statsmodels.stats.meta_analysis import combine_effects

    if len(rs) != len(ns) or len(rs) < 2:
        raise ValueError("a random-effects pool needs at least two captures")
    z = np.array([fisher_z(r) for r in rs])
    variance = np.array([fisher_variance(n) for n in ns])
    alpha = 1.0 - confidence
    with np.errstate(invalid="ignore"):  # a negative raw tau^2 makes statsmodels' RE-HKSJ variance NaN
        result = combine_effects(z, variance, method_re="dl", alpha=alpha)
        fe_ci, re_ci, _, _ = result.conf_int(alpha=alpha, use_t=False)
        _, _, fe_hksj, re_hksj = result.conf_int(alpha=alpha, use_t=True)
    truncated = result.tau2 <= 0
    mean = result.mean_effect_fe if truncated else result.mean_effect_re
    q = float(result.q)
    i2 = max(0.0, (q - (len(rs) - 1)) / q) if q > 0 else 0.0
    return RandomEffectsPool(
        k=len(rs), re_r=float(np.tanh(mean)), re_ci=back(fe_ci if truncated else re_ci),
        hksj_ci=back(fe_hksj if truncated else re_hksj), i2=i2, tau2=max(0.0, float(result.tau2)), q=q,
    )
