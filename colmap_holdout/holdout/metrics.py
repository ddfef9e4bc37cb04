"""mAA and robust summaries (SPEC v1 steps 4 and 5)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

DEFAULT_THRESHOLDS: tuple[float, ...] = (1.0, 3.0, 5.0)
FINE_THRESHOLDS: tuple[float, ...] = (0.03, 0.1, 0.3)


def accuracy_by_threshold(errors: Sequence[float | None], thresholds: Sequence[float]) -> dict[float, float]:
    """Fraction of views with ``error < threshold``, per threshold.

    A missing (None) or non-finite error is a failure at every threshold and stays in
    the denominator: views are never dropped.
    """
    if not errors:
        raise ValueError("accuracy over zero views is undefined")
    finite = np.array([e if e is not None and math.isfinite(e) else np.inf for e in errors])
    return {float(t): float(np.count_nonzero(finite < t)) / len(errors) for t in thresholds}


def mean_average_accuracy(errors: Sequence[float | None], thresholds: Sequence[float]) -> float:
    """The mean over thresholds of :func:`accuracy_by_threshold`."""
    by_threshold = accuracy_by_threshold(errors, thresholds)
    return float(np.mean(list(by_threshold.values())))


def percentiles(values: Sequence[float | None], qs: Sequence[float]) -> list[float | None]:
    """The ``qs``-th percentiles of the finite values (one sort), or None each if there are none."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if not finite:
        return [None] * len(qs)
    return [float(p) for p in np.percentile(finite, qs)]


def percentile(values: Sequence[float | None], q: float) -> float | None:
    """The q-th percentile of the finite values, or None if there are none."""
    return percentiles(values, (q,))[0]


def threshold_key(threshold: float) -> str:
    """A stable JSON key for a threshold: ``1.0 -> "1"``, ``0.03 -> "0.03"``."""
    return f"{threshold:g}"
