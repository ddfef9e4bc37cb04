"""Pose errors and scene extent (SPEC v1 step 3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pycolmap
from numpy.typing import NDArray

Array = NDArray[np.float64]


def rotation_matrix(pose: pycolmap.Rigid3d) -> Array:
    """The 3x3 rotation of a rigid transform."""
    return np.asarray(pose.rotation.matrix(), dtype=np.float64)


def translation(pose: pycolmap.Rigid3d) -> Array:
    """The translation vector of a rigid transform."""
    return np.asarray(pose.translation, dtype=np.float64)


def rotation_error_deg(r_stored: Array, r_estimated: Array) -> float:
    """Geodesic angle of ``R_stored^T R_estimated`` in degrees (accurate for small angles)."""
    r = (r_stored.T @ r_estimated).tolist()
    sine = 0.5 * math.hypot(r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1])
    cosine = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0)
    return math.degrees(math.atan2(sine, cosine))


def direction_error_deg(t_stored: Array, t_estimated: Array) -> float:
    """Angle between two translation vectors in degrees; NaN if either is zero."""
    (a1, a2, a3), (b1, b2, b3) = (float(v) for v in t_stored), (float(v) for v in t_estimated)
    norms = math.hypot(a1, a2, a3) * math.hypot(b1, b2, b3)
    if not norms > 0.0 or not math.isfinite(norms):
        return math.nan
    cross = math.hypot(a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1)
    return math.degrees(math.atan2(cross, a1 * b1 + a2 * b2 + a3 * b3))


def camera_centre(pose: pycolmap.Rigid3d) -> Array:
    """``C = -R^T t`` for a cam_from_world pose."""
    return -rotation_matrix(pose).T @ translation(pose)


def camera_centres(poses: Sequence[pycolmap.Rigid3d]) -> Array:
    """:func:`camera_centre` of each pose, as an (n, 3) array: one stacked product, the same arithmetic."""
    rotations = np.array([pose.rotation.matrix() for pose in poses], dtype=np.float64).reshape(-1, 3, 3)
    translations = np.array([pose.translation for pose in poses], dtype=np.float64).reshape(-1, 3, 1)
    return -(np.ascontiguousarray(rotations.transpose(0, 2, 1)) @ translations)[:, :, 0]


def bounding_box_diagonal(points: Array) -> float:
    """Diagonal of the axis-aligned bounding box of an (n, 3) array; 0 for fewer than 2 points."""
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
