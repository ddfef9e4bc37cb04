"""True quality that counts completeness (IMC style): every database image is in the denominator.

An image the model did not register, or whose error is unknown, fails every threshold.
``true_mAA`` is the camera-centre mAA against a reference model (reference units);
``gnss_mAA`` the same over GNSS residuals in metres (align's consensus CV residuals,
``cv_residual_m``).

A model whose true quality cannot be measured (its alignment to the truth failed, or it
registered too few images to align) is a failure, as a variant with no model is: 0.0 in
each of these columns the capture has, with ``truth_reason`` saying so
(:func:`failure_reason`). Only these completeness-counting columns: 0.0 is their worst
value, so the rule can only lower a row's truth, never raise it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from colmap_holdout.holdout.metrics import mean_average_accuracy

#: Metres (SPEC: ``--truth-thresholds`` default).
DEFAULT_TRUTH_THRESHOLDS: tuple[float, ...] = (1.0, 2.0, 5.0, 10.0)
CV_RESIDUAL = "cv_residual_m"
#: The completeness-counting truth columns (higher is better, 0.0 the worst).
COMPLETE_TRUTHS: tuple[str, ...] = ("true_mAA", "gnss_mAA")
#: ``truth_reason``'s mark of a truth that was not measured and counts as a failure.
COUNTED_FAILURE = "counted as a failure (0.0)"


def complete_mAA(errors: Mapping[str, float | None], database_names: Sequence[str],
                 thresholds: Sequence[float]) -> float | None:
    """mAA over every database image; a name with no error (unregistered) fails every threshold.

    None when the database has no images. Errors of names not in the database are ignored.
    """
    if not database_names:
        return None
    return mean_average_accuracy([errors.get(name) for name in database_names], thresholds)


def reference_errors(align_rows: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """The camera-centre errors against the reference, by image name, from align's image rows."""
    return {row["name"]: row.get("ref_centre_err") for row in align_rows}


def cv_residuals(align_rows: Sequence[Mapping[str, Any]]) -> dict[str, float | None] | None:
    """The consensus CV residuals by name, or None when align's rows do not carry ``cv_residual_m``."""
    if not align_rows or not any(CV_RESIDUAL in row for row in align_rows):
        return None
    return {row["name"]: row.get(CV_RESIDUAL) for row in align_rows}


def gnss_mAA(residuals: Mapping[str, float | None] | None, database_names: Sequence[str],
             thresholds: Sequence[float] = DEFAULT_TRUTH_THRESHOLDS) -> tuple[float | None, str | None]:
    """``gnss_mAA`` over metric thresholds, or None with the reason it cannot be taken."""
    if residuals is None:
        return None, "gnss_mAA: align gave no consensus CV residuals (cv_residual_m): no GNSS positions, or no fit"
    if not any(v is not None for v in residuals.values()):
        return None, "gnss_mAA: no image has a consensus CV residual"
    return complete_mAA(residuals, database_names, thresholds), None


def has_model(n_registered: float | None) -> bool:
    """True when a row's mapper registered a model (``n_registered`` of at least 1; None or NaN is not)."""
    return n_registered is not None and n_registered > 0


def failure_reason(column: str) -> str:
    """The ``truth_reason`` clause of a model whose ``column`` could not be measured and counts 0.0."""
    return (f"{column}: {COUNTED_FAILURE}: the model has no measured true quality, so every database image "
            "fails every threshold")


def is_counted_failure(truth_reason: str | None, column: str) -> bool:
    """True when ``truth_reason`` says that ``column`` was counted as a failure (see :func:`failure_reason`)."""
    return bool(truth_reason) and f"{column}: {COUNTED_FAILURE}" in str(truth_reason)
