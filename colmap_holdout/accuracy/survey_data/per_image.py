"""Each observation's camera-frame depth and reprojection error, and their medians per image (GSD, tie points).

Computed block by block of images (:meth:`ModelArrays.camera_frame_blocks`), so no
observation-sized temporary is made. :func:`per_image_medians` sorts each block's medians
on a second thread while the next block is projected: ``img_from_cam`` holds the GIL,
numpy's sorts do not.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import pycolmap

from colmap_holdout.accuracy.survey_data.arrays import Array, Index, ModelArrays
from colmap_holdout.accuracy.survey_data.medians import GroupLayout


def reprojection_errors(cameras: list[pycolmap.Camera], camera_index: Index | None, camera_points: Array,
                        observed: Array) -> Array:
    """Each observation's reprojection error in pixels (NaN where the point is behind its camera).

    ``camera_index`` indexes ``cameras`` per observation (None: one camera sees them all).
    One ``img_from_cam`` call per camera.
    """
    if camera_index is None or len(cameras) == 1:
        return pixel_distances(cameras[0].img_from_cam(camera_points), observed)
    errors = np.full(len(camera_points), np.nan)
    for index, camera in enumerate(cameras):
        rows = np.flatnonzero(camera_index == index)
        if rows.size:
            errors[rows] = pixel_distances(camera.img_from_cam(camera_points[rows]), observed[rows])
    return errors


def block_depths_and_errors(arrays: ModelArrays) -> Iterator[tuple[slice, slice, Array, Array]]:
    """Block by block of images: the images, their observations (in image order), the depths and the errors."""
    order, counts = arrays.image_order
    observed = arrays.obs_xy if order is None else arrays.obs_xy[order]
    for images, rows, points in arrays.camera_frame_blocks():
        camera_index = np.repeat(arrays.camera_of[images], counts[images]) if len(arrays.cameras) > 1 else None
        yield images, rows, points[2], reprojection_errors(arrays.cameras, camera_index, points.T, observed[rows])


def depths_and_reprojection_errors(arrays: ModelArrays) -> tuple[Array, Array]:
    """Each observation's camera-frame depth (z, model units) and reprojection error (px), in one pass."""
    n = len(arrays.obs_image)
    depths, errors = np.empty(n), np.empty(n)
    for _images, rows, block_depths, block_errors in block_depths_and_errors(arrays):
        depths[rows], errors[rows] = block_depths, block_errors
    return arrays.in_observation_order(depths), arrays.in_observation_order(errors)


def pixel_distances(projected: Array | None, observed: Array) -> Array:
    """The distance of each projected pixel from its observation (NaN where the projection failed).

    The (n, 2) differences are read as n complex numbers: their ``abs`` is the hypotenuse in one contiguous pass.
    """
    difference = np.asarray(projected, dtype=np.float64).reshape(-1, 2) - observed
    return np.abs(difference.view(np.complex128)[:, 0])


def per_image_medians(arrays: ModelArrays) -> tuple[Array, Array]:
    """Each image's median observation depth (model units) and median reprojection error (px); NaN without any."""
    n = len(arrays.names)
    depths, errors = np.full(n, np.nan), np.full(n, np.nan)
    counts = arrays.image_order[1]

    def block_medians(images: slice, block_depths: Array, block_errors: Array) -> None:
        layout = GroupLayout.arranged(None, counts[images])
        depths[images], errors[images] = layout.medians(block_depths), layout.medians(block_errors)

    with ThreadPoolExecutor(1, thread_name_prefix="medians") as pool:
        pending: list[Future[None]] = [pool.submit(block_medians, images, block_depths, block_errors)
                                       for images, _rows, block_depths, block_errors in block_depths_and_errors(arrays)]
        for done in pending:
            done.result()
    return depths, errors
