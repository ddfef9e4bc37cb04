"""What a sweep's ``error_m`` is measured against: a ground-truth model, or the camera GNSS and its grade.

Only a reference model (``--reference``) is ground truth, so only then is the error called
"true". Against the camera GNSS the error includes the GNSS error itself: consumer-grade
GNSS (a per-axis sigma of 0.5 m or more, as ``align`` chose it) is good to metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from colmap_holdout.accuracy.control.frame import CONSUMER_SIGMA_M

REFERENCE = "the reference model (ground truth)"
CAMERA_GNSS = "the camera GNSS"


def gnss_grade(sigmas: Sequence[float]) -> str:
    """``consumer-grade`` or ``RTK-grade`` by the largest sigma of the rows, or ``""`` when none is known."""
    if not sigmas:
        return ""
    return "consumer-grade" if max(sigmas) >= CONSUMER_SIGMA_M else "RTK-grade"


def error_against(rows: Sequence[dict[str, Any]]) -> str | None:
    """What the rows' ``error_m`` is measured against, in words (None when no row has an error)."""
    measured = [row for row in rows if row.get("error_m") is not None]
    if not measured:
        return None
    if all(row.get("error_source") == "reference" for row in measured):
        return REFERENCE
    grade = gnss_grade([float(row["gnss_sigma_m"]) for row in measured if row.get("gnss_sigma_m") is not None])
    return f"{CAMERA_GNSS} ({grade})" if grade else CAMERA_GNSS


def error_label(against: str | None) -> str:
    """How the sweep's summary line names its error: "true error against ..." only for ground truth."""
    if against is None:
        return "error"
    return f"true error against {against}" if against == REFERENCE else f"error against {against}"
