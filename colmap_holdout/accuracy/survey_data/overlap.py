"""Coverage and overlap: a grid over the 3D points (ENU), each cell counted in the images that see it.

The grid covers the horizontal bounding box of the 3D points with square cells of side
``max(100 * gsd_median_m, longer side / 200)``. A cell's ground height is the median height
of its points, else its nearest filled neighbour's. Its overlap is the number of registered
images in which its centre, at that height, projects inside the image, in front of the
camera, through the camera model with its distortion (``img_from_cam``), and back to the same
ray through ``cam_from_img`` (within 1e-3): distortion can fold a point far outside the field
of view back into the frame. Each image is tried only on the cells of its footprint's bounding
box (its border's rays met at the lowest and highest cell heights), or on all cells when a
border ray does not come down to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.accuracy.survey_data.arrays import Array, Index, group_medians

GSD_CELLS = 100.0
CELLS_ACROSS = 200
#: ``cam_from_img(img_from_cam(ray))`` must give back the ray within this (normalised coordinates).
ROUND_TRIP = 1e-3
#: Pixels sampled along each image edge for the footprint's bounding box.
EDGE_SAMPLES = 33
#: Pix4D's bands: red 1, orange 2, yellow 3-4, green 5 or more (keys of the share fields).
BANDS = (("overlap_share_1", 1, 1), ("overlap_share_2", 2, 2), ("overlap_share_3_4", 3, 4),
         ("overlap_ge5_share", 5, None))
#: A share of the covered area below overlap 3 above this is a warning.
LOW_SHARE_WARNING = 0.05
LOW_OVERLAP = 3


@dataclass(frozen=True)
class OverlapGrid:
    """The cells (row = north, column = east, from the south-west corner ``origin``), heights and overlaps."""

    origin: tuple[float, float]
    side_m: float
    heights: Array
    counts: Index

    def overlap_at(self, east_north: Array) -> Index:
        """The overlap of the cells holding each (east, north); 0 outside the grid."""
        en = np.asarray(east_north, dtype=np.float64).reshape(-1, 2)
        cols = np.floor((en[:, 0] - self.origin[0]) / self.side_m).astype(np.int64)
        rows = np.floor((en[:, 1] - self.origin[1]) / self.side_m).astype(np.int64)
        inside = (rows >= 0) & (rows < self.counts.shape[0]) & (cols >= 0) & (cols < self.counts.shape[1])
        out = np.zeros(len(en), dtype=np.int64)
        out[inside] = self.counts[rows[inside], cols[inside]]
        return out

    def summary(self) -> dict[str, Any]:
        """Cell side, area covered, the median overlap and the share of the covered area in each band."""
        covered = self.counts[self.counts >= 1]
        shares: dict[str, float | None] = {}
        for key, low, high in BANDS:
            in_band = (covered >= low) & (covered <= (high if high is not None else np.iinfo(np.int64).max))
            shares[key] = float(in_band.mean()) if covered.size else None
        below = float((covered < LOW_OVERLAP).mean()) if covered.size else None
        return {"overlap_cell_m": self.side_m, "overlap_grid_cells": list(self.counts.shape),
                "area_covered_m2": float(covered.size * self.side_m ** 2),
                "overlap_median": float(np.median(covered)) if covered.size else None,
                "overlap_max": int(covered.max()) if covered.size else 0, **shares,
                "overlap_share_below_3": below}

    def map(self) -> dict[str, Any]:
        """The grid for drawing: origin, side and the overlap per cell.

        ``rows`` holds one string per row of cells, south to north, of the overlaps west to
        east separated by spaces (a 200 x 200 grid is 200 JSON lines, not 40,000).
        """
        return {"origin_en_m": list(self.origin), "side_m": self.side_m,
                "rows": [" ".join(map(str, row)) for row in self.counts.tolist()]}


def map_counts(grid_map: dict[str, Any]) -> list[list[int]]:
    """The overlap per cell of a :meth:`OverlapGrid.map` (rows south to north)."""
    return [[int(v) for v in row.split()] for row in grid_map["rows"]]


def cell_side(width_m: float, height_m: float, gsd_m: float) -> float:
    """``max(100 * gsd, longer side / 200)`` (a positive side even for a single point)."""
    side = max(GSD_CELLS * gsd_m, max(width_m, height_m) / CELLS_ACROSS)
    return side if side > 0 else 1.0


def cell_heights(points: Array, origin: tuple[float, float], side: float, shape: tuple[int, int]) -> Array:
    """Median height of the points in each cell; an empty cell takes its nearest filled neighbour's."""
    rows = np.clip(((points[:, 1] - origin[1]) / side).astype(np.int64), 0, shape[0] - 1)
    cols = np.clip(((points[:, 0] - origin[0]) / side).astype(np.int64), 0, shape[1] - 1)
    medians = group_medians(rows * shape[1] + cols, points[:, 2], shape[0] * shape[1]).reshape(shape)
    empty = ~np.isfinite(medians)
    if empty.any():
        from scipy import ndimage  # 1 s to import: only where a cell needs its neighbour's height

        nearest = ndimage.distance_transform_edt(empty, return_distances=False, return_indices=True)
        medians = medians[nearest[0], nearest[1]]
    return medians


def border_pixels(camera: pycolmap.Camera) -> Array:
    """Pixels along the four edges of an image."""
    t = np.linspace(0.0, 1.0, EDGE_SAMPLES)
    w, h = float(camera.width), float(camera.height)
    edges = [np.column_stack([t * w, np.zeros_like(t)]), np.column_stack([t * w, np.full_like(t, h)]),
             np.column_stack([np.zeros_like(t), t * h]), np.column_stack([np.full_like(t, w), t * h])]
    return np.vstack(edges)


