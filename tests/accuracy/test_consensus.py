"""The consensus fit: known outliers on synthetic scenes, sigma by GNSS class, fail-closed cases, bad options."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import synthetic_reconstruction
from helpers import assert_one_line_error, run_cli
from test_align import FRAME, centres_by_name, true_metric, write_gnss_file

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.cameras.consensus import (
    CLASS_SIGMA_M,
    MAX_ROUNDS,
    ConsensusOptions,
    choose_sigma,
    consensus_fit,
)
from colmap_holdout.accuracy.gnss import GnssFix
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.findings.external import external_finding
from colmap_holdout.delivery.findings.finding import FAIL
from colmap_holdout.io.workspace import load_workspace

#: Per-axis GNSS noise of the synthetic scenes (metres) and the sigma given to the fit.
NOISE_M = 0.5
DISPLACEMENT_M = np.array([10_000.0, 0.0, 0.0])


def move_centre(reconstruction: pycolmap.Reconstruction, name: str, centre: np.ndarray) -> None:
    """Put one image's camera centre elsewhere, orientation kept (``t = -R C``)."""
    image = reconstruction.find_image_with_name(name)
    rotation = image.cam_from_world().rotation
    moved = pycolmap.Rigid3d(rotation, -rotation.matrix() @ centre)
    reconstruction.frame(image.frame_id).set_cam_from_world(image.camera_id, moved)


def scene(root: Path, num_images: int = 40, leverage: bool = False) -> tuple[Path, dict[str, np.ndarray], str]:
    """A synthetic model (optionally with one camera pushed 4x farther out: high leverage) and its GNSS.

    The GNSS positions are the known similarity of the camera centres plus N(0, NOISE_M) per
    axis (seeded). Returns the workspace, the GNSS ENU positions by name and the camera
    with the highest leverage (farthest from the centroid).
    """
    reconstruction = synthetic_reconstruction(num_images, 300)
    centres = centres_by_name(reconstruction)
    mean = np.mean(list(centres.values()), axis=0)
    far = max(sorted(centres), key=lambda n: float(np.linalg.norm(centres[n] - mean)))
    if leverage:
        move_centre(reconstruction, far, mean + 4.0 * (centres[far] - mean))
        centres = centres_by_name(reconstruction)
    (root / "sparse" / "0").mkdir(parents=True)
    reconstruction.write_binary(str(root / "sparse" / "0"))
    rng = np.random.default_rng(7)
    names = sorted(centres)
    noise = rng.normal(0.0, NOISE_M, size=(len(names), 3))
    enu = {n: true_metric(centres[n][None])[0] + noise[i] for i, n in enumerate(names)}
    return root, enu, far


def align_with(root: Path, gnss: Path, **options: float) -> dict:
    """align's summary with the GNSS file and sigma = NOISE_M (T = 2.5 m) unless given."""
    params = AlignParameters(
        ReferenceOptions(gnss_file=gnss, gnss_accuracy_m=options.get("sigma", NOISE_M),
                         inlier_threshold_m=options.get("threshold")))
    result = align_workspace(load_workspace(root), params)
    return {"summary": result.summary, "rows": {row["name"]: row for row in result.rows}}


def test_clean_scene_has_no_outlier(tmp_path: Path) -> None:
    root, enu, _ = scene(tmp_path / "ws")
    clean = align_with(root, write_gnss_file(tmp_path / "gnss.txt", enu))
    s = clean["summary"]
    assert s["n_outliers"] == 0 and s["outliers"] == [] and s["n_inliers"] == 40
    assert s["gnss_sigma_m"] == NOISE_M and s["inlier_threshold_m"] == 5 * NOISE_M
    assert s["gnss_sigma_from"] == "--gnss-accuracy" and s["consensus_stable"] and s["consensus_reason"] is None
    # every image is an inlier, so the consensus fit is the least-squares fit on every image
    assert s["consensus_rmse_m"] == pytest.approx(s["rmse_m"], rel=1e-9)
    assert 0.5 * np.sqrt(3) * 0.8 < s["consensus_rmse_m"] < 0.5 * np.sqrt(3) * 1.2  # the noise, in 3D
    assert not any(row["outlier"] for row in clean["rows"].values())
    assert s["sample_of"]["consensus_rmse_m"] == "in_sample" and s["sample_of"]["cv_rmse_m"] == "out_of_sample"


