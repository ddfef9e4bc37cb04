"""The camera GNSS in the depth profile: the sample at two GNSS accuracies, nadir scenes at one and two altitudes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from nadir_scene import build_nadir_scene

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.points.depth import FOCAL_TOLERANCE_CAP
from colmap_holdout.accuracy.points.depth_gnss import GnssWidth, combined_tolerance
from colmap_holdout.delivery.findings.depth_rules import gnss_places_focal_elsewhere, profile_fixes_depth
from colmap_holdout.delivery.findings.finding import FAIL, PASS, UNVERIFIED
from colmap_holdout.delivery.findings.points import points_finding
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

#: Enough ground points that the model's own error (image noise through the flat ground's tilt-position
#: trade) stays below the 5 cm GNSS: with 300, one altitude's GNSS width falls to 0.14-0.27 (see the report).
POINTS = 1500


def test_sample_with_the_residual_rms_as_sigma_fixes_the_depth_to_2_8_m() -> None:
    """``--gnss-accuracy 0.435`` (the consensus RMS): the issue's figures from the definition."""
    params = AlignParameters(ReferenceOptions(gnss_accuracy_m=0.435))
    s = align_workspace(load_workspace(sample_workspace()), params).summary
    assert s["depth_gnss_sigma_m"] == 0.435 and s["depth_gnss_n"] == 18
    assert s["focal_tolerance_gnss"] == pytest.approx(0.081, rel=0.15)
    # 0.081, 0.155, 0.072 and 0.988: golden regression values of the bundle adjustments; the relations below
    # are derived (the combined tolerance, and the width's closed form over the runs' GNSS RMSE).
    assert s["focal_tolerance_images"] == pytest.approx(0.155, rel=0.05)
    assert s["focal_tolerance"] == pytest.approx(0.072, rel=0.15)
    assert s["focal_tolerance"] == pytest.approx((s["focal_tolerance_images"] ** -2
                                                  + s["focal_tolerance_gnss"] ** -2) ** -0.5, rel=1e-12)
    runs = [s["depth_refit_run"], *s["depth_runs"]]
    c, b, _ = np.polyfit([run["factor"] - 1 for run in runs], [run["gnss_rmse_m"] ** 2 for run in runs], 2)
    assert s["focal_tolerance_gnss"] == pytest.approx((4 * 0.435 ** 2 / (18 * c)) ** 0.5, rel=1e-9)
    assert s["focal_gnss_optimum"] == pytest.approx(1 - b / (2 * c), rel=1e-9)
    assert s["focal_gnss_optimum"] == pytest.approx(0.988, abs=0.003)
    assert s["depth_uncertainty_m"] == pytest.approx(2.8, abs=0.2)
    runs = [s["depth_refit_run"], *s["depth_runs"]]
    assert [run["factor"] for run in runs] == [1.0, 0.9, 1.1]
    assert [run["gnss_rmse_m"] for run in runs] == pytest.approx([0.435, 0.488, 0.517], abs=0.003)
    finding = points_finding(s, 1.0)
    assert finding.verdict == UNVERIFIED and "the camera GNSS to +-3." in finding.headline


def test_width_formula_and_no_constraint() -> None:
    """The sample's three GNSS RMSEs (rounded): the quadratic through them, and its width and optimum, by hand."""
    rmse = {1.0: 0.435, 0.9: 0.488, 1.1: 0.517}
    y0, y_low, y_high = (rmse[k] ** 2 for k in (1.0, 0.9, 1.1))
    b = (y_high - y_low) / 0.2  # the quadratic through k - 1 = -0.1, 0, 0.1
    c = (y_high + y_low - 2 * y0) / (2 * 0.1 ** 2)
    width = GnssWidth.fit(rmse, 5.0, 18)
    assert width is not None and (width.a, width.b, width.c) == pytest.approx((y0, b, c), rel=1e-9)  # c = 6.35
    raw = (4 * 5.0 ** 2 / (18 * c)) ** 0.5  # a chi-square of 4 over 18 cameras at sigma 5 m: 0.935
    assert width.raw_tolerance() == pytest.approx(raw, rel=1e-9) and width.tolerance() is None  # beyond 0.2
    assert width.optimum() == pytest.approx(1 - b / (2 * c), rel=1e-9) and width.extrapolated() is False  # 0.988
    concave = GnssWidth.fit({1.0: 0.5, 0.9: 0.4, 1.1: 0.4}, 0.05, 18)
    assert concave is not None and concave.tolerance() is None and concave.optimum() is None
    assert GnssWidth.fit({1.0: 0.5, 0.9: None, 1.1: 0.4}, 0.05, 18) is None  # a failed fit: no GNSS part
    assert combined_tolerance((None, None), FOCAL_TOLERANCE_CAP) == FOCAL_TOLERANCE_CAP
    assert combined_tolerance((0.3, None), FOCAL_TOLERANCE_CAP) == FOCAL_TOLERANCE_CAP  # capped after combining
    assert combined_tolerance((0.1, 0.1), FOCAL_TOLERANCE_CAP) == pytest.approx(0.1 / 2 ** 0.5)


