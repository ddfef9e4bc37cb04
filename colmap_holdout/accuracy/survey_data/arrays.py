"""A model's registered images and observations as flat arrays (the survey figures' input)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.io.observations import Observations, PointTable

Array = NDArray[np.float64]
Index = NDArray[np.int64]


@dataclass(frozen=True)
class ModelArrays:
    """Registered images (sorted by id) and every observation of a 3D point.

    ``rotations`` and ``translations`` are ``cam_from_world``; ``obs_image`` and ``obs_point``
    index ``names`` and ``points``; ``camera_of`` indexes ``cameras``.
    """

    names: list[str]
    cameras: list[pycolmap.Camera]
    camera_of: Index
    rotations: Array
    translations: Array
    focal_px: Array
    points: Array
    obs_image: Index
    obs_point: Index
    obs_xy: Array

    @property
    def centres(self) -> Array:
        """Camera centres in the model frame: ``-R^T t``."""
        return -np.einsum("nji,nj->ni", self.rotations, self.translations)

    def camera_points(self) -> Array:
        """Every observed point in its observing camera's frame (model units)."""
        world = self.points[self.obs_point]
        if len(self.obs_image) and not np.all(np.diff(self.obs_image) >= 0):
            return np.einsum("nij,nj->ni", self.rotations[self.obs_image], world) + self.translations[self.obs_image]
        out = np.empty_like(world)
        ends = np.cumsum(np.bincount(self.obs_image, minlength=len(self.names)))
        for index, (start, end) in enumerate(zip((0, *ends[:-1].tolist()), ends.tolist(), strict=True)):
            if end > start:  # observations stored image after image: one small product per image
                np.matmul(world[start:end], self.rotations[index].T, out=out[start:end])
                out[start:end] += self.translations[index]
        return out


def model_arrays(reconstruction: pycolmap.Reconstruction, observations: Observations,
                 points: PointTable) -> ModelArrays:
    """The arrays of a reconstruction and its observation and point tables (:func:`load_tables`)."""
    image_ids = np.array(sorted(reconstruction.reg_image_ids()), dtype=np.int64)
    images = [reconstruction.image(int(i)) for i in image_ids]
    camera_ids = sorted({image.camera_id for image in images})
    cameras = [reconstruction.camera(i) for i in camera_ids]
    poses = [image.cam_from_world() for image in images]
    rotations = np.array([pose.rotation.matrix() for pose in poses], dtype=np.float64).reshape(-1, 3, 3)
    translations = np.array([pose.translation for pose in poses], dtype=np.float64).reshape(-1, 3)
    camera_of = np.searchsorted(np.asarray(camera_ids), [image.camera_id for image in images]).astype(np.int64)
    focal = np.array([camera.mean_focal_length() for camera in cameras], dtype=np.float64)
    keep = np.isin(observations.image_ids, image_ids)
    obs_image = np.searchsorted(image_ids, observations.image_ids[keep]).astype(np.int64)
    obs_point = points.index_of(observations.point_ids[keep]).astype(np.int64)
    return ModelArrays([image.name for image in images], cameras, camera_of, rotations, translations,
                       focal[camera_of] if len(camera_of) else np.zeros(0), points.xyz, obs_image, obs_point,
                       observations.xy[keep])


def group_medians(groups: Index, values: Array, n_groups: int) -> Array:
    """The median of the finite ``values`` within each group ``0 .. n_groups - 1`` (NaN for an empty group).

    One sort of ``group + scaled value`` (the value scaled into [0, 0.5)) orders every group at once.
    """
    finite = np.isfinite(values)
    groups, values = groups[finite], values[finite]
    result = np.full(n_groups, np.nan)
    if not values.size:
        return result
    low_value, span = float(values.min()), float(np.ptp(values)) or 1.0
    keys = np.sort(groups + 0.5 * (values - low_value) / span * (1 - 1e-9))
    counts = np.bincount(groups, minlength=n_groups)
    starts = np.cumsum(counts) - counts
    filled = np.flatnonzero(counts > 0)
    low = starts[filled] + (counts[filled] - 1) // 2
    high = starts[filled] + counts[filled] // 2
    scaled = 0.5 * ((keys[low] - filled) + (keys[high] - filled))
    result[filled] = low_value + scaled / 0.5 / (1 - 1e-9) * span
    return result


def percentiles(values: Array, qs: tuple[float, ...]) -> list[float | None]:
    """Percentiles of the finite values (None each without any)."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return [None] * len(qs)
    return [float(v) for v in np.percentile(finite, qs)]
