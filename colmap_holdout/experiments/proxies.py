"""Competing internal proxies of one model (the paper's "Competing internal proxies").

The quality numbers photogrammetric practice reports instead of a hold-out: the mean
reprojection error, the bundle-adjustment covariance of the camera positions, the number
of registered images and the mean track length. Like the hold-out confidence they read
only the model itself, so the paper predicts they share its blind spot (a coherent
global distortion keeps them all good). Each is ``None`` with a reason when it cannot be
computed; a failure here never stops a sweep.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.holdout.score import camera_extent

#: Above this many registered images the pose covariance (a dense 6N x 6N Schur block) is not attempted.
MAX_COVARIANCE_IMAGES = 1500
#: Fewer registered images than this give no meaningful covariance (the gauge takes most of them).
MIN_COVARIANCE_IMAGES = 3


@dataclass(frozen=True)
class Proxies:
    """The competing internal proxies of one model (``None`` where not computable)."""

    reproj_error_px: float | None
    ba_cov_median_pos_std: float | None
    ba_cov_median_pos_std_rel: float | None
    ba_cov_n_images: int
    ba_cov_reason: str | None
    n_registered: int
    n_points3D: int
    mean_track_length: float | None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (sweep rows)."""
        return asdict(self)


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or None when it is not finite."""
    value = float(value)
    return value if math.isfinite(value) else None


def mean_reprojection_error(reconstruction: pycolmap.Reconstruction) -> float | None:
    """COLMAP's mean reprojection error over every 3D point's track (pixels); None without points."""
    if reconstruction.num_points3D() == 0:
        return None
    return finite_or_none(reconstruction.compute_mean_reprojection_error())


def mean_track_length(reconstruction: pycolmap.Reconstruction) -> float | None:
    """COLMAP's mean number of observations per 3D point; None without points."""
    if reconstruction.num_points3D() == 0:
        return None
    return finite_or_none(reconstruction.compute_mean_track_length())


def position_stds(reconstruction: pycolmap.Reconstruction) -> tuple[list[float], str | None]:
    """Per-image camera-position standard deviations from the BA covariance (model units), or a reason.

    The problem is COLMAP's default bundle adjustment over every registered image, with
    the gauge fixed by three points (so no camera is held constant), evaluated at the
    model as stored; nothing is solved or changed. Each camera's 6x6 tangent covariance
    of ``cam_from_world`` is turned into that of ``world_from_cam`` with pycolmap's
    ``get_covariance_for_inverse``; the position standard deviation is the square root of
    the trace of its translation block (the camera centre). Residuals are unit-weighted,
    as in COLMAP: the numbers assume 1 px measurement noise.
    """
    images = list(reconstruction.reg_image_ids())
    if len(images) < MIN_COVARIANCE_IMAGES:
        return [], f"only {len(images)} registered images: no pose covariance"
    if len(images) > MAX_COVARIANCE_IMAGES:
        return [], f"{len(images)} registered images: the pose covariance is not attempted above " \
                   f"{MAX_COVARIANCE_IMAGES}"
    model = pycolmap.Reconstruction(reconstruction)  # the adjuster holds the model: never the caller's
    config = pycolmap.BundleAdjustmentConfig()
    for image_id in images:
        config.add_image(image_id)
    config.fix_gauge(pycolmap.BundleAdjustmentGauge.THREE_POINTS)
    adjuster = pycolmap.create_default_ceres_bundle_adjuster(pycolmap.BundleAdjustmentOptions(), config, model)
    options = pycolmap.BACovarianceOptions()
    options.params = pycolmap.BACovarianceOptionsParams.POSES
    covariance = pycolmap.estimate_ba_covariance(options, model, adjuster)
    if covariance is None:
        return [], "pycolmap.estimate_ba_covariance failed (rank-deficient or ill-conditioned problem)"
    stds = []
    for image_id in images:
        block = covariance.get_cam_cov_from_world(image_id)
        if block is None or np.shape(block) != (6, 6):
            continue
        inverse = pycolmap.get_covariance_for_inverse(model.image(image_id).cam_from_world(), block)
        variance = float(np.trace(np.asarray(inverse)[3:, 3:]))
        if math.isfinite(variance) and variance >= 0:
            stds.append(math.sqrt(variance))
    if not stds:
        return [], "the BA covariance has no full pose block for any image"
    return stds, None


CovarianceSummary = tuple[float | None, float | None, int, str | None]


def ba_covariance_summary(reconstruction: pycolmap.Reconstruction) -> CovarianceSummary:
    """Median camera-position std (model units), the same over the camera extent, its count, and a reason."""
    try:
        stds, reason = position_stds(reconstruction)
    except Exception as exc:  # noqa: BLE001 - a proxy that cannot be computed is null, never a crash
        return None, None, 0, f"BA covariance error: {type(exc).__name__}: {exc}".replace("\n", " ")
    if not stds:
        return None, None, 0, reason
    median = float(np.median(stds))
    extent = camera_extent(reconstruction)
    return median, median / extent if extent > 0 else None, len(stds), None


def model_proxies(reconstruction: pycolmap.Reconstruction) -> Proxies:
    """Every competing proxy of one model."""
    median, relative, count, reason = ba_covariance_summary(reconstruction)
    return Proxies(reproj_error_px=mean_reprojection_error(reconstruction), ba_cov_median_pos_std=median,
                   ba_cov_median_pos_std_rel=relative, ba_cov_n_images=count, ba_cov_reason=reason,
                   n_registered=reconstruction.num_reg_images(), n_points3D=reconstruction.num_points3D(),
                   mean_track_length=mean_track_length(reconstruction))

