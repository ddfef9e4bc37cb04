"""Tie points per image, their median reprojection error, and the track-length histogram (ODM's "Tracks Details").

An image with fewer than :data:`MIN_TIE_POINTS` tie points, or under a tenth of the
median, is weakly tied.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.survey_data.arrays import Array, Index, ModelArrays, group_medians

MIN_TIE_POINTS = 100
#: Under this share of the median count an image is weakly tied too.
MEDIAN_SHARE = 0.1
#: Track lengths counted one by one; longer ones share the last bin ("10+").
LONGEST_BIN = 10


@dataclass(frozen=True)
class TiePoints:
    """Per image: tie points, median reprojection error (px), weakly tied; per model: the track lengths."""

    counts: Index
    reproj_median_px: Array
    weakly_tied: NDArray[np.bool_]
    track_lengths: Index

    def histogram(self) -> dict[str, int]:
        """Counts of tracks of length 2 .. 9 and 10 or more."""
        bins = np.bincount(np.minimum(self.track_lengths, LONGEST_BIN), minlength=LONGEST_BIN + 1)
        return {**{str(n): int(bins[n]) for n in range(2, LONGEST_BIN)}, f"{LONGEST_BIN}+": int(bins[LONGEST_BIN])}

    def summary(self, names: list[str]) -> dict[str, Any]:
        """min / median / max tie points, the histogram, the mean track length and the weakly tied images."""
        counts = self.counts
        finite = self.reproj_median_px[np.isfinite(self.reproj_median_px)]
        return {
            "tie_points_min": int(counts.min()) if counts.size else None,
            "tie_points_median": float(np.median(counts)) if counts.size else None,
            "tie_points_max": int(counts.max()) if counts.size else None,
            "reproj_median_px": float(np.median(finite)) if finite.size else None,
            "track_length_histogram": self.histogram(),
            "mean_track_length": float(self.track_lengths.mean()) if self.track_lengths.size else None,
            "n_points3D": int(self.track_lengths.size),
            "n_weakly_tied": int(self.weakly_tied.sum()),
            "weakly_tied": [name for name, weak in zip(names, self.weakly_tied.tolist(), strict=True) if weak],
        }


def reprojection_errors(arrays: ModelArrays, camera_points: Array) -> Array:
    """Each observation's reprojection error in pixels (NaN where the point is behind its camera).

    One ``img_from_cam`` call per camera; a model with one camera projects every observation at once.
    """
    if len(arrays.cameras) == 1:
        return pixel_distances(arrays.cameras[0].img_from_cam(camera_points), arrays.obs_xy)
    errors = np.full(len(camera_points), np.nan)
    by_camera = arrays.camera_of[arrays.obs_image]
    for index, camera in enumerate(arrays.cameras):
        rows = np.flatnonzero(by_camera == index)
        if rows.size:
            errors[rows] = pixel_distances(camera.img_from_cam(camera_points[rows]), arrays.obs_xy[rows])
    return errors


def pixel_distances(projected: Array | None, observed: Array) -> Array:
    """The distance of each projected pixel from its observation (NaN where the projection failed).

    The (n, 2) differences are read as n complex numbers: their ``abs`` is the hypotenuse in one contiguous pass.
    """
    difference = np.asarray(projected, dtype=np.float64).reshape(-1, 2) - observed
    return np.abs(difference.view(np.complex128)[:, 0])


def tie_points(arrays: ModelArrays, camera_points: Array | None = None) -> TiePoints:
    """Tie points and reprojection errors per image, and every 3D point's track length."""
    n = len(arrays.names)
    counts = np.bincount(arrays.obs_image, minlength=n).astype(np.int64)
    in_camera = arrays.camera_points() if camera_points is None else camera_points
    medians = group_medians(arrays.obs_image, reprojection_errors(arrays, in_camera), n)
    lengths = np.bincount(arrays.obs_point, minlength=len(arrays.points)).astype(np.int64)
    median = float(np.median(counts)) if n else 0.0
    weak = (counts < MIN_TIE_POINTS) | (counts < MEDIAN_SHARE * median)
    return TiePoints(counts, medians, weak, lengths[lengths > 0])
