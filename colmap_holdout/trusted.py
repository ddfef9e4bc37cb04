"""The trusted-point barrier P* (SPEC v1 step 1) and the per-view correspondences."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
import pycolmap

from colmap_holdout.geometry import Array


@dataclass(frozen=True)
class Correspondences:
    """2D-3D correspondences of one view: pixel coordinates and world points."""

    points2D: Array
    points3D: Array

    def __len__(self) -> int:
        return len(self.points2D)


def trusted_point_ids(reconstruction: pycolmap.Reconstruction, held_out_ids: Collection[int],
                      tau: int) -> set[int]:
    """IDs of the points whose track holds at least ``tau`` distinct retained images."""
    held_out = set(held_out_ids)
    trusted: set[int] = set()
    for point_id, point in reconstruction.points3D.items():
        if point.track.length() < tau:
            continue
        retained = {element.image_id for element in point.track.elements} - held_out
        if len(retained) >= tau:
            trusted.add(point_id)
    return trusted


def view_correspondences(reconstruction: pycolmap.Reconstruction, image: pycolmap.Image,
                         allowed: Collection[int] | None) -> Correspondences:
    """The view's observations of points in ``allowed`` (every observed point if None)."""
    xy: list[Array] = []
    xyz: list[Array] = []
    for point2D in image.get_observation_points2D():
        point_id = point2D.point3D_id
        if allowed is not None and point_id not in allowed:
            continue
        xy.append(point2D.xy)
        xyz.append(reconstruction.point3D(point_id).xyz)
    if not xy:
        return Correspondences(np.zeros((0, 2)), np.zeros((0, 3)))
    return Correspondences(np.asarray(xy, dtype=np.float64), np.asarray(xyz, dtype=np.float64))


def leaked_point_ids(reconstruction: pycolmap.Reconstruction, held_out_ids: Collection[int]) -> set[int]:
    """Every point a held-out view observes: the vacuous ``--no-barrier`` ablation."""
    observed: set[int] = set()
    for image_id in held_out_ids:
        observed.update(p.point3D_id for p in reconstruction.image(image_id).get_observation_points2D())
    return observed
