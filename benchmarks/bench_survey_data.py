#!/usr/bin/env python3
"""The survey quality report's figures on synthetic nadir blocks: the overlap grid, and GSD + tie points + orientation.

    python benchmarks/bench_survey_data.py [--grid-images 1000] [--images 3000] [--per-image 300] [--repeats 30]

Each block is a lawnmower of nadir cameras (SIMPLE_RADIAL, 4000 x 3000 px, f = 3000 px,
k = 0.01) 100 m above flat ground, flight lines 40 m apart, images 30 m apart, with ground
points spread over the block. Best of N:

- ``overlap grid``: :func:`overlap_grid` at the default cell side (100 GSD, or 1/200 of the
  block's longer side), for ``--grid-images`` images;
- ``gsd + tie points + orientation``: what align computes from the model's arrays:
  :func:`image_figures` (each observation's depth and reprojection error, block by block
  of images, and their medians per image, :func:`per_image_medians`) and the orientation against the
  record (:func:`model_rotations`, :func:`recorded_rotations`, :func:`orientation_against_record`,
  2-degree gimbal noise), for ``--images`` images. The block is tilted 2 degrees off nadir;
  its ground points are shared by every image that sees them (about 8 per point), about
  ``--per-image`` per image, image after image as COLMAP stores them. The images' XMP is
  not read. Then what numpy and pycolmap themselves cost at that size (one pass, one sort,
  one projection, the n x n pair product), and, outside the target, what align spends
  getting those arrays from the loaded model (:func:`load_tables` + :func:`model_arrays`),
  with the block written as a COLMAP binary model.

Targets: the overlap grid <= 1 s at 1000 images; the three together <= 50 ms at 3000 images
(best and median of the runs; each run gets a fresh copy of the arrays).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import struct
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pycolmap
from bench_surface import best
from scipy.spatial.transform import Rotation

from colmap_holdout.accuracy.survey_data.arrays import ModelArrays, model_arrays
from colmap_holdout.accuracy.survey_data.fields import image_figures
from colmap_holdout.accuracy.survey_data.orientation import (
    NED_FROM_ENU,
    model_rotations,
    orientation_against_record,
    recorded_rotations,
)
from colmap_holdout.accuracy.survey_data.overlap import overlap_grid
from colmap_holdout.accuracy.survey_data.per_image import depths_and_reprojection_errors, per_image_medians
from colmap_holdout.io.observations import load_tables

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


def synthetic_arrays(n_images: int, per_image: int, seed: int = 0) -> tuple[ModelArrays, np.ndarray]:
    """Model arrays of a tilted nadir block whose ground points are shared by every image that sees them.

    The points are spread so that an image sees ``per_image`` of them on average; each image
    observes every point inside 90% of its footprint, image after image as COLMAP stores them.
    The cameras are tilted off nadir by 2 degrees (yaw, pitch, roll); those attitudes are returned too.
    """
    rng = np.random.default_rng(seed)
    centres = lawnmower(n_images)
    attitudes = np.column_stack([np.zeros(n_images), np.full(n_images, -90.0), np.zeros(n_images)])
    attitudes += rng.normal(0.0, 2.0, (n_images, 3))
    rotations = np.transpose(NED_FROM_ENU @ recorded_rotations(attitudes), (0, 2, 1))  # cam_from_enu
    translations = -np.einsum("nij,nj->ni", rotations, centres)
    half = np.array([2000.0, 1500.0]) / 3000.0 * ALTITUDE_M * 0.9
    low, high = centres[:, :2].min(axis=0) - half, centres[:, :2].max(axis=0) + half
    n_points = round(per_image * np.prod(high - low) / np.prod(2 * half))
    ground = rng.uniform(low, high, size=(n_points, 2))
    ground = ground[np.argsort(ground[:, 0])]
    points = np.column_stack([ground, rng.normal(0, 0.5, n_points)])
    seen = []
    for centre in centres:
        begin, end = np.searchsorted(ground[:, 0], [centre[0] - half[0], centre[0] + half[0]])
        rows = begin + np.flatnonzero(np.abs(ground[begin:end, 1] - centre[1]) <= half[1])
        seen.append(rows)
    obs_image = np.repeat(np.arange(n_images), [len(rows) for rows in seen])
    seen_points, obs_point = np.unique(np.concatenate(seen), return_inverse=True)  # a model holds no unseen point
    points = points[seen_points]
    cam = camera()
    in_camera = np.einsum("nij,nj->ni", rotations[obs_image], points[obs_point]) + translations[obs_image]
    xy = np.asarray(cam.img_from_cam(in_camera), dtype=np.float64) + rng.normal(0, 0.5, (len(obs_image), 2))
    return ModelArrays([f"img{i:05d}.jpg" for i in range(n_images)], [cam], np.zeros(n_images, dtype=np.int64),
                       rotations, translations, np.full(n_images, 3000.0), points, obs_image, obs_point,
                       xy), attitudes


def write_model(arrays: ModelArrays, path: Path) -> None:
    """The arrays as a COLMAP binary model (cameras.bin, images.bin, points3D.bin; ids from 1)."""
    cam = arrays.cameras[0]
    path.mkdir(parents=True, exist_ok=True)
    (path / "cameras.bin").write_bytes(struct.pack("<QIiQQ", 1, 1, 2, cam.width, cam.height)
                                       + np.asarray(cam.params, dtype="<f8").tobytes())
    quaternions = Rotation.from_matrix(arrays.rotations).as_quat()[:, [3, 0, 1, 2]]  # w, x, y, z
    counts = np.bincount(arrays.obs_image, minlength=len(arrays.names))
    starts = np.concatenate([[0], np.cumsum(counts)])
    observation = np.zeros(len(arrays.obs_image), dtype=[("xy", "<f8", 2), ("point", "<u8")])
    observation["xy"], observation["point"] = arrays.obs_xy, arrays.obs_point + 1
    chunks = [struct.pack("<Q", len(arrays.names))]
    for i, name in enumerate(arrays.names):
        chunks.append(struct.pack("<I4d3dI", i + 1, *quaternions[i], *arrays.translations[i], 1)
                      + name.encode() + b"\0" + struct.pack("<Q", counts[i]))
        chunks.append(observation[starts[i]:starts[i + 1]].tobytes())
    (path / "images.bin").write_bytes(b"".join(chunks))
    by_point = np.argsort(arrays.obs_point, kind="stable")
    element = np.zeros(len(by_point), dtype=[("image", "<u4"), ("index", "<u4")])
    element["image"] = arrays.obs_image[by_point] + 1
    element["index"] = (np.arange(len(arrays.obs_image)) - starts[arrays.obs_image])[by_point]
    lengths = np.bincount(arrays.obs_point, minlength=len(arrays.points))
    bounds = np.concatenate([[0], np.cumsum(lengths)])
    chunks = [struct.pack("<Q", len(arrays.points))]
    for k, xyz in enumerate(arrays.points.tolist()):
        chunks.append(struct.pack("<Q3d3BdQ", k + 1, *xyz, 128, 128, 128, 0.5, lengths[k])
                      + element[bounds[k]:bounds[k + 1]].tobytes())
    (path / "points3D.bin").write_bytes(b"".join(chunks))


def bench_extraction(arrays: ModelArrays, repeats: int) -> None:
    """What align spends turning the loaded model into those arrays (the model's files decoded directly)."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder)
        write_model(arrays, path)
        reconstruction = pycolmap.Reconstruction(str(path))
        seconds = best(lambda: model_arrays(reconstruction, *load_tables(reconstruction, path)), repeats)
        extracted = model_arrays(reconstruction, *load_tables(reconstruction, path))
    same = np.array_equal(extracted.obs_point, arrays.obs_point) and np.allclose(extracted.rotations, arrays.rotations)
    print(f"their extraction from a {len(arrays.names)}-image binary model (load_tables + model_arrays): "
          f"{seconds * 1e3:.1f} ms (not in the target; arrays {'equal' if same else 'DIFFER'})")


def numpy_floor(arrays: ModelArrays, repeats: int) -> str:
    """What numpy and pycolmap themselves cost at this size: one pass, one sort, one projection, the pair products."""
    depths = arrays.camera_points()
    out = np.empty(len(depths))
    flat = np.random.default_rng(2).normal(size=(len(arrays.names), 9)).astype(np.float32)
    costs = {"one multiply over the observations": lambda: np.multiply(depths[:, 2], 2.0, out=out),
             "one sort of them": lambda: np.sort(depths[:, 2]),
             "img_from_cam of them": lambda: arrays.cameras[0].img_from_cam(depths),
             "the images' n x n float32 pair products": lambda: flat @ flat.T}
    return ", ".join(f"{name} {best(cost, repeats) * 1e3:.1f} ms" for name, cost in costs.items())


def timed(function: Callable[[], object]) -> float:
    """Seconds one call takes."""
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def bench_figures(n_images: int, per_image: int, repeats: int) -> None:
    """GSD, tie points and orientation as align computes them, from the model's arrays."""
    arrays, attitudes = synthetic_arrays(n_images, per_image)

    def fresh() -> ModelArrays:  # a new instance each run, so that its grouping by image is computed each time
        return dataclasses.replace(arrays)

    records = attitudes + np.random.default_rng(1).normal(0.0, 2.0, attitudes.shape)  # 2-degree gimbal noise
    times = [float(i) for i in range(n_images)]

    def orientation() -> None:  # align's orientation_fields after reading the record
        orientation_against_record(arrays.names, model_rotations(arrays.rotations, np.eye(3)),
                                   recorded_rotations(records), 10.0, times)

    def run() -> None:
        image_figures(fresh(), 1.0)
        orientation()

    parts = {"per-image medians of the depths and reprojection errors": lambda: per_image_medians(fresh()),
             "of which the depths and errors alone": lambda: depths_and_reprojection_errors(fresh()),
             "orientation": orientation}
    detail = ", ".join(f"{name} {best(part, repeats) * 1e3:.1f} ms" for name, part in parts.items())
    counts = np.bincount(arrays.obs_image)
    seconds = sorted(timed(run) for _ in range(repeats))
    print(f"gsd + tie points + orientation, {n_images} images x {counts.mean():.0f} observations "
          f"({counts.min()}-{counts.max()}; {len(arrays.obs_image)} in all, {len(arrays.points)} points, "
          f"mean track {len(arrays.obs_image) / len(arrays.points):.1f}): best {seconds[0] * 1e3:.1f} ms, median "
          f"{float(np.median(seconds)) * 1e3:.1f} ms of {repeats} (target <= 50 ms; best of each part: {detail})")
    print(f"numpy's own cost at this size: {numpy_floor(arrays, repeats)}")
    bench_extraction(arrays, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid-images", type=int, default=1000)
    parser.add_argument("--images", type=int, default=3000)
    parser.add_argument("--per-image", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    bench_grid(args.grid_images, args.repeats)
    bench_figures(args.images, args.per_image, args.repeats)


if __name__ == "__main__":
    main()
