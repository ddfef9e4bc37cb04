"""Focal drift: the model's focal length against the database camera's focal prior (SPEC "3D points").

COLMAP sets ``prior_focal_length`` on a database camera when feature extraction took the
focal length from the image's EXIF focal length and its camera sensor table; the stored
parameters then hold that prior. The bands are Pix4D's: below 5% green, 5-20% amber,
above 20% red.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.accuracy.points.depth import PRIOR_DIFFERENCE, focal_values
from colmap_holdout.db.cameras import CameraPrior

GREEN = "green"
AMBER = "amber"
RED = "red"
#: Upper bounds of |drift| for the green and amber bands (Pix4D's quality report).
BAND_LIMITS = ((0.05, GREEN), (0.20, AMBER))
PRIOR_SOURCE = "the database camera's prior_focal_length, from the EXIF focal length and COLMAP's sensor table"


def drift_band(drift: float) -> str:
    """Pix4D's band of a relative focal change."""
    for limit, band in BAND_LIMITS:
        if abs(drift) < limit:
            return band
    return RED


@dataclass(frozen=True)
class FocalDrift:
    """Per camera with a prior: the model's focal length, the prior, their drift and its band."""

    cameras: tuple[dict[str, Any], ...]
    source: str | None
    reason: str | None

    def prior_factors(self) -> dict[int, float]:
        """``prior / focal`` of the cameras whose focal length differs from the prior by more than 1%."""
        return {row["camera_id"]: row["focal_prior_px"] / row["focal_px"] for row in self.cameras
                if abs(row["focal_drift"]) > PRIOR_DIFFERENCE}

    def summary(self) -> dict[str, Any]:
        """The worst camera's drift (by size) as the headline, and every camera's row."""
        worst = max(self.cameras, key=lambda row: abs(row["focal_drift"])) if self.cameras else None
        return {"focal_px": worst["focal_px"] if worst else None,
                "focal_prior_px": worst["focal_prior_px"] if worst else None,
                "focal_drift": worst["focal_drift"] if worst else None,
                "focal_drift_band": worst["band"] if worst else None,
                "focal_prior_source": self.source, "focal_prior_reason": self.reason,
                "focal_cameras": list(self.cameras)}


def focal_drift(reconstruction: pycolmap.Reconstruction, priors: Mapping[int, CameraPrior] | None) -> FocalDrift:
    """``focal / focal_prior - 1`` for each model camera whose database camera has a focal prior.

    ``priors`` is None without a database; a camera's focal length is the mean of its
    focal parameters (fx, fy or f).
    """
    if priors is None:
        return FocalDrift((), None, "no database: no focal prior")
    rows = []
    for camera_id in sorted(reconstruction.cameras):
        prior = priors.get(camera_id)
        camera = reconstruction.camera(camera_id)
        if prior is None or not prior.prior_focal_length or prior.model_id != int(camera.model.value):
            continue
        focal = float(np.mean(focal_values(camera)))
        focal_prior = float(np.mean(focal_values(camera, prior.params)))
        if not focal_prior > 0:
            continue
        drift = focal / focal_prior - 1
        rows.append({"camera_id": camera_id, "focal_px": focal, "focal_prior_px": focal_prior,
                     "focal_drift": drift, "band": drift_band(drift)})
    if not rows:
        return FocalDrift((), None, "no database camera of the model has prior_focal_length set")
    return FocalDrift(tuple(rows), PRIOR_SOURCE, None)