def rtk_scene(tmp_path: Path, altitudes: tuple[float, ...], focal_factor: float,
              inlier_threshold_m: float | None = None) -> dict[str, Any]:
    """A nadir scene with 5 cm GNSS, aligned with sigma 0.05 m (RTK), and its 3D-points finding at 1 m."""
    scene = build_nadir_scene(tmp_path / "ws", altitudes, focal_factor, num_points=POINTS, gnss_noise_m=0.05)
    params = AlignParameters(ReferenceOptions(gnss_source="file", gnss_file=scene.gnss_file, gnss_accuracy_m=0.05,
                                              inlier_threshold_m=inlier_threshold_m))
    return align_workspace(load_workspace(scene.root), params).summary


def test_two_altitudes_with_the_focal_length_right_pass_at_1_m(tmp_path: Path) -> None:
    s = rtk_scene(tmp_path, (50.0, 75.0), 1.0)
    assert s["n_inliers"] == 32 and s["focal_tolerance_images"] is None  # the images alone: unbounded
    assert s["focal_tolerance_gnss"] < 0.02 and s["focal_tolerance"] == s["focal_tolerance_gnss"]
    # The optimum sits at 1.003, beyond 1.5 x its 0.0018 width (the model's own error from the image noise is
    # not in sigma), but only 0.1 m of depth: the offset's metre tolerance keeps it from failing.
    assert s["focal_gnss_optimum"] == pytest.approx(1.0, abs=0.01)
    assert s["depth_uncertainty_m"] < 0.2 and abs(s["depth_offset_gnss_m"]) < 0.3
    finding = points_finding(s, 1.0)
    assert finding.verdict == PASS, finding.headline
    assert "the images fix the depth scale not at all, the camera GNSS to +-0.0" in finding.headline


def test_two_altitudes_with_the_focal_length_15_percent_off_fail_where_the_width_alone_passes(
        tmp_path: Path) -> None:
    """All 32 cameras in the fits (T = 5 m): the GNSS optimum sits near 1 / 1.15, the points metres too deep.

    With the default T = 5 sigma = 0.25 m the second altitude's cameras are consensus outliers
    (external accuracy FAILs naming them), and the GNSS part then sees one altitude only.
    """
    s = rtk_scene(tmp_path, (50.0, 75.0), 1.15, inlier_threshold_m=5.0)
    assert s["n_inliers"] == 32 and s["focal_tolerance_gnss"] < 0.02
    assert s["focal_gnss_optimum"] == pytest.approx(0.85, abs=0.03) and s["focal_gnss_optimum_extrapolated"]
    assert s["depth_offset_gnss_m"] < -4.0  # the delivered points sit too deep
    assert s["depth_uncertainty_m"] < 0.2  # judged by the width alone: a PASS at 1 m
    assert not profile_fixes_depth(s, 1.0)  # the offset counts where the camera GNSS constrains
    assert gnss_places_focal_elsewhere(s, 1.0)
    finding = points_finding(s, 1.0)
    assert finding.verdict == FAIL
    assert f"the camera GNSS puts the focal length at k = {s['focal_gnss_optimum']:.2f} of the model's" \
        in finding.headline
    assert f"its points sit about {abs(s['depth_offset_gnss_m']):.1f} m too deep" in finding.headline


def test_one_altitude_gives_the_camera_gnss_no_constraint(tmp_path: Path) -> None:
    s = rtk_scene(tmp_path, (50.0,), 1.0)
    assert s["n_inliers"] == 16 and s["focal_tolerance_gnss"] is None  # c is noise: its width is beyond 0.2
    assert s["focal_tolerance"] == FOCAL_TOLERANCE_CAP
    finding = points_finding(s, 1.0)
    assert finding.verdict == UNVERIFIED
    assert "the camera GNSS not at all" in finding.headline and "second flight altitude" in finding.headline
