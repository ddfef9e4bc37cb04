"""The trusted-point barrier P* (SPEC v1 step 1) and the per-view correspondences."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.holdout.geometry import Array
from colmap_holdout.io.observations import Observations, PointTable

PointIds = NDArray[np.int64]


@dataclass(frozen=True)
class Correspondences:
    """2D-3D correspondences of one view: pixel coordinates and world points."""

    points2D: Array
    points3D: Array

    def __len__(self) -> int:
        return len(self.points2D)


def trusted_point_ids(observations: Observations, held_out_ids: Collection[int], tau: int) -> PointIds:
    """Sorted IDs of the points whose track holds at least ``tau`` distinct retained images."""
    retained = ~np.isin(observations.image_ids, np.fromiter(held_out_ids, dtype=np.int64))
    points, images = observations.point_ids[retained], observations.image_ids[retained]
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    stride = int(images.max()) + 1
    if int(points.max()) < 2**62 // stride:  # one sortable int64 key per (point, image) pair
        keys = np.sort(points * stride + images)
        distinct = keys[np.concatenate([[True], keys[1:] != keys[:-1]])] // stride
    else:
        distinct = np.unique(np.column_stack([points, images]), axis=0)[:, 0]
    # ``distinct`` is sorted by point: run lengths are the distinct retained images per point.
    starts = np.flatnonzero(np.concatenate([[True], distinct[1:] != distinct[:-1]]))
    counts = np.diff(np.append(starts, len(distinct)))
    return distinct[starts][counts >= tau]


def leaked_point_ids(observations: Observations, held_out_ids: Collection[int]) -> PointIds:
    """Every point a held-out view observes: the vacuous ``--no-barrier`` ablation."""
    return np.unique(np.concatenate([observations.of_image(i)[0] for i in held_out_ids]))


def allowed_rows(points: PointTable, allowed: PointIds | None) -> NDArray[np.bool_] | None:
    """A mask over the point table's rows for the allowed ids (None: every point)."""
    return None if allowed is None else np.isin(points.ids, allowed)


def view_correspondences(observations: Observations, points: PointTable, image_id: int,
                         allowed: NDArray[np.bool_] | None) -> Correspondences:
    """The view's observations of allowed points (a mask from :func:`allowed_rows`; None: all)."""
    point_ids, xy = observations.of_image(image_id)
    rows = points.index_of(point_ids)
    if allowed is not None:
        keep = allowed[rows]
        rows, xy = rows[keep], xy[keep]
    return Correspondences(np.ascontiguousarray(xy, dtype=np.float64), points.xyz[rows])