def test_one_camera_10_km_off_with_high_leverage(tmp_path: Path) -> None:
    """Least squares bends to the far camera; the consensus names it and keeps the clean RMSE within 5%."""
    root, enu, far = scene(tmp_path / "ws", leverage=True)
    clean = align_with(root, write_gnss_file(tmp_path / "clean.txt", enu))["summary"]
    assert clean["n_outliers"] == 0
    planted = dict(enu)
    planted[far] = enu[far] + DISPLACEMENT_M
    bad = align_with(root, write_gnss_file(tmp_path / "planted.txt", planted))
    s, rows = bad["summary"], bad["rows"]
    assert s["outliers"] == [far] and s["n_outliers"] == 1 and s["n_inliers"] == 39
    assert s["outlier_residuals_m"][0] == pytest.approx(10_000.0, rel=0.01)
    assert rows[far]["outlier"] is True and rows[far]["consensus_residual_m"] == pytest.approx(10_000.0, rel=0.01)
    assert s["consensus_rmse_m"] == pytest.approx(clean["consensus_rmse_m"], rel=0.05)
    # the paper's least-squares fit bends to the far camera (its own residual is 6.3 km of the 10 km),
    # and every other camera looks hundreds of metres wrong
    others = [rows[n]["residual_full_fit_m"] for n in rows if n != far]
    assert float(np.median(others)) > 500.0 and rows[far]["residual_full_fit_m"] < 0.7 * 10_000.0
    assert s["rmse_m"] > 1000.0


def test_three_displaced_cameras_out_of_40(tmp_path: Path) -> None:
    root, enu, _ = scene(tmp_path / "ws")
    names = sorted(enu)
    displaced = {names[3]: [0.0, 0.0, 40.0], names[17]: [-200.0, 150.0, 0.0], names[31]: [10_000.0, 0.0, 0.0]}
    planted = {n: enu[n] + np.array(displaced.get(n, [0.0, 0.0, 0.0])) for n in names}
    s = align_with(root, write_gnss_file(tmp_path / "gnss.txt", planted))["summary"]
    assert s["outliers"] == [names[31], names[17], names[3]]  # exactly those three, worst first
    assert s["n_outliers"] == 3 and s["n_inliers"] == 37
    assert s["outlier_residuals_m"] == sorted(s["outlier_residuals_m"], reverse=True)
    assert s["outlier_residuals_m"][2] == pytest.approx(40.0, abs=3.0)


def test_sigma_by_gnss_class_and_options() -> None:
    def fix(rtk_flag: int | None = None, std: tuple[float | None, ...] | None = None) -> GnssFix:
        return GnssFix("x.jpg", 0.0, 0.0, 0.0, "exif", rtk_flag=rtk_flag, std_m=std)  # type: ignore[arg-type]
    fixes = [fix(50), fix(50), fix(50, (0.01, 0.02, 0.03)), fix(34), fix()]
    sigma = choose_sigma(fixes, ConsensusOptions())
    # per image: 0.05, 0.05, 0.03 (its largest RTK std), 0.5, 5 -> median 0.05
    assert sigma.sigma_m == CLASS_SIGMA_M["rtk_fixed"] == 0.05 and sigma.threshold_m == pytest.approx(0.25)
    assert sigma.classes == {"rtk_std": 1, "rtk_fixed": 2, "rtk_float": 1, "consumer_or_unknown": 1}
    assert "median over 5 images" in sigma.sigma_from
    assert choose_sigma([fix(), fix(), fix(34)], ConsensusOptions()).sigma_m == 5.0
    assert choose_sigma([fix(None, (0.02, None, 0.04))] * 3, ConsensusOptions()).sigma_m == 0.04
    given = choose_sigma(fixes, ConsensusOptions(gnss_accuracy_m=2.0))
    assert (given.sigma_m, given.threshold_m, given.sigma_from) == (2.0, 10.0, "--gnss-accuracy")
    both = choose_sigma(fixes, ConsensusOptions(gnss_accuracy_m=2.0, inlier_threshold_m=3.0))
    assert (both.sigma_m, both.threshold_m, both.threshold_from) == (2.0, 3.0, "--inlier-threshold")


