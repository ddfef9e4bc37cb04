"""Pearson with Fisher-z CI and Spearman against textbook and published values, and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from colmap_holdout.experiments.stats.correlation import correlate, fisher_ci


def test_fisher_ci_textbook_value() -> None:
    # r = 0.5, n = 30: tanh(atanh(0.5) +- 1.96 / sqrt(27)) = [0.17, 0.73]
    interval = fisher_ci(0.5, 30)
    assert interval == pytest.approx((0.17, 0.73), abs=0.005)
    assert interval == pytest.approx((0.1704, 0.7290), abs=1e-4)


@pytest.mark.parametrize(("r", "n", "expected"), [
    (-0.08, 35, (-0.40, 0.26)),   # the paper's naive coarse-mAA pool
    (-0.57, 8, (-0.91, 0.23)),    # the paper's Bellus capture
])
def test_fisher_ci_published_values(r: float, n: int, expected: tuple[float, float]) -> None:
    interval = fisher_ci(r, n)
    assert interval is not None
    assert interval == pytest.approx(expected, abs=0.006)


def test_fisher_ci_matches_scipy_on_data() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=25)
    y = 0.6 * x + rng.normal(size=25)
    result = correlate(x, y)
    scipy_ci = stats.pearsonr(x, y).confidence_interval(0.95)
    assert result.pearson_r == pytest.approx(stats.pearsonr(x, y).statistic)
    assert result.pearson_ci == pytest.approx((scipy_ci.low, scipy_ci.high), rel=1e-9)


def test_spearman_matches_scipy_with_ties() -> None:
    x = np.array([1.0, 2.0, 2.0, 3.0, 5.0, 5.0, 8.0, 9.0])
    y = np.array([0.3, 0.1, 0.4, 0.4, 0.9, 0.6, 1.2, 1.0])
    assert correlate(x, y).spearman_rho == pytest.approx(stats.spearmanr(x, y).statistic, rel=1e-12)


def test_saturated_signal_is_null_with_reason() -> None:
    result = correlate(np.ones(10), np.linspace(0.3, 20.0, 10), "confidence", "error_m")
    assert result.pearson_r is None and result.pearson_ci is None and result.spearman_rho is None
    assert result.n == 10 and "confidence is constant (all 1)" in (result.reason or "")


def test_small_n_gives_r_without_ci() -> None:
    result = correlate(np.array([1.0, 2.0, 4.0]), np.array([1.0, 3.0, 2.0]))
    assert result.pearson_r == pytest.approx(stats.pearsonr([1, 2, 4], [1, 3, 2]).statistic)
    assert result.pearson_ci is None and "n >= 4" in (result.reason or "")
    too_few = correlate(np.array([1.0, 2.0]), np.array([2.0, 1.0]))
    assert too_few.pearson_r is None and "fewer than 3" in (too_few.reason or "")


def test_missing_values_are_dropped_and_counted() -> None:
    x = np.array([1.0, 2.0, np.nan, 4.0, 5.0, 6.0])
    y = np.array([1.1, 1.9, 3.0, np.nan, 5.2, 5.8])
    result = correlate(x, y)
    assert result.n == 4 and result.n_dropped == 2
    assert result.pearson_r == pytest.approx(stats.pearsonr([1, 2, 5, 6], [1.1, 1.9, 5.2, 5.8]).statistic)


def test_perfect_correlation_has_no_fisher_ci() -> None:
    result = correlate(np.arange(6.0), 2 * np.arange(6.0))
    assert result.pearson_r == pytest.approx(1.0) and result.pearson_ci is None
    assert "|r| = 1" in (result.reason or "")
