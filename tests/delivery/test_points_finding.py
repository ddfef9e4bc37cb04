"""The "3D points" finding: a pure function of the align summary (hand-made summaries, then the sample)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from helpers import run_cli

from colmap_holdout.delivery.findings.finding import FAIL, PASS, POINTS, UNVERIFIED, WARNING
from colmap_holdout.delivery.findings.points import points_finding

#: The sample's depth profile as align reports it (rounded), with no checkpoint and no surface.
DEPTH = {"depth_profile_status": "ok", "depth_stiffness": 0.0042, "depth_per_focal": 0.764, "focal_tolerance": 0.155,
         "focal_tolerance_images": 0.155, "focal_tolerance_gnss": None, "focal_gnss_optimum": 0.988,
         "focal_gnss_optimum_extrapolated": False, "depth_offset_gnss_m": -0.45, "depth_m": 50.9, "depth_units": "m",
         "depth_uncertainty_m": 6.02, "depth_at_prior_m": 41.2,
         "rms_rise_at_prior": 0.0197, "focal_px": 2776.1, "focal_prior_px": 2121.3, "focal_drift": 0.309,
         "focal_drift_band": "red", "focal_prior_source": "the database camera's prior_focal_length",
         "baro_n": 18, "baro_height_m": 40.1, "model_height_m": 45.8, "baro_ratio": 1.143}
#: A reference surface 10 m above the points, tightly (the issue's OpenDroneMap comparison).
SURFACE_LOW = {"surface_n": 2046, "surface_dz_median_m": -10.0, "surface_dz_rmse_m": 10.01,
               "surface_dz_nmad_m": 0.26, "surface_dz_p5_m": -10.4, "surface_dz_p95_m": -9.6, "surface_n_uncovered": 22}
SURFACE_GOOD = {**SURFACE_LOW, "surface_dz_median_m": 0.04, "surface_dz_rmse_m": 0.3, "surface_dz_p5_m": -0.4,
                "surface_dz_p95_m": 0.4}


def test_without_a_reference_the_depth_uncertainty_decides() -> None:
    unverified = points_finding(DEPTH, 1.0)
    assert unverified.name == POINTS and unverified.verdict == UNVERIFIED
    assert ("the images fix the depth scale to +-6.03 m, the camera GNSS not at all, together +-6.02 m: not within "
            "the tolerance 1 m") in unverified.headline
    assert all(way in unverified.headline for way in ("GCP checkpoints", "reference surface", "oblique images",
                                                       "second flight altitude"))
    passed = points_finding(DEPTH, 12.0)
    assert passed.verdict == PASS and "together +-6.02 m: within the tolerance 12 m" in passed.headline
    assert points_finding({**DEPTH, "depth_uncertainty_m": 0.99}, 1.0).verdict == PASS
    assert points_finding({**DEPTH, "depth_uncertainty_m": 1.01}, 1.0).verdict == UNVERIFIED


def test_warnings_red_focal_drift_and_barometer_off_by_more_than_5_percent() -> None:
    warnings = points_finding(DEPTH, 12.0).warnings
    assert len(warnings) == 2
    assert "focal drift +0.309 (red" in warnings[0] and "barometric ratio 1.143" in warnings[1]
    calm = {**DEPTH, "focal_drift": 0.04, "focal_drift_band": "green", "baro_ratio": 1.04}
    assert points_finding(calm, 12.0).warnings == []
    assert points_finding(calm, 12.0).verdict == PASS  # warnings never change the verdict


def test_a_reference_surface_decides_both_ways() -> None:
    low = points_finding({**DEPTH, **SURFACE_LOW}, 12.0)  # the depth profile alone would pass at 12 m
    assert low.verdict == PASS  # |median dz| 10 m and NMAD 0.26 m are within 12 m
    failed = points_finding({**DEPTH, **SURFACE_LOW}, 1.0)
    assert failed.verdict == FAIL and "10.000 m > 1 m" in failed.headline and "median dz" in failed.headline
    assert failed.evidence["surface_dz_median_m"] == -10.0 and failed.evidence["surface_n_uncovered"] == 22
    good = points_finding({**DEPTH, **SURFACE_GOOD}, 1.0)  # the surface verifies what the profile could not
    assert good.verdict == PASS and "verified" in good.headline
    spread = points_finding({**DEPTH, **SURFACE_GOOD, "surface_dz_nmad_m": 1.5}, 1.0)
    assert spread.verdict == FAIL and "NMAD" in spread.headline


def test_gcp_checkpoints_decide_and_a_failure_wins() -> None:
    gcps = {"gcp_rmse_m": 0.3, "n_gcps_triangulated": 5}
    assert points_finding({**DEPTH, **gcps}, 1.0).verdict == PASS
    assert points_finding({**DEPTH, **gcps, "gcp_rmse_m": 2.5}, 1.0).verdict == FAIL
    assert points_finding({**DEPTH, **gcps, **SURFACE_LOW}, 1.0).verdict == FAIL  # GCPs fine, surface not
    delivered = {**DEPTH, **gcps, "gcp_delivered_rmse_m": 3.0, "delivered_frame": "ecef"}
    assert points_finding(delivered, 1.0).verdict == FAIL  # as delivered when --model-frame is given


@pytest.mark.parametrize("change", [{"depth_profile_status": "skipped", "depth_uncertainty_m": None},
                                    {"depth_profile_status": "failed", "depth_uncertainty_m": None},
                                    {"depth_units": "model units", "depth_uncertainty_m": 0.001}])
def test_no_metric_profile_is_never_a_pass(change: dict[str, Any]) -> None:
    finding = points_finding({**DEPTH, **change}, 100.0)
    assert finding.verdict == UNVERIFIED
    if change.get("depth_profile_status") == "skipped":
        assert "not assessed" in finding.headline
    gcps = {"gcp_rmse_m": 0.3, "n_gcps_triangulated": 5}
    assert points_finding({**DEPTH, **change, **gcps}, 1.0).verdict == PASS  # checkpoints still decide


def test_no_warning_verdict() -> None:
    assert points_finding(DEPTH, 1.0).verdict != WARNING


def test_check_sample_is_unverified_then_passes_at_12_m(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    run = run_cli(capsys, "check", "--sample")
    assert run.code == 5, run.stderr
    document = json.loads((tmp_path / "holdout_check.json").read_text())
    s = document["summary"]
    assert s["verdict"] == UNVERIFIED and s["findings"] == {
        "completeness": PASS, "internal_consistency": PASS, "external_accuracy": PASS, "points_3d": UNVERIFIED}
    points = document["findings"][3]
    assert points["title"] == "3D points" and "the camera GNSS not at all, together +-6.0" in points["headline"]
    assert 3 < s["depth_uncertainty_m"] < 10 and s["focal_drift"] == pytest.approx(0.309, abs=0.001)
    assert "the images fix the depth scale to +-6.0" in " ".join(run.stdout.split())
    loose = run_cli(capsys, "check", "--sample", "--tolerance", "12", "--json", "-", "-q")
    assert loose.code == 0 and loose.json()["summary"]["verdict"] == PASS
    skipped = run_cli(capsys, "check", "--sample", "--tolerance", "12", "--no-depth-profile", "--json", "-", "-q")
    assert skipped.code == 5 and "not assessed" in skipped.json()["findings"][3]["headline"]


#: An RTK block at two altitudes whose focal length is 15% long: the camera GNSS fixes the focal length at 0.87.
ELSEWHERE = {**DEPTH, "focal_tolerance": 0.01, "focal_tolerance_images": None, "focal_tolerance_gnss": 0.01,
             "focal_gnss_optimum": 0.87, "focal_gnss_optimum_extrapolated": True, "depth_offset_gnss_m": -6.4,
             "depth_per_focal": 0.764, "depth_m": 64.4, "depth_uncertainty_m": 0.49}


def test_the_camera_gnss_placing_the_focal_length_elsewhere_fails() -> None:
    failed = points_finding(ELSEWHERE, 1.0)
    assert failed.verdict == FAIL
    assert ("the camera GNSS puts the focal length at k = 0.87 of the model's (extrapolated beyond the factors): "
            "its points sit about 6.4 m too deep") in failed.headline
    assert points_finding(ELSEWHERE, 6.5).verdict == UNVERIFIED  # 6.4 m is within 6.5 m, but 0.49 + 6.4 m is not
    assert points_finding(ELSEWHERE, 6.5).headline.startswith(
        "the images fix the depth scale not at all, the camera GNSS to +-0.49 m, together +-0.49 m, and the camera "
        "GNSS optimum sits 6.40 m away")
    assert points_finding(ELSEWHERE, 7.5).verdict == PASS  # the offset counts toward the tolerance
    near = {**ELSEWHERE, "focal_gnss_optimum": 0.986, "depth_offset_gnss_m": -0.69}  # 1.4 x its width
    assert points_finding(near, 1.0).verdict == UNVERIFIED  # 0.49 + 0.69 m > 1 m, and not 3 sigma away
    assert points_finding(near, 1.2).verdict == PASS


def test_direct_measurements_decide_and_the_gnss_disagreement_is_a_warning() -> None:
    finding = points_finding({**ELSEWHERE, **SURFACE_GOOD}, 1.0)
    assert finding.verdict == PASS and any("the camera GNSS puts the focal length at k = 0.87" in w
                                           for w in finding.warnings)


def test_unconstrained_camera_gnss_never_counts_its_offset() -> None:
    free = {**ELSEWHERE, "focal_tolerance_gnss": None, "depth_uncertainty_m": 0.5}
    assert points_finding(free, 1.0).verdict == PASS  # the offset counts only where the GNSS constrains
    assert "the camera GNSS not at all" in points_finding(free, 1.0).headline


def test_a_surface_in_a_coarse_datum_is_named_on_the_3d_points() -> None:
    """SPEC "Coarse datum transforms": a NAD83 surface goes to WGS84 through a 4 m zero shift, which no fit absorbs."""
    from pyproj import CRS

    from colmap_holdout.accuracy.gnss.datum import inspect_transform

    nad83 = inspect_transform(CRS.from_epsg(26915), "--reference-surface dem.tif", -92.08, 46.84)  # NAD83 / UTM 15N
    wgs84 = inspect_transform(CRS.from_epsg(32615), "--reference-surface dem.tif", -92.08, 46.84)
    assert (nad83.transformation, nad83.accuracy_m, nad83.best_available) == ("NAD83 to WGS 84 (1)", 4.0, True)
    assert wgs84.exact
    coarse = points_finding({**DEPTH, **SURFACE_GOOD, "surface_transform": nad83.to_dict()}, 1.0)
    assert [w for w in coarse.warnings if "NAD83" in w] == [
        "--reference-surface dem.tif: NAD83 / UTM zone 15N goes to WGS84 through NAD83 to WGS 84 (1), stated accuracy "
        "4 m; nothing absorbs a constant datum shift between the 3D points and the surface (tolerance 1 m)"]
    assert coarse.verdict == PASS  # a warning, never a verdict
    loose = points_finding({**DEPTH, **SURFACE_GOOD, "surface_transform": nad83.to_dict()}, 50.0)
    assert not any("NAD83" in w for w in loose.warnings)  # 4 m is within a tenth of 50 m
    exact = points_finding({**DEPTH, **SURFACE_GOOD, "surface_transform": wgs84.to_dict()}, 0.01)
    assert not any("goes to WGS84" in w for w in exact.warnings)


def test_a_capture_without_camera_gnss_says_so() -> None:
    """Georeferenced by its GCPs, a capture has no camera GNSS: "no camera GNSS", never "the camera GNSS not at all"."""
    gcp_only = {**DEPTH, "depth_gnss_n": 0, "depth_gnss_sigma_m": None, "focal_gnss_optimum": None,
                "depth_offset_gnss_m": None}
    finding = points_finding(gcp_only, 1.0)
    assert finding.verdict == UNVERIFIED and "camera GNSS not at all" not in finding.headline
    assert finding.headline.startswith("the images fix the depth scale to +-6.03 m, no camera GNSS, together "
                                       "+-6.02 m: not within the tolerance 1 m")
    with_gnss = points_finding({**DEPTH, "depth_gnss_n": 18}, 1.0).headline
    assert "the images fix the depth scale to +-6.03 m, the camera GNSS not at all, together" in with_gnss
