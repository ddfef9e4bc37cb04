"""mAA, percentiles and pose errors."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from colmap_holdout.holdout.geometry import bounding_box_diagonal, direction_error_deg, rotation_error_deg
from colmap_holdout.holdout.metrics import accuracy_by_threshold, mean_average_accuracy, percentile


def test_maa_counts_failures_in_the_denominator() -> None:
    errors = [0.5, 2.0, 4.0, None, math.nan]
    assert accuracy_by_threshold(errors, (1, 3, 5)) == {1.0: 0.2, 3.0: 0.4, 5.0: 0.6}
    assert mean_average_accuracy(errors, (1, 3, 5)) == pytest.approx(0.4)


def test_threshold_is_strict() -> None:
    assert accuracy_by_threshold([1.0], (1.0,)) == {1.0: 0.0}


def test_all_failed_is_zero_not_perfect() -> None:
    assert mean_average_accuracy([None, None], (1, 3, 5)) == 0.0
    with pytest.raises(ValueError):
        mean_average_accuracy([], (1, 3, 5))


def test_percentile_ignores_missing() -> None:
    assert percentile([1.0, None, 3.0], 50) == 2.0
    assert percentile([None], 50) is None


@pytest.mark.parametrize("angle", [1e-5, 0.01, 4.0, 90.0, 179.0])
def test_rotation_error_recovers_known_angle(angle: float) -> None:
    base = Rotation.from_euler("xyz", [10, 20, 30], degrees=True).as_matrix()
    delta = Rotation.from_rotvec(np.radians(angle) * np.array([1.0, 2.0, 2.0]) / 3.0).as_matrix()
    assert rotation_error_deg(base, delta @ base) == pytest.approx(angle, rel=1e-9, abs=1e-12)


def test_direction_error_is_scale_free() -> None:
    t = np.array([1.0, 2.0, 3.0])
    assert direction_error_deg(t, 1.06 * t) == pytest.approx(0.0, abs=1e-12)
    assert direction_error_deg(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])) == pytest.approx(90.0)
    assert math.isnan(direction_error_deg(np.zeros(3), t))


def test_extent_is_box_diagonal() -> None:
    assert bounding_box_diagonal(np.array([[0, 0, 0], [3, 4, 0], [1, 1, 0]], dtype=float)) == 5.0
    assert bounding_box_diagonal(np.zeros((1, 3))) == 0.0