def test_no_consensus_fails_closed(tmp_path: Path) -> None:
    """GNSS unrelated to the cameras: fewer than 3 agree, so no consensus figure, and check FAILs."""
    rng = np.random.default_rng(3)
    source = rng.normal(size=(12, 3))
    unrelated = consensus_fit(source, rng.normal(scale=100.0, size=(12, 3)), 0.01, 42)
    assert unrelated.similarity is None and unrelated.reason and unrelated.stats.rmse is None
    assert not unrelated.inliers.any()
    assert consensus_fit(source[:2], source[:2], 1.0, 42).reason.startswith("2 images with GNSS")  # type: ignore[union-attr]
    exact = consensus_fit(source, true_metric(source), 0.01, 42)
    assert exact.similarity is not None and exact.inliers.all() and exact.rounds == 1 and exact.rounds <= MAX_ROUNDS

    root, enu, _ = scene(tmp_path / "ws", num_images=20)
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: rng.normal(scale=500.0, size=3) for n in enu})
    result = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_file=gnss, inlier_threshold_m=0.01)))
    s = result.summary
    assert s["consensus_reason"] and s["consensus_rmse_m"] is None and s["cv_rmse_m"] is None
    assert s["n_inliers"] is None and s["n_outliers"] is None and s["survey_consensus"] is None
    assert all(row["outlier"] is None and row["cv_residual_m"] is None for row in result.rows)
    finding = external_finding(result, tolerance_m=1e6)
    assert finding.verdict == FAIL and "no consensus" in finding.headline and "never a pass" in finding.headline


def test_survey_statistics_of_the_cameras(tmp_path: Path) -> None:
    root, enu, _ = scene(tmp_path / "ws")
    s = align_with(root, write_gnss_file(tmp_path / "gnss.txt", enu))["summary"]
    consensus, cv = s["survey_consensus"], s["survey_cv"]
    assert consensus["n"] == 40 and cv["n"] == 40
    assert consensus["rmse_3d"] == pytest.approx(s["consensus_rmse_m"], rel=1e-12)
    assert cv["rmse_3d"] == pytest.approx(s["cv_rmse_m"], rel=1e-12)
    assert cv["rmse_h"] == pytest.approx(s["cv_rmse_h_m"], rel=1e-12)
    assert s["sample_of"]["survey_consensus"] == "in_sample" and s["sample_of"]["survey_cv"] == "out_of_sample"


def test_cli_reads_outliers_first(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, enu, far = scene(tmp_path / "ws", leverage=True)
    planted = dict(enu)
    planted[far] = enu[far] + DISPLACEMENT_M
    gnss = write_gnss_file(tmp_path / "gnss.txt", planted)
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--gnss-accuracy", "0.5", "--json", "-")
    assert run.code == 0, run.stderr
    assert run.json()["parameters"]["gnss_accuracy_m"] == 0.5
    panel = " ".join(run.stderr.replace("│", " ").split())
    assert "EXTERNAL CHECK: 1 image(s) disagree with their GNSS" in panel
    assert panel.index(f"1 outlier(s) beyond 2.5 m under the consensus fit: {far}") < panel.index("consensus fit (")
    assert "cross-validation (10 folds): out-of-sample RMSE" in panel and "over 39 images" in panel
    assert "the camera or its GNSS tag is wrong" in panel and "in-sample RMSE" in panel


@pytest.mark.parametrize("command", ["align", "check", "report"])
@pytest.mark.parametrize(("option", "value"), [("--gnss-accuracy", "0"), ("--gnss-accuracy", "-1"),
                                               ("--gnss-accuracy", "nan"), ("--inlier-threshold", "inf"),
                                               ("--inlier-threshold", "ten")])
def test_bad_option_values_are_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str,
                                        option: str, value: str) -> None:
    root, enu, _ = scene(tmp_path / "ws", num_images=6)
    gnss = write_gnss_file(tmp_path / "gnss.txt", enu, FRAME)
    run = run_cli(capsys, command, root, "--gnss", gnss, option, value)
    assert_one_line_error(run)
    assert option in run.stderr and "metres" in run.stderr
    assert sorted(p.name for p in root.iterdir()) == ["sparse"]  # nothing written
