"""True quality that counts completeness (IMC style): every database image is in the denominator.

An image the model did not register, or whose error is unknown, fails every threshold.
``true_mAA`` is the camera-centre mAA against a reference model (reference units);
``gnss_mAA`` the same over GNSS residuals in metres (align's consensus CV residuals,
``cv_residual_m``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from colmap_holdout.holdout.metrics import mean_average_accuracy

#: Metres (SPEC: ``--truth-thresholds`` default).
DEFAULT_TRUTH_THRESHOLDS: tuple[float, ...] = (1.0, 2.0, 5.0, 10.0)
CV_RESIDUAL = "cv_residual_m"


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
