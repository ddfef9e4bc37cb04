"""Survey statistics against hand computations from the per-point rows (SPEC "Survey statistics")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from colmap_holdout.accuracy.survey import survey_statistics

#: Five checkpoints, E N U residuals in metres, chosen so every figure is easy to do by hand.
ROWS = [(0.1, -0.2, 0.3), (-0.1, 0.2, -0.1), (0.2, 0.0, 0.2), (0.0, 0.1, 0.0), (-0.2, -0.1, 0.1)]


def hand_rmse(values: list[float]) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values))


def test_every_figure_equals_the_hand_computation() -> None:
    e, n, u = (list(column) for column in zip(*ROWS, strict=True))
    stats = survey_statistics(ROWS, checkpoint_accuracy=(0.02, 0.03))
    assert stats.n == 5
    assert stats.mean_e == pytest.approx(0.0) and stats.mean_n == pytest.approx(0.0)
    assert stats.mean_u == pytest.approx(0.1)
    assert stats.std_u == pytest.approx(math.sqrt(sum((x - 0.1) ** 2 for x in u) / 4))
    assert stats.rmse_e == pytest.approx(hand_rmse(e)) == pytest.approx(math.sqrt(0.1 / 5))
    assert stats.rmse_n == pytest.approx(math.sqrt(0.1 / 5))
    rmse_h = math.sqrt(hand_rmse(e) ** 2 + hand_rmse(n) ** 2)
    rmse_v = hand_rmse(u)
    assert stats.rmse_h == pytest.approx(rmse_h) and stats.rmse_v == pytest.approx(rmse_v)
    assert stats.rmse_3d == pytest.approx(math.sqrt(rmse_h ** 2 + rmse_v ** 2))
    assert stats.max_h == pytest.approx(math.hypot(0.1, 0.2)) and stats.max_v == pytest.approx(0.3)
    assert stats.nssda_h_method == "circular"
    assert stats.nssda_h95 == pytest.approx(1.7308 * rmse_h)
    assert stats.nssda_v95 == pytest.approx(1.96 * rmse_v)
    assert stats.ce90 == pytest.approx(1.5175 * rmse_h) and stats.le90 == pytest.approx(1.6449 * rmse_v)
    # n < 10: the empirical figures are the maxima
    assert stats.ce90_empirical == pytest.approx(math.hypot(0.1, 0.2)) and stats.le90_empirical == pytest.approx(0.3)
    assert stats.product_rmse_h == pytest.approx(math.sqrt(rmse_h ** 2 + 0.02 ** 2))
    assert stats.product_rmse_v == pytest.approx(math.sqrt(rmse_v ** 2 + 0.03 ** 2))


def test_an_elongated_error_uses_the_elliptical_approximation_and_says_so() -> None:
    rows = [(1.0, 0.1, 0.0), (-1.0, -0.1, 0.0), (1.0, -0.1, 0.0), (-1.0, 0.1, 0.0)]
    stats = survey_statistics(rows)
    assert stats.rmse_e == pytest.approx(1.0) and stats.rmse_n == pytest.approx(0.1)  # ratio 0.1 < 0.6
    assert stats.nssda_h_method == "elliptical approximation"
    assert stats.nssda_h95 == pytest.approx(2.4477 * 0.5 * (1.0 + 0.1))
    assert any("rigorous method" in w for w in stats.warnings)


def test_the_empirical_percentiles_with_ten_or_more_points() -> None:
    rng = np.random.default_rng(3)
    rows = rng.normal(0, [0.5, 0.5, 1.0], size=(40, 3))
    stats = survey_statistics(rows)
    assert stats.ce90_empirical == pytest.approx(np.percentile(np.hypot(rows[:, 0], rows[:, 1]), 90))
    assert stats.le90_empirical == pytest.approx(np.percentile(np.abs(rows[:, 2]), 90))
    assert not any("minimum" in w for w in stats.warnings)


@pytest.mark.parametrize(("n", "expected"), [(12, 2), (25, 1), (30, 0)])
def test_the_checkpoint_count_warnings(n: int, expected: int) -> None:
    rows = np.tile([[0.1, -0.1, 0.1], [-0.1, 0.1, -0.1]], (n // 2, 1))[:n]
    stats = survey_statistics(rows)
    assert sum("minimum" in w for w in stats.warnings) == expected


def test_a_systematic_offset_is_reported_with_its_direction() -> None:
    rng = np.random.default_rng(0)
    noise = rng.normal(0, 0.05, size=(30, 3))
    rows = noise - noise.mean(axis=0) + [0.0, -0.5, 0.0]  # no bias but the planted one
    stats = survey_statistics(rows)
    offsets = [w for w in stats.warnings if "systematic offset" in w]
    assert len(offsets) == 1 and "south" in offsets[0]


def test_no_points_gives_no_figures() -> None:
    stats = survey_statistics(np.empty((0, 3)))
    assert stats.n == 0 and stats.rmse_h is None and stats.nssda_h95 is None
    assert stats.warnings == ["checkpoints: no points"]
