"""Competing internal proxies: reprojection error, BA-covariance position std, track length."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pycolmap
import pytest

from colmap_holdout.experiments import proxies
from colmap_holdout.experiments.proxies import model_proxies, position_stds


@pytest.fixture
def temple_model(temple_workspace: Path) -> pycolmap.Reconstruction:
    return pycolmap.Reconstruction(temple_workspace / "sparse" / "0")


def centres(reconstruction: pycolmap.Reconstruction) -> np.ndarray:
    return np.array([reconstruction.image(i).projection_center() for i in sorted(reconstruction.reg_image_ids())])


def test_temple_proxies_match_colmap_and_leave_the_model_alone(temple_model: pycolmap.Reconstruction) -> None:
    before = centres(temple_model)
    values = model_proxies(temple_model)
    assert values.reproj_error_px == pytest.approx(temple_model.compute_mean_reprojection_error())
    assert values.mean_track_length == pytest.approx(temple_model.compute_mean_track_length())
    assert values.n_registered == 19 and values.n_points3D == temple_model.num_points3D()
    assert 0.05 < values.reproj_error_px < 1.0  # a well-calibrated turntable capture
    assert values.ba_cov_reason is None and values.ba_cov_n_images == 19
    assert values.ba_cov_median_pos_std is not None and values.ba_cov_median_pos_std > 0
    assert values.ba_cov_median_pos_std_rel is not None and 1e-4 < values.ba_cov_median_pos_std_rel < 0.1
    assert np.array_equal(centres(temple_model), before)  # the covariance problem is built on a copy


def test_position_std_scales_with_the_model_and_its_ratio_does_not(temple_model: pycolmap.Reconstruction) -> None:
    stds, reason = position_stds(temple_model)
    scaled = pycolmap.Reconstruction(temple_model)
    scaled.transform(pycolmap.Sim3d(3.0, pycolmap.Rotation3d(), np.zeros(3)))
    scaled_stds, scaled_reason = position_stds(scaled)
    assert reason is None and scaled_reason is None and len(stds) == len(scaled_stds) == 19
    # Positions are in model units: three times the model, three times the standard deviation.
    assert np.median(scaled_stds) == pytest.approx(3.0 * np.median(stds), rel=1e-3)
    assert model_proxies(scaled).ba_cov_median_pos_std_rel == pytest.approx(
        model_proxies(temple_model).ba_cov_median_pos_std_rel, rel=1e-3)


def test_too_few_images_is_a_reason_not_a_crash(temple_model: pycolmap.Reconstruction) -> None:
    small = pycolmap.Reconstruction(temple_model)
    for image_id in sorted(small.reg_image_ids())[2:]:
        small.deregister_frame(small.image(image_id).frame_id)
    values = model_proxies(small)
    assert values.n_registered == 2 and values.ba_cov_median_pos_std is None
    assert values.ba_cov_reason is not None and "only 2 registered images" in values.ba_cov_reason


def test_covariance_failure_is_null_with_reason(temple_model: pycolmap.Reconstruction,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(proxies.pycolmap, "estimate_ba_covariance", lambda *args: None)
    values = model_proxies(temple_model)
    assert values.ba_cov_median_pos_std is None and "estimate_ba_covariance failed" in str(values.ba_cov_reason)
    assert values.reproj_error_px is not None  # the other proxies are unaffected

    def boom(*args: object) -> None:
        raise RuntimeError("Ceres exploded")

    monkeypatch.setattr(proxies.pycolmap, "estimate_ba_covariance", boom)
    values = model_proxies(temple_model)
    assert values.ba_cov_median_pos_std is None and "RuntimeError: Ceres exploded" in str(values.ba_cov_reason)


def test_a_model_without_points_has_no_point_proxies() -> None:
    empty = pycolmap.Reconstruction()
    values = model_proxies(empty)
    assert values.reproj_error_px is None and values.mean_track_length is None
    assert values.n_registered == 0 and values.ba_cov_median_pos_std is None
    assert values.to_dict()["ba_cov_reason"] is not None and not math.isnan(values.n_points3D)
