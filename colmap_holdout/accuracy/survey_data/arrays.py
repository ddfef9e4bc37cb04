"""A model's registered images and observations as flat arrays (the survey figures' input)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pycolmap

from colmap_holdout.accuracy.survey_data.medians import Array, GroupLayout, Index, group_counts, group_medians
from colmap_holdout.io.observations import Observations, PointTable, rows_of

#: Images whose observations are transformed together (a few hundred kB per temporary at 300 observations).
IMAGES_PER_BLOCK = 256

__all__ = ["Array", "GroupLayout", "Index", "ModelArrays", "group_medians", "model_arrays", "percentiles"]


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

    @cached_property
    def image_order(self) -> tuple[Index | None, Index]:
        """The stable order that groups the observations by image (None: they are, as COLMAP stores them), and
        the number of each image's observations."""
        return group_counts(self.obs_image, len(self.names))

    @cached_property
    def by_image(self) -> GroupLayout:
        """The layout of per-image medians of the observations."""
        return GroupLayout.arranged(*self.image_order)

    @property
    def centres(self) -> Array:
        """Camera centres in the model frame: ``-R^T t``."""
        return -np.einsum("nji,nj->ni", self.rotations, self.translations)

    def camera_frame_blocks(self) -> Iterator[tuple[slice, slice, Array]]:
        """Every observed point in its observing camera's frame (model units), a block of images at a time.

        Yields the block's images, its observations in image order (``obs_image`` sorted
        stably; COLMAP already stores them so) and their (3, m) camera-frame points: column
        by column (``x = r00 X + r01 Y + r02 Z + t0``, ...) over :data:`IMAGES_PER_BLOCK`
        images, so that every temporary stays in the cache.
        """
        order, counts = self.image_order
        point = self.obs_point if order is None else self.obs_point[order]
        points = np.ascontiguousarray(self.points.T)
        bounds = np.concatenate([[0], np.cumsum(counts)]).tolist()
        for first in range(0, len(self.names), IMAGES_PER_BLOCK):
            last = min(len(self.names), first + IMAGES_PER_BLOCK)
            start, stop = bounds[first], bounds[last]
            out = np.empty((3, stop - start))
            rigid_transform(self.rotations[first:last], self.translations[first:last], counts[first:last],
                            np.take(points, point[start:stop], axis=1), out)
            yield slice(first, last), slice(start, stop), out

    def in_observation_order(self, values: Array) -> Array:
        """Values of the observations in image order (:meth:`camera_frame_blocks`) put back in their own order."""
        order = self.image_order[0]
        if order is None:
            return values
        unsorted = np.empty_like(values)
        unsorted[order] = values
        return unsorted

    def camera_points(self) -> Array:
        """Every observed point in its observing camera's frame (model units), as an (n, 3) array."""
        out = np.empty((len(self.obs_image), 3))
        for _images, rows, points in self.camera_frame_blocks():
            out[rows] = points.T
        return self.in_observation_order(out)


def rigid_transform(rotations: Array, translations: Array, counts: Index, world: Array, out: Array) -> None:
    """``out[:, k] = R_i world[:, k] + t_i`` over the ``counts[i]`` consecutive columns of each image i."""
    term = np.empty(world.shape[1])
    for row in range(3):
        np.multiply(np.repeat(rotations[:, row, 0], counts), world[0], out=out[row])
        for col in (1, 2):
            out[row] += np.multiply(np.repeat(rotations[:, row, col], counts), world[col], out=term)
        out[row] += np.repeat(translations[:, row], counts)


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
    slot = rows_of(image_ids, observations.image_ids)
    keep = slot >= 0
    everywhere = bool(keep.all())  # the tables hold the registered images only, as load_tables reads them
    obs_image = (slot if everywhere else slot[keep]).astype(np.int64)
    obs_point = points.index_of(observations.point_ids if everywhere else observations.point_ids[keep]).astype(np.int64)
    return ModelArrays([image.name for image in images], cameras, camera_of, rotations, translations,
                       focal[camera_of] if len(camera_of) else np.zeros(0), points.xyz, obs_image, obs_point,
                       observations.xy if everywhere else observations.xy[keep])


def percentiles(values: Array, qs: tuple[float, ...]) -> list[float | None]:
    """Percentiles of the finite values (None each without any)."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return [None] * len(qs)
    return [float(v) for v in np.percentile(finite, qs)]