def footprint_boxes(rays_enu: Array, centres: Array, z_low: float, z_high: float) -> Array:
    """Per image (east min, east max, north min, north max) where its border rays (n, k, 3) meet the lowest and
    highest ground; NaN where a ray does not come down to the ground (the footprint is unbounded)."""
    bounded = (np.isfinite(rays_enu).all(axis=(1, 2)) & (centres[:, 2] > z_high) & (rays_enu[:, :, 2] < 0).all(axis=1))
    boxes = np.full((len(centres), 4), np.nan)
    if not bounded.any():
        return boxes
    rays, origin = rays_enu[bounded], centres[bounded]
    hits = np.concatenate([origin[:, None, :2] + ((z - origin[:, 2])[:, None] / rays[:, :, 2])[:, :, None]
                           * rays[:, :, :2] for z in (z_low, z_high)], axis=1)
    boxes[bounded] = np.column_stack([hits[:, :, 0].min(axis=1), hits[:, :, 0].max(axis=1),
                                      hits[:, :, 1].min(axis=1), hits[:, :, 1].max(axis=1)])
    return boxes


def candidate_cells(box: Array, origin: tuple[float, float], side: float, shape: tuple[int, int]) -> Index:
    """Flat indices of the cells whose centres may lie in a footprint box (padded by a cell); all for a NaN box."""
    if not np.isfinite(box).all():
        return np.arange(shape[0] * shape[1], dtype=np.int64)
    c0 = max(int(math.floor((box[0] - origin[0]) / side)) - 1, 0)
    c1 = min(int(math.ceil((box[1] - origin[0]) / side)) + 1, shape[1])
    r0 = max(int(math.floor((box[2] - origin[1]) / side)) - 1, 0)
    r1 = min(int(math.ceil((box[3] - origin[1]) / side)) + 1, shape[0])
    if c0 >= c1 or r0 >= r1:
        return np.zeros(0, dtype=np.int64)
    return (np.arange(r0, r1)[:, None] * shape[1] + np.arange(c0, c1)[None, :]).ravel()


def seen_in(camera: pycolmap.Camera, in_camera: Array) -> NDArray[np.bool_]:
    """Points (camera frame) in front of the camera that project inside the image and round-trip to the same ray."""
    ok = in_camera[:, 2] > 0
    rows = np.flatnonzero(ok)
    if not rows.size:
        return ok
    points = in_camera[rows]
    pixels = np.asarray(camera.img_from_cam(points), dtype=np.float64).reshape(-1, 2)
    inside = (np.isfinite(pixels).all(axis=1) & (pixels[:, 0] >= 0) & (pixels[:, 0] < camera.width)
              & (pixels[:, 1] >= 0) & (pixels[:, 1] < camera.height))
    ok[rows[~inside]] = False
    kept = rows[inside]
    if kept.size:
        back = np.asarray(camera.cam_from_img(pixels[inside]), dtype=np.float64).reshape(-1, 2)
        ray = points[inside, :2] / points[inside, 2:3]
        ok[kept[~(np.abs(back - ray).max(axis=1) <= ROUND_TRIP)]] = False
    return ok


def overlap_grid(points_enu: Array, cameras: list[pycolmap.Camera], camera_of: Index, cam_from_enu: Array,
                 centres_enu: Array, gsd_m: float) -> OverlapGrid:
    """The overlap grid of images with rotations ``cam_from_enu`` and centres ``centres_enu`` (ENU metres)."""
    points = np.asarray(points_enu, dtype=np.float64).reshape(-1, 3)
    low, high = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    side = cell_side(float(high[0] - low[0]), float(high[1] - low[1]), gsd_m)
    shape = (max(1, math.ceil((high[1] - low[1]) / side)), max(1, math.ceil((high[0] - low[0]) / side)))
    origin = (float(low[0]), float(low[1]))
    heights = cell_heights(points, origin, side, shape)
    flat_heights = heights.ravel()
    east = origin[0] + side * (np.arange(shape[1]) + 0.5)
    north = origin[1] + side * (np.arange(shape[0]) + 0.5)
    centres = np.column_stack([np.tile(east, shape[0]), np.repeat(north, shape[1]), flat_heights])
    z_low, z_high = float(flat_heights.min()), float(flat_heights.max())
    borders = np.stack([np.column_stack([np.asarray(c.cam_from_img(border_pixels(c)), dtype=np.float64)
                                         .reshape(-1, 2), np.ones(4 * EDGE_SAMPLES)]) for c in cameras])
    rotations = np.asarray(cam_from_enu, dtype=np.float64).reshape(-1, 3, 3)
    with np.errstate(divide="ignore", invalid="ignore"):  # R^T ray, row-wise: the border's rays in ENU
        boxes = footprint_boxes(borders[camera_of] @ rotations, centres_enu, z_low, z_high)
    cells_of: list[list[Index]] = [[] for _ in cameras]
    points_of: list[list[Array]] = [[] for _ in cameras]
    for index, rotation in enumerate(rotations):
        camera = int(camera_of[index])
        cells = candidate_cells(boxes[index], origin, side, shape)
        if cells.size:  # each (image, cell) pair once: one projection per camera below
            cells_of[camera].append(cells)
            points_of[camera].append((centres[cells] - centres_enu[index]) @ rotation.T)
    counts = np.zeros(len(flat_heights), dtype=np.int64)
    for camera, cells_list in enumerate(cells_of):
        if cells_list:
            cells = np.concatenate(cells_list)
            counts += np.bincount(cells[seen_in(cameras[camera], np.vstack(points_of[camera]))],
                                  minlength=len(counts))
    return OverlapGrid(origin, side, heights, counts.reshape(shape))
