"""Ground sampling distance: per image, the median camera-frame depth of its points over its focal length.

``gsd = median z / f`` with z along the optical axis (not the slant distance) and f the
mean of fx and fy in pixels. It is what the images fix: it does not move when the focal
length and the depth trade. In metres after the reference similarity (``scale``), else in
model units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from colmap_holdout.accuracy.survey_data.arrays import Array, ModelArrays, percentiles


@dataclass(frozen=True)
class Gsd:
    """Per image GSD (NaN for an image without points) and the summary."""

    per_image: Array
    median: float | None
    p10: float | None
    p90: float | None

    def summary(self) -> dict[str, Any]:
        """``gsd_median_m``, ``gsd_p10_m``, ``gsd_p90_m``."""
        return {"gsd_median_m": self.median, "gsd_p10_m": self.p10, "gsd_p90_m": self.p90}


def ground_sampling_distance(arrays: ModelArrays, scale: float = 1.0, depths: Array | None = None) -> Gsd:
    """The GSD of every registered image; ``depths`` are the observations' camera-frame z when known."""
    z = arrays.camera_points()[:, 2] if depths is None else depths
    return gsd_from_median_depths(arrays, arrays.by_image.medians(z), scale)


def gsd_from_median_depths(arrays: ModelArrays, median_depths: Array, scale: float = 1.0) -> Gsd:
    """The GSD of every registered image from the median depth of its observations (model units)."""
    per_image = scale * median_depths / arrays.focal_px
    p10, median, p90 = percentiles(per_image, (10, 50, 90))
    return Gsd(per_image, median, p10, p90)
