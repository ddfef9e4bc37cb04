"""Does a signal separate catastrophic models from acceptable ones, and does it rank them?

Signals are oriented before scoring: for an error-like signal (rotation residual,
reprojection error) a higher value should mean a worse model; for a quality-like one
(confidence, registered images) a lower value should. AUROC is then the probability that
a catastrophic model scores worse than an acceptable one, ties counting one half (the
Mann-Whitney U statistic over n1 * n2): 1.0 separates perfectly, 0.5 is blind (a
constant signal gives exactly 0.5), below 0.5 is inverted. Its 95% interval is a seeded
percentile bootstrap that resamples the two groups separately (scipy.stats.bootstrap).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.experiments.stats.correlation import Interval

N_BOOTSTRAP = 2000
#: Fewest models in each group for a bootstrap interval.
MIN_PER_GROUP_CI = 2


@dataclass(frozen=True)
class Discrimination:
    """AUROC of an oriented signal for catastrophic (positive) against acceptable models."""

    n_catastrophic: int
    n_acceptable: int
    auroc: float | None
    auroc_ci: Interval | None
    reason: str | None


def auroc(positive: NDArray[np.float64], negative: NDArray[np.float64]) -> float:
    """P(positive > negative) + P(tie) / 2: the Mann-Whitney U of the positives over n1 * n2."""
    from scipy import stats  # imported here: scipy.stats costs 0.4 s to import

    u = stats.mannwhitneyu(positive, negative, alternative="two-sided").statistic
    return float(u) / (positive.size * negative.size)


def auroc_batched(positive: NDArray[np.float64], negative: NDArray[np.float64], axis: int = -1) -> NDArray[np.float64]:
    """AUROC along ``axis`` for stacks of resamples, from mid-ranks (ties count one half).

    The rank-sum form of U keeps each resample O(n log n), so large tables stay fast.
    """
    from scipy import stats

    p = np.moveaxis(positive, axis, -1)
    n = np.moveaxis(negative, axis, -1)
    n1, n0 = p.shape[-1], n.shape[-1]
    ranks = stats.rankdata(np.concatenate([p, n], axis=-1), axis=-1)
    return np.asarray((ranks[..., :n1].sum(axis=-1) - n1 * (n1 + 1) / 2) / (n1 * n0), dtype=np.float64)


def auroc_with_ci(scores: NDArray[np.float64], catastrophic: NDArray[np.bool_], seed: int = 0,
                  n_resamples: int = N_BOOTSTRAP, confidence: float = 0.95) -> Discrimination:
    """AUROC of oriented ``scores`` (higher = worse) with a seeded bootstrap interval."""
    from scipy import stats

    positive = scores[catastrophic]
    negative = scores[~catastrophic]
    n1, n0 = int(positive.size), int(negative.size)
    if n1 == 0 or n0 == 0:
        which = "catastrophic" if n1 == 0 else "acceptable"
        return Discrimination(n1, n0, None, None, f"no {which} model: AUROC undefined")
    value = auroc(positive, negative)
    if min(n1, n0) < MIN_PER_GROUP_CI:
        return Discrimination(n1, n0, value, None,
                              f"bootstrap CI needs >= {MIN_PER_GROUP_CI} catastrophic and acceptable models")
    result = stats.bootstrap((positive, negative), auroc_batched, vectorized=True, paired=False,
                             n_resamples=n_resamples, confidence_level=confidence, method="percentile",
                             rng=np.random.default_rng(seed), batch=max(1, 1_000_000 // (n1 + n0)))
    interval = result.confidence_interval
    return Discrimination(n1, n0, value, (float(interval.low), float(interval.high)), None)


@dataclass(frozen=True)
class Ranking:
    """Pairwise ranking accuracy: the share of model pairs a signal orders like the true error."""

    accuracy: float | None
    n_pairs: int


def ranking_accuracy(groups: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> Ranking:
    """Over every pair within a group (capture) whose true errors differ: does the oriented signal
    order it the same way? A tie in the signal counts one half."""
    agreed = 0.0
    pairs = 0
    for scores, errors in groups:
        upper = np.triu(np.ones((scores.size, scores.size), dtype=bool), k=1)
        d_error = np.sign(errors[:, None] - errors[None, :])[upper]
        d_score = np.sign(scores[:, None] - scores[None, :])[upper]
        counted = d_error != 0
        pairs += int(counted.sum())
        agreed += float((d_score[counted] == d_error[counted]).sum() + 0.5 * (d_score[counted] == 0).sum())
    return Ranking(agreed / pairs if pairs else None, pairs)
