"""AUROC with its bootstrap interval, and pairwise ranking accuracy."""

from __future__ import annotations

import numpy as np
import pytest

from colmap_holdout.experiments.stats.discrimination import auroc, auroc_batched, auroc_with_ci, ranking_accuracy

LABELS = np.array([False, False, False, True, True, False, True])


def test_perfect_reversed_and_tied_signals() -> None:
    perfect = np.where(LABELS, 10.0, 1.0) + np.arange(7) * 0.01
    assert auroc_with_ci(perfect, LABELS).auroc == 1.0
    assert auroc_with_ci(-perfect, LABELS).auroc == 0.0
    tied = auroc_with_ci(np.ones(7), LABELS)
    assert tied.auroc == 0.5 and tied.auroc_ci == (0.5, 0.5)


def test_known_mann_whitney_value() -> None:
    # positives {2, 4}, negatives {1, 3, 3}: wins 1 + 3, one tie (3 vs 3? no: 4 > 3, 2 < 3) ...
    scores = np.array([2.0, 4.0, 1.0, 3.0, 3.0])
    labels = np.array([True, True, False, False, False])
    # pairs (p, n): (2,1) win, (2,3) loss x2, (4,1) win, (4,3) win x2 -> 4 / 6
    assert auroc_with_ci(scores, labels).auroc == pytest.approx(4 / 6)
    with_tie = auroc_with_ci(np.array([3.0, 4.0, 1.0, 3.0, 3.0]), labels)
    assert with_tie.auroc == pytest.approx((1 + 0.5 + 0.5 + 3) / 6)


def test_bootstrap_interval_is_seeded_and_covers_the_estimate() -> None:
    rng = np.random.default_rng(3)
    labels = rng.random(30) < 0.3
    scores = labels * 0.8 + rng.normal(size=30)
    first = auroc_with_ci(scores, labels, seed=7, n_resamples=500)
    again = auroc_with_ci(scores, labels, seed=7, n_resamples=500)
    other = auroc_with_ci(scores, labels, seed=8, n_resamples=500)
    assert first == again and first.auroc_ci != other.auroc_ci
    assert first.auroc_ci is not None and first.auroc is not None
    assert 0.0 <= first.auroc_ci[0] <= first.auroc <= first.auroc_ci[1] <= 1.0


def test_one_class_gives_null_with_reason() -> None:
    result = auroc_with_ci(np.arange(4.0), np.zeros(4, dtype=bool))
    assert result.auroc is None and "no catastrophic model" in (result.reason or "")
    single = auroc_with_ci(np.arange(4.0), np.array([False, False, False, True]))
    assert single.auroc == 1.0 and single.auroc_ci is None and "bootstrap" in (single.reason or "")


def test_ranking_accuracy() -> None:
    errors = np.array([1.0, 2.0, 3.0, 4.0])
    assert ranking_accuracy([(errors * 2, errors)]).accuracy == 1.0
    assert ranking_accuracy([(-errors, errors)]).accuracy == 0.0
    constant = ranking_accuracy([(np.ones(4), errors)])
    assert constant.accuracy == 0.5 and constant.n_pairs == 6
    # one swapped pair of six; tied errors are not counted; pairs never cross captures
    swapped = ranking_accuracy([(np.array([1.0, 3.0, 2.0, 4.0]), errors), (np.array([5.0, 1.0]), np.array([2.0, 2.0]))])
    assert swapped.accuracy == pytest.approx(5 / 6) and swapped.n_pairs == 6
    assert ranking_accuracy([(np.ones(1), np.ones(1))]).accuracy is None


def test_rank_form_used_by_the_bootstrap_equals_mann_whitney() -> None:
    rng = np.random.default_rng(5)
    positive = np.round(rng.normal(1.0, 1.0, size=(4, 9)), 1)  # rounded: plenty of ties
    negative = np.round(rng.normal(0.0, 1.0, size=(4, 13)), 1)
    batched = auroc_batched(positive, negative)
    assert batched == pytest.approx([auroc(p, n) for p, n in zip(positive, negative, strict=True)], abs=1e-12)


def test_large_table_stays_fast() -> None:
    rng = np.random.default_rng(0)
    labels = rng.random(4000) < 0.5
    result = auroc_with_ci(labels + rng.normal(size=4000), labels, n_resamples=200)
    assert result.auroc_ci is not None and 0.7 < result.auroc < 0.8  # type: ignore[operator]
