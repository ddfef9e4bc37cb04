"""Re-localisation of one held-out view by LO-RANSAC P3P + refinement (SPEC v1 step 2)."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
import pycolmap

from colmap_holdout.holdout.geometry import (
    direction_error_deg,
    rotation_error_deg,
    rotation_matrix,
    translation,
)
from colmap_holdout.holdout.trusted import Correspondences

MIN_CORRESPONDENCES = 4
DEFAULT_MAX_ERROR_PX = 12.0


@dataclass(frozen=True)
class ViewResult:
    """The outcome for one held-out view; errors are None when it was not localised."""

    name: str
    n_trusted: int
    n_inliers: int
    localized: bool
    rot_err_deg: float | None
    dir_err_deg: float | None
    err_deg: float | None
    centre_offset: float | None
    reason: str | None

    @classmethod
    def failure(cls, name: str, n_trusted: int, reason: str, n_inliers: int = 0) -> ViewResult:
        """A view that could not be evaluated: it fails at every threshold."""
        return cls(name, n_trusted, n_inliers, False, None, None, None, None, reason)


def view_seed(seed: int, name: str) -> int:
    """The RANSAC seed of one view, derived from the split seed and the image name."""
    digest = hashlib.sha256(f"{seed}:ransac:{name}".encode()).hexdigest()
    return int(digest[:8], 16) % (2**31 - 1)


def estimation_options(seed: int, max_error_px: float) -> pycolmap.AbsolutePoseEstimationOptions:
    """P3P LO-RANSAC options with fixed intrinsics and a fixed seed."""
    options = pycolmap.AbsolutePoseEstimationOptions()
    options.estimate_focal_length = False
    options.ransac.max_error = max_error_px
    options.ransac.random_seed = seed
    options.ransac.num_threads = 1
    return options


def refinement_options() -> pycolmap.AbsolutePoseRefinementOptions:
    """Non-linear refinement of the pose only: intrinsics stay the model's."""
    options = pycolmap.AbsolutePoseRefinementOptions()
    options.refine_focal_length = False
    options.refine_extra_params = False
    return options


def estimate_pose(correspondences: Correspondences, camera: pycolmap.Camera,
                  seed: int, max_error_px: float) -> tuple[pycolmap.Rigid3d, int] | None:
    """Estimate cam_from_world; None when RANSAC finds no pose."""
    answer = pycolmap.estimate_and_refine_absolute_pose(
        correspondences.points2D,
        correspondences.points3D,
        camera,
        estimation_options(seed, max_error_px),
        refinement_options(),
    )
    if answer is None:
        return None
    return answer["cam_from_world"], int(answer["num_inliers"])


def compare_poses(name: str, n_trusted: int, n_inliers: int, stored: pycolmap.Rigid3d,
                  estimated: pycolmap.Rigid3d) -> ViewResult:
    """Rotation, translation-direction and centre errors of an estimate against the stored pose."""
    r_stored, t_stored = rotation_matrix(stored), translation(stored)
    r_estimated, t_estimated = rotation_matrix(estimated), translation(estimated)
    if not np.isfinite(np.concatenate((r_stored.ravel(), t_stored, r_estimated.ravel(), t_estimated))).all():
        return ViewResult.failure(name, n_trusted, "pose is not finite", n_inliers)
    rot = rotation_error_deg(r_stored, r_estimated)
    direction = direction_error_deg(t_stored, t_estimated)
    if not (math.isfinite(rot) and math.isfinite(direction)):
        return ViewResult.failure(name, n_trusted, "translation direction undefined (zero translation)",
                                  n_inliers)
    shift = r_estimated.T @ t_estimated - r_stored.T @ t_stored  # C_s - C_e, C = -R^T t
    offset = math.sqrt(float(shift.dot(shift)))  # np.linalg.norm's own arithmetic, without its overhead
    return ViewResult(name, n_trusted, n_inliers, True, rot, direction, max(rot, direction), offset, None)


def relocalize_view(name: str, stored: pycolmap.Rigid3d, correspondences: Correspondences,
                    camera: pycolmap.Camera, seed: int,
                    max_error_px: float = DEFAULT_MAX_ERROR_PX) -> ViewResult:
    """Re-localise one view and compare it with its stored pose. Never raises: fails closed."""
    n_trusted = len(correspondences)
    if n_trusted < MIN_CORRESPONDENCES:
        return ViewResult.failure(name, n_trusted, f"only {n_trusted} trusted correspondences (need 4)")
    try:
        estimate = estimate_pose(correspondences, camera, view_seed(seed, name), max_error_px)
        if estimate is None:
            return ViewResult.failure(name, n_trusted, "RANSAC found no pose")
        pose, n_inliers = estimate
        if n_inliers < MIN_CORRESPONDENCES:
            return ViewResult.failure(name, n_trusted, f"only {n_inliers} RANSAC inliers (need 4)", n_inliers)
        return compare_poses(name, n_trusted, n_inliers, stored, pose)
    except Exception as exc:  # noqa: BLE001 - any failure is a failed view, never a good score
        return ViewResult.failure(name, n_trusted, f"error: {type(exc).__name__}: {exc}")
