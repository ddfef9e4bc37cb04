"""K-fold cross-validation of the consensus fit against a hand-written leave-fold-out loop."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from test_align import write_gnss_file
from test_check import SAMPLE_CV_RMSE_M
from test_consensus import DISPLACEMENT_M, NOISE_M, scene
from tolerance import assert_same_data

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.cameras.crossval import cross_validate, fold_of
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.reference import PosedImages
from colmap_holdout.accuracy.sim3 import fit_similarity
from colmap_holdout.io.workspace import load_workspace


def hand_folds(names: list[str], seed: int) -> dict[str, int]:
    """Rank by sha256(f"{seed}:{name}"), fold = rank mod min(10, n)."""
    ordered = sorted(names, key=lambda n: hashlib.sha256(f"{seed}:{n}".encode()).hexdigest())
    k = min(10, len(names))
    return {name: rank % k for rank, name in enumerate(ordered)}


def hand_cv(centres: np.ndarray, enu: np.ndarray, names: list[str], seed: int,
            excluded: frozenset[str] = frozenset()) -> np.ndarray:
    """Leave each fold out, fit least squares on the rest (minus the known outliers), measure the fold."""
    folds = hand_folds(names, seed)
    residuals = np.empty(len(names))
    for fold in set(folds.values()):
        train = [i for i, n in enumerate(names) if folds[n] != fold and n not in excluded]
        similarity = fit_similarity(centres[train], enu[train])
        for i, n in enumerate(names):
            if folds[n] == fold:
                residuals[i] = float(np.linalg.norm(similarity.apply(centres[i][None])[0] - enu[i]))
    return residuals


def fitted_arrays(root: Path, gnss: Path) -> tuple[np.ndarray, np.ndarray, list[str], dict]:
    """The camera centres, the ENU positions in align's own frame, the names and align's rows."""
    result = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_file=gnss, gnss_accuracy_m=NOISE_M)))
    rows = [row for row in result.rows if row["enu_m"] is not None]
    names = [row["name"] for row in rows]
    centres = PosedImages.of(load_workspace(root).reconstruction, names).centres
    return centres, np.array([row["enu_m"] for row in rows]), names, {"summary": result.summary, "rows": rows}


@pytest.mark.parametrize("planted", [False, True])
def test_cv_residuals_equal_a_hand_written_loop(tmp_path: Path, planted: bool) -> None:
    root, enu, far = scene(tmp_path / "ws", num_images=37, leverage=planted)
    if planted:
        enu[far] = enu[far] + DISPLACEMENT_M
    gnss = write_gnss_file(tmp_path / "gnss.txt", enu)
    centres, positions, names, result = fitted_arrays(root, gnss)
    expected = hand_cv(centres, positions, names, 42, frozenset({far}) if planted else frozenset())
    got = np.array([row["cv_residual_m"] for row in result["rows"]])
    assert np.allclose(got, expected, rtol=1e-9, atol=1e-9)
    assert [row["cv_fold"] for row in result["rows"]] == [hand_folds(names, 42)[n] for n in names]
    s = result["summary"]
    assert s["cv_folds"] == 10 and s["n_cv_all"] == 37
    inliers = np.array([not row["outlier"] for row in result["rows"]])
    assert s["n_cv"] == int(inliers.sum()) == (36 if planted else 37)
    assert s["cv_rmse_m"] == pytest.approx(float(np.sqrt(np.mean(expected[inliers] ** 2))), rel=1e-9)
    assert s["cv_rmse_all_m"] == pytest.approx(float(np.sqrt(np.mean(expected ** 2))), rel=1e-9)
    assert s["cv_max_m"] == pytest.approx(float(expected[inliers].max()), rel=1e-9)
    if planted:  # out of sample, the misplaced camera shows its full 10 km
        assert got[names.index(far)] == pytest.approx(10_000.0, rel=0.01)
    assert s["cv_rmse_m"] > s["consensus_rmse_m"]  # out-of-sample is worse than in-sample


def test_folds_are_k_equal_parts_by_hash() -> None:
    names = [f"img_{i:03d}.jpg" for i in range(25)]
    folds = fold_of(names, 7)
    assert list(folds) == [hand_folds(names, 7)[n] for n in names]
    assert sorted(np.bincount(folds)) == [2] * 5 + [3] * 5
    assert sorted(fold_of(names[:6], 7)) == list(range(6))  # K = n below 10: leave one out
    assert list(fold_of(names, 8)) != list(folds)  # the seed changes the folds


def test_too_few_images_for_cv_gives_no_figure() -> None:
    rng = np.random.default_rng(0)
    source = rng.normal(size=(3, 3))
    cv = cross_validate(source, 3.0 * source, ["a", "b", "c"], 2.0, 42)  # each fold trains on 2 images
    assert cv.vectors is None and cv.reason and "fold 1 of 3" in cv.reason


def test_cv_on_the_sample_is_out_of_sample_for_every_image() -> None:
    from colmap_holdout.sample import sample_workspace
    result = align_workspace(load_workspace(sample_workspace()), AlignParameters())
    s = result.summary
    assert s["n_cv"] == s["n_cv_all"] == s["n_common"] == 18 and s["cv_folds"] == 10
    assert all(isinstance(row["cv_residual_m"], float) for row in result.rows)
    assert_same_data(s["cv_rmse_m"], SAMPLE_CV_RMSE_M, "cv_rmse_m")
    assert s["consensus_rmse_m"] == pytest.approx(s["rmse_m"], rel=1e-12)  # no outlier: the same fit
    assert s["gnss_sigma_m"] == 5.0 and s["inlier_threshold_m"] == 25.0  # consumer GPS
    assert s["gnss_classes"]["consumer_or_unknown"] == 18
