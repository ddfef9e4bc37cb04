#!/usr/bin/env python3
"""The survey quality report's figures on synthetic nadir blocks: the overlap grid, and GSD + tie points + orientation.

    python benchmarks/bench_survey_data.py [--grid-images 1000] [--images 3000] [--per-image 300] [--repeats 5]

Each block is a lawnmower of nadir cameras (SIMPLE_RADIAL, 4000 x 3000 px, f = 3000 px,
k = 0.01) 100 m above flat ground, flight lines 40 m apart, images 30 m apart, with ground
points spread over the block. Best of N:

- ``overlap grid``: :func:`overlap_grid` at the default cell side (100 GSD, or 1/200 of the
  block's longer side), for ``--grid-images`` images;
- ``gsd + tie points + orientation``: :func:`ground_sampling_distance`, :func:`tie_points` and
  :func:`orientation_against_record` (2-degree attitude noise), for ``--images`` images with
  ``--per-image`` observations each, from the model's arrays.

Targets: the overlap grid <= 1 s at 1000 images; the three together <= 50 ms at 3000 images.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pycolmap
from bench_surface import best

from colmap_holdout.accuracy.survey_data.arrays import ModelArrays
from colmap_holdout.accuracy.survey_data.gsd import ground_sampling_distance
from colmap_holdout.accuracy.survey_data.orientation import (
    model_rotations,
    orientation_against_record,
    recorded_rotations,
)
from colmap_holdout.accuracy.survey_data.overlap import overlap_grid
from colmap_holdout.accuracy.survey_data.tie_points import tie_points

ALTITUDE_M = 100.0
LINE_SPACING_M = 40.0
IMAGE_SPACING_M = 30.0
#: Nadir, image top to the north: camera x east, y south, z down (cam_from_enu).
NADIR = np.diag([1.0, -1.0, -1.0])


def camera() -> pycolmap.Camera:
    """The survey camera."""
    return pycolmap.Camera(model="SIMPLE_RADIAL", width=4000, height=3000, params=[3000.0, 2000.0, 1500.0, 0.01],
                           camera_id=1)


def lawnmower(n_images: int) -> np.ndarray:
    """Camera centres (ENU) of a square-ish lawnmower block of ``n_images``."""
    lines = max(1, round(math.sqrt(n_images * IMAGE_SPACING_M / LINE_SPACING_M)))
    per_line = math.ceil(n_images / lines)
    index = np.arange(n_images)
    line, step = index // per_line, index % per_line
    step = np.where(line % 2 == 1, per_line - 1 - step, step)
    return np.column_stack([line * LINE_SPACING_M, step * IMAGE_SPACING_M, np.full(n_images, ALTITUDE_M)])


def bench_grid(n_images: int, repeats: int) -> None:
    """The overlap grid at the default cell side."""
    rng = np.random.default_rng(0)
    centres = lawnmower(n_images)
    low, high = centres[:, :2].min(axis=0) - 60, centres[:, :2].max(axis=0) + 60
    points = np.column_stack([rng.uniform(low, high, size=(50_000, 2)), rng.normal(0, 0.5, 50_000)])
    rotations = np.repeat(NADIR[None], n_images, axis=0)
    cams, camera_of = [camera()], np.zeros(n_images, dtype=np.int64)
    gsd = ALTITUDE_M / 3000.0
    grid = overlap_grid(points, cams, camera_of, rotations, centres, gsd)
    seconds = best(lambda: overlap_grid(points, cams, camera_of, rotations, centres, gsd), repeats)
    s = grid.summary()
    print(f"overlap grid, {n_images} images, {s['overlap_grid_cells']} cells of {s['overlap_cell_m']:.2f} m: "
          f"{seconds:.3f} s (target <= 1 s); overlap median {s['overlap_median']:.0f}, "
          f"area {s['area_covered_m2'] / 1e6:.3f} km2")


def synthetic_arrays(n_images: int, per_image: int, seed: int = 0) -> ModelArrays:
    """Model arrays of a nadir block: every image observes ``per_image`` ground points it sees."""
    rng = np.random.default_rng(seed)
    centres = lawnmower(n_images)
    rotations = np.repeat(NADIR[None], n_images, axis=0)
    translations = -np.einsum("nij,nj->ni", rotations, centres)
    half = np.array([2000.0, 1500.0]) / 3000.0 * ALTITUDE_M * 0.9
    obs_image = np.repeat(np.arange(n_images), per_image)
    ground = centres[obs_image, :2] + rng.uniform(-1, 1, size=(len(obs_image), 2)) * half
    points = np.column_stack([ground, rng.normal(0, 0.5, len(obs_image))])
    cam = camera()
    in_camera = np.einsum("nij,nj->ni", rotations[obs_image], points) + translations[obs_image]
    xy = np.asarray(cam.img_from_cam(in_camera), dtype=np.float64) + rng.normal(0, 0.5, (len(obs_image), 2))
    return ModelArrays([f"img{i:05d}.jpg" for i in range(n_images)], [cam], np.zeros(n_images, dtype=np.int64),
                       rotations, translations, np.full(n_images, 3000.0), points, obs_image,
                       np.arange(len(obs_image)), xy)


def bench_figures(n_images: int, per_image: int, repeats: int) -> None:
    """GSD, tie points and orientation from the model's arrays."""
    arrays = synthetic_arrays(n_images, per_image)
    rng = np.random.default_rng(1)
    records = np.column_stack([rng.normal(0, 2, n_images), -90 + rng.normal(0, 2, n_images),
                               rng.normal(0, 2, n_images)])
    times = [float(i) for i in range(n_images)]

    def run() -> None:
        depths = arrays.camera_points()
        ground_sampling_distance(arrays, 1.0)
        tie_points(arrays, depths)
        model = model_rotations(arrays.rotations, np.eye(3))
        orientation_against_record(arrays.names, model, recorded_rotations(records), 10.0, times)

    parts = {"gsd": lambda: ground_sampling_distance(arrays, 1.0), "tie points": lambda: tie_points(arrays),
             "orientation": lambda: orientation_against_record(
                 arrays.names, model_rotations(arrays.rotations, np.eye(3)), recorded_rotations(records), 10.0,
                 times)}
    detail = ", ".join(f"{name} {best(part, repeats) * 1e3:.1f} ms" for name, part in parts.items())
    print(f"gsd + tie points + orientation, {n_images} images x {per_image} observations: "
          f"{best(run, repeats) * 1e3:.1f} ms (target <= 50 ms; {detail})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-images", type=int, default=1000)
    parser.add_argument("--images", type=int, default=3000)
    parser.add_argument("--per-image", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    bench_grid(args.grid_images, args.repeats)
    bench_figures(args.images, args.per_image, args.repeats)


if __name__ == "__main__":
    main()
