"""The survey figures' vectorised kernels equal the direct per-group / per-image computations exactly."""

from __future__ import annotations

import dataclasses

import numpy as np
import pycolmap
from scipy.spatial.transform import Rotation

from colmap_holdout.accuracy.survey_data.arrays import ModelArrays
from colmap_holdout.accuracy.survey_data.medians import group_medians
from colmap_holdout.accuracy.survey_data.orientation import chordal_mean, robust_bias, rotation_angles_deg
from colmap_holdout.accuracy.survey_data.per_image import (
    depths_and_reprojection_errors,
    per_image_medians,
    reprojection_errors,
)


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
    errors = reprojection_errors(arrays.cameras, arrays.camera_of[arrays.obs_image], in_camera, arrays.obs_xy)
    depths, fused = depths_and_reprojection_errors(arrays)  # block by block, the same numbers
    np.testing.assert_array_equal(depths, in_camera[:, 2])
    np.testing.assert_array_equal(fused, errors)
    median_depths, median_errors = per_image_medians(arrays)  # each block's medians on a second thread
    np.testing.assert_array_equal(median_depths, direct_medians(arrays.obs_image, depths, len(arrays.names)))
    np.testing.assert_array_equal(median_errors, direct_medians(arrays.obs_image, errors, len(arrays.names)))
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
    shuffled_depths, shuffled_errors = depths_and_reprojection_errors(unsorted)
    np.testing.assert_array_equal(shuffled_depths, depths[shuffled])
    np.testing.assert_array_equal(shuffled_errors, errors[shuffled])


def direct_bias(differences: np.ndarray, threshold_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """SPEC's robust bias, pair by pair in double precision: every D a candidate, most within, ties by summed angle."""
    angles = np.array([rotation_angles_deg(np.transpose(d)[None] @ differences) for d in differences])
    np.fill_diagonal(angles, 0.0)  # a D's angle to itself is 0 (not arccos's rounding)
    within = angles <= threshold_deg
    counts = within.sum(axis=1)
    tied = np.flatnonzero(counts == counts.max())
    best = tied[np.argmin(np.where(within[tied], angles[tied], 0.0).sum(axis=1))]
    return chordal_mean(differences[within[best]]), within[best]


def test_robust_bias_equals_every_pair_compared_directly() -> None:
    """The triangle-inequality shortcut changes no choice: tight, wide, split and random sets, several thresholds."""
    rng = np.random.default_rng(11)
    for trial in range(40):
        n = int(rng.integers(3, 400))
        spread = [0.5, 2.0, 5.0, 20.0, 180.0][trial % 5]
        rotvecs = rng.normal(0.0, np.radians(spread), (n, 3))
        if trial % 3 == 0:  # a run of images flown the other way
            rotvecs[: n // 4] += [0.0, 0.0, np.pi]
        differences = Rotation.from_rotvec(rotvecs).as_matrix()
        threshold = [1.0, 5.0, 10.0, 30.0][trial % 4]
        if trial % 4 == 3:  # one axis: there the triangle inequality is tight, a_i + a_j is the angle between
            angles = rng.uniform(-1.5, 1.5, n) * np.radians(threshold)
            differences = Rotation.from_rotvec(np.outer(angles, [0.3, -0.4, np.sqrt(0.75)])).as_matrix()
        bias, kept = robust_bias(differences, threshold)
        expected_bias, expected_kept = direct_bias(differences, threshold)
        assert np.array_equal(kept, expected_kept), trial
        np.testing.assert_allclose(bias, expected_bias, rtol=0, atol=1e-12)


def test_robust_bias_where_the_triangle_inequality_is_tight() -> None:
    """Two runs just beyond the threshold of each other on one axis, either side of the pivot: exactly SPEC's choice."""
    rng = np.random.default_rng(5)
    axis = np.array([0.3, -0.4, np.sqrt(0.75)])
    for threshold in (1.0, 10.0, 30.0):
        half = 0.505 * np.radians(threshold)  # the runs are 1.01 thresholds apart
        angles = np.concatenate([np.full(20, half), np.full(30, -half)]) + rng.normal(0, 1e-7, 50)
        differences = Rotation.from_rotvec(np.outer(angles, axis)).as_matrix()
        bias, kept = robust_bias(differences, threshold)
        expected_bias, expected_kept = direct_bias(differences, threshold)
        assert np.array_equal(kept, expected_kept) and kept.sum() == 30, threshold
        np.testing.assert_allclose(bias, expected_bias, rtol=0, atol=1e-12)
