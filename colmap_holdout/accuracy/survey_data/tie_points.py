"""Tie points per image, their median reprojection error, and the track-length histogram (ODM's "Tracks Details").

An image with fewer than :data:`MIN_TIE_POINTS` tie points, or under a tenth of the
median, is weakly tied.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.survey_data.arrays import Array, Index, ModelArrays
from colmap_holdout.accuracy.survey_data.per_image import depths_and_reprojection_errors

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


def tie_points(arrays: ModelArrays, errors: Array | None = None) -> TiePoints:
    """Tie points and reprojection errors per image, and every 3D point's track length.

    ``errors``: every observation's reprojection error, when known
    (:func:`~colmap_holdout.accuracy.survey_data.per_image.depths_and_reprojection_errors`).
    """
    if errors is None:
        errors = depths_and_reprojection_errors(arrays)[1]
    return tie_points_from_medians(arrays, arrays.by_image.medians(errors))


def tie_points_from_medians(arrays: ModelArrays, reproj_medians: Array) -> TiePoints:
    """Tie points per image, its median reprojection error (given), weakly tied, and the track lengths."""
    counts = arrays.image_order[1]
    lengths = np.bincount(arrays.obs_point, minlength=len(arrays.points)).astype(np.int64)
    median = float(np.median(counts)) if len(counts) else 0.0
    weak = (counts < MIN_TIE_POINTS) | (counts < MEDIAN_SHARE * median)
    return TiePoints(counts, reproj_medians, weak, lengths[lengths > 0])
