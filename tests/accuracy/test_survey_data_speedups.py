"""The survey figures' vectorised kernels equal the direct per-group / per-image computations exactly."""

from __future__ import annotations

import dataclasses

import numpy as np
import pycolmap

from colmap_holdout.accuracy.survey_data.arrays import ModelArrays
from colmap_holdout.accuracy.survey_data.medians import group_medians
from colmap_holdout.accuracy.survey_data.tie_points import reprojection_errors


def direct_medians(groups: np.ndarray, values: np.ndarray, n_groups: int) -> np.ndarray:
    keep = np.isfinite(values)
    return np.array([np.median(values[keep & (groups == g)]) if np.any(keep & (groups == g)) else np.nan
                     for g in range(n_groups)])


def test_group_medians_equal_np_median_per_group_exactly() -> None:
    rng = np.random.default_rng(7)
    for trial in range(60):
        n_groups = int(rng.integers(1, 30))
        sizes = rng.integers(0, 200, n_groups) * (rng.random(n_groups) > 0.1)  # some groups empty
        groups = np.repeat(np.arange(n_groups), sizes)
        if trial % 2:
            groups = rng.permutation(groups)  # unsorted groups (the overlap grid's cells)
        values = rng.normal(50.0, 10.0 ** rng.uniform(-4, 3), len(groups))
        if trial % 3 == 0 and len(values):
            values[rng.integers(0, len(values), 4)] = [np.nan, np.inf, -np.inf, np.nan]
        if trial % 4 == 0:
            values = np.round(values)  # ties
        got = group_medians(groups, values, n_groups)
        assert np.array_equal(got, direct_medians(groups, values, n_groups), equal_nan=True), trial


def synthetic_arrays(n_images: int, seed: int) -> ModelArrays:
    """Random rotations and points, two cameras, observations image after image."""
    rng = np.random.default_rng(seed)
    quaternions = rng.normal(size=(n_images, 4))
    rotations = np.array([pycolmap.Rotation3d(q / np.linalg.norm(q)).matrix() for q in quaternions])
    translations = rng.normal(0, 1, (n_images, 3)) + [0.0, 0.0, 20.0]
    counts = rng.integers(0, 150, n_images)
    obs_image = np.repeat(np.arange(n_images), counts)
    points = rng.normal(0, 5, (400, 3))
    obs_point = rng.integers(0, len(points), len(obs_image))
    cameras = [pycolmap.Camera(model="SIMPLE_RADIAL", width=4000, height=3000, params=[3000.0, 2000.0, 1500.0, k],
                               camera_id=i + 1) for i, k in enumerate((0.01, -0.05))]
    camera_of = rng.integers(0, 2, n_images)
    xy = rng.uniform(0, 3000, (len(obs_image), 2))
    return ModelArrays([f"{i}.jpg" for i in range(n_images)], cameras, camera_of, rotations, translations,
                       np.full(n_images, 3000.0), points, obs_image, obs_point, xy)


def test_camera_points_and_reprojection_equal_the_per_observation_computation() -> None:
    arrays = synthetic_arrays(150, seed=3)  # more than one block of images
    in_camera = arrays.camera_points()
    direct = np.array([arrays.rotations[i] @ arrays.points[p] + arrays.translations[i]
                       for i, p in zip(arrays.obs_image, arrays.obs_point, strict=True)])
    np.testing.assert_allclose(in_camera, direct, rtol=0, atol=1e-12)
    errors = reprojection_errors(arrays, in_camera)
    for k in range(0, len(errors), 97):
        camera = arrays.cameras[arrays.camera_of[arrays.obs_image[k]]]
        projected = camera.img_from_cam(direct[k])
        if projected is None:
            assert np.isnan(errors[k])
        else:
            assert abs(errors[k] - np.linalg.norm(projected - arrays.obs_xy[k])) < 1e-9
    shuffled = np.random.default_rng(0).permutation(len(arrays.obs_image))
    unsorted = dataclasses.replace(arrays, obs_image=arrays.obs_image[shuffled], obs_point=arrays.obs_point[shuffled],
                                   obs_xy=arrays.obs_xy[shuffled])
    np.testing.assert_array_equal(unsorted.camera_points(), in_camera[shuffled])
