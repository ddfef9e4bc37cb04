"""The trusted-point barrier P* (SPEC v1 step 1) and the per-view correspondences."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.holdout.geometry import Array
from colmap_holdout.io.observations import DENSE_IDS, Observations, PointTable

PointIds = NDArray[np.int64]


@dataclass(frozen=True)
class Correspondences:
    """2D-3D correspondences of one view: pixel coordinates and world points."""

    points2D: Array
    points3D: Array

    def __len__(self) -> int:
        return len(self.points2D)


def distinct_pair_points(points: NDArray[np.int64], images: NDArray[np.int64]) -> NDArray[np.int64]:
    """The point of each distinct (point, image) pair, ascending: one sort of a key per pair."""
    stride = int(images.max()) + 1
    top = int(points.max())
    if int(points.min()) < 0 or top >= 2**62 // stride:
        return np.unique(np.column_stack([points, images]), axis=0)[:, 0]
    keys = points * stride + images
    if (top + 1) * stride <= np.iinfo(np.int32).max:  # a 32-bit sort is twice as fast
        keys = keys.astype(np.int32)
    keys.sort()
    first = np.empty(len(keys), dtype=np.bool_)
    first[0] = True
    np.not_equal(keys[1:], keys[:-1], out=first[1:])
    return keys[first].astype(np.int64) // stride


def retained_rows(image_ids: NDArray[np.int64], held_out_ids: Collection[int]) -> NDArray[np.bool_]:
    """True for the observations of images not held out: one lookup in a table by image id (they are
    small, as COLMAP's and the OpenSfM reader's are), else ``np.isin``."""
    held = np.fromiter(held_out_ids, dtype=np.int64)
    if len(image_ids) and len(held):
        low, top = min(int(image_ids.min()), int(held.min())), max(int(image_ids.max()), int(held.max()))
        if low >= 0 and top < DENSE_IDS * len(image_ids) + 1024:
            table = np.ones(top + 1, dtype=np.bool_)
            table[held] = False
            return table[image_ids]
    return ~np.isin(image_ids, held)


def trusted_point_ids(observations: Observations, held_out_ids: Collection[int], tau: int) -> PointIds:
    """Sorted IDs of the points whose track holds at least ``tau`` distinct retained images."""
    retained = retained_rows(observations.image_ids, held_out_ids)
    points, images = observations.point_ids[retained], observations.image_ids[retained]
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    distinct = distinct_pair_points(points, images)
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


def views_correspondences(observations: Observations, points: PointTable, image_ids: Sequence[int],
                          allowed: NDArray[np.bool_] | None) -> list[Correspondences]:
    """Each view's observations of allowed points (a mask from :func:`allowed_rows`; None: all), in its
    own order, gathered for all the views at once: one point lookup, one mask, one gather each."""
    if not image_ids:
        return []
    spans = np.array([observations.spans.get(i, (0, 0)) for i in image_ids], dtype=np.int64).reshape(-1, 2)
    lengths = spans[:, 1] - spans[:, 0]
    ends = np.cumsum(lengths)
    # Row j of the concatenated views is observation spans[v, 0] + (j - first row of view v).
    rows = np.repeat(spans[:, 0] - (ends - lengths), lengths) + np.arange(int(ends[-1]))
    point_rows = points.index_of(observations.point_ids[rows])
    counts = lengths
    if allowed is not None:
        keep = allowed[point_rows]
        rows, point_rows = rows[keep], point_rows[keep]
        counts = np.bincount(np.repeat(np.arange(len(spans)), lengths)[keep], minlength=len(spans))
    bounds = np.cumsum(counts)[:-1]
    xy = np.split(np.ascontiguousarray(observations.xy[rows], dtype=np.float64), bounds)
    xyz = np.split(points.xyz[point_rows], bounds)
    return [Correspondences(a, b) for a, b in zip(xy, xyz, strict=True)]


def view_correspondences(observations: Observations, points: PointTable, image_id: int,
                         allowed: NDArray[np.bool_] | None) -> Correspondences:
    """One view's observations of allowed points (:func:`views_correspondences` of that view alone)."""
    return views_correspondences(observations, points, [image_id], allowed)[0]
