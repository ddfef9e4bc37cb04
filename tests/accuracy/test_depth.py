"""The depth profile, the focal drift and the barometric evidence: the sample, temple_ring, a nadir scene."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
import pytest
from conftest import DATA, require_data
from helpers import run_cli
from nadir_scene import build_nadir_scene

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.points.depth import FOCAL_TOLERANCE_CAP, depth_profile
from colmap_holdout.accuracy.points.focal import AMBER, GREEN, RED, drift_band
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.io.observations import observations_from_objects
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("depth")


@pytest.fixture(scope="module")
def sample_summary() -> dict[str, Any]:
    """``align`` on the bundled sample with its DJI images (for the barometric heights)."""
    images = require_data("brighton_beach") / "images"
    return align_workspace(load_workspace(sample_workspace(), image_path=images), AlignParameters()).summary


def gnss_quadratic(runs: list[dict[str, Any]]) -> tuple[float, float, float]:
    """``gnss_rmse_m(k)^2 = a + b (k - 1) + c (k - 1)^2`` through the refit (k = 1) and the factor runs, by numpy."""
    c, b, a = np.polyfit([run["factor"] - 1 for run in runs], [run["gnss_rmse_m"] ** 2 for run in runs], 2)
    return float(a), float(b), float(c)


def test_sample_depth_is_free_of_the_images(sample_summary: dict[str, Any]) -> None:
    """18 nadir images at one altitude: a 10% focal change costs 0.4% RMS and moves the depth 7.6%.

    What follows from the profile's runs is derived here from them: the stiffness (the mean RMS
    rise), the focal tolerance (``0.1 sqrt(0.01 / stiffness)``, epsilon 1%) and the camera GNSS
    width and optimum (the closed form ``sqrt(4 sigma^2 / (n c))`` and ``1 - b / (2c)`` of the
    quadratic through the runs' GNSS RMSE). The runs themselves come out of bundle adjustments,
    so 0.155, 0.935 and 0.988 below are golden regression values (the sample's, on this pycolmap),
    kept loose enough for the last digits of a solver on another CPU.
    """
    s = sample_summary
    assert s["depth_profile_status"] == "ok" and s["depth_units"] == "m"
    assert s["depth_stiffness"] == pytest.approx(np.mean([run["rms_rise"] for run in s["depth_runs"]]), rel=1e-12)
    assert 0 < s["depth_stiffness"] < 0.01
    assert 0.6 <= s["depth_per_focal"] <= 1.1
    assert s["focal_tolerance"] == pytest.approx(0.1 * np.sqrt(0.01 / s["depth_stiffness"]), rel=1e-12)
    assert s["focal_tolerance"] == pytest.approx(0.155, rel=0.05)  # golden regression value
    assert s["depth_uncertainty_m"] == pytest.approx(6.0, abs=0.3)
    # Consumer GNSS (sigma 5 m): the camera GNSS width is 0.935, beyond 0.2, so it constrains nothing.
    assert s["depth_gnss_sigma_m"] == 5.0 and s["depth_gnss_n"] == 18 and s["focal_tolerance_gnss"] is None
    _, b, c = gnss_quadratic([s["depth_refit_run"], *s["depth_runs"]])
    assert s["focal_tolerance_gnss_raw"] == pytest.approx(np.sqrt(4 * 5.0 ** 2 / (18 * c)), rel=1e-9)
    assert s["focal_gnss_optimum"] == pytest.approx(1 - b / (2 * c), rel=1e-9)
    assert s["focal_tolerance_gnss_raw"] == pytest.approx(0.935, rel=0.05)  # golden regression value
    assert s["focal_tolerance_images"] == s["focal_tolerance"]
    assert s["focal_gnss_optimum"] == pytest.approx(0.988, abs=0.003)  # golden regression value
    assert s["depth_refit_run"]["factor"] == 1.0 and s["depth_refit_run"]["usable"]
    assert all(run["gnss_rmse_m"] > s["depth_refit_run"]["gnss_rmse_m"] for run in s["depth_runs"])
    assert 45 < s["depth_m"] < 55  # metres after the GNSS similarity
    assert 3 < s["depth_uncertainty_m"] < 10  # several metres
    assert s["depth_uncertainty_m"] == pytest.approx(s["focal_tolerance"] * s["depth_per_focal"] * s["depth_m"])
    assert [run["factor"] for run in s["depth_runs"]] == [0.9, 1.1]
    assert all(run["usable"] and run["iterations"] <= 100 for run in s["depth_runs"])


def exif_focal_prior_px(image: Path) -> float:
    """COLMAP's focal prior from the EXIF (its ``Bitmap::ExifFocalLength``): ``f35 / 43.27 * hypot(width, height)``.

    43.27 mm is the diagonal of a 35 mm frame (CIPA's rule for the 35 mm equivalent focal length).
    """
    from PIL import Image

    with Image.open(image) as opened:
        focal_35mm = float(opened.getexif().get_ifd(0x8769)[0xA405])  # FocalLengthIn35mmFilm: 20 for the FC300S
        return focal_35mm / 43.27 * float(np.hypot(*opened.size))


def test_sample_focal_drift_is_red_and_the_prior_run_is_shallower(sample_summary: dict[str, Any]) -> None:
    s = sample_summary
    images = require_data("brighton_beach") / "images"
    prior = exif_focal_prior_px(images / "DJI_0018.JPG")  # 20 / 43.27 * hypot(4000, 2250) = 2121.28 px
    assert s["focal_prior_px"] == pytest.approx(prior, rel=1e-12)
    assert s["focal_px"] == pytest.approx(2776.1, abs=0.1)  # golden regression value (bundle adjustment)
    assert s["focal_drift"] == pytest.approx(s["focal_px"] / prior - 1, rel=1e-12) and s["focal_drift_band"] == RED
    assert "prior_focal_length" in s["focal_prior_source"] and "EXIF" in s["focal_prior_source"]
    assert s["focal_factor_at_prior"] == pytest.approx(2121.28 / 2776.13, abs=1e-4)
    assert 0.75 * s["depth_m"] < s["depth_at_prior_m"] < 0.85 * s["depth_m"]  # the ground 10 m higher
    assert 0 < s["rms_rise_at_prior"] < 0.05  # and the images barely notice


def test_sample_barometer_says_the_cameras_sit_14_percent_too_high(sample_summary: dict[str, Any]) -> None:
    s = sample_summary
    images = sorted((require_data("brighton_beach") / "images").glob("*.JPG"))
    # DJI's XMP RelativeAltitude (metres above the take-off point), read here by its bytes: 39.8 to 40.2.
    heights = [float(re.search(rb'drone-dji:RelativeAltitude="([^"]+)"', path.read_bytes()[:1 << 20]).group(1))
               for path in images]
    assert s["baro_n"] == len(heights) == 18 and s["baro_height_m"] == pytest.approx(np.median(heights), rel=1e-12)
    assert s["baro_height_m"] == pytest.approx(40.1, abs=0.05)
    assert s["baro_ratio"] == pytest.approx(1.14, abs=0.01)
    assert s["model_height_m"] == pytest.approx(s["baro_ratio"] * s["baro_height_m"])
    assert "take-off" in s["baro_assumption"]


def test_temple_ring_depth_is_tied_to_the_baseline(temple_workspace: Path) -> None:
    """A ring of cameras around an object: the focal length does not trade against depth."""
    reference = DATA / "temple_ring" / "ground_truth" / "colmap_text"
    s = align_workspace(load_workspace(temple_workspace), AlignParameters(reference=reference)).summary
    assert s["depth_units"] == "model units"  # no GNSS: no metres
    assert abs(s["depth_per_focal"]) < 0.1
    assert 0 < s["depth_stiffness"] < 0.1
    assert s["depth_uncertainty_m"] < 0.01 * s["depth_m"]  # a fraction of a percent of the depth
    assert s["baro_n"] == 0 and s["baro_ratio"] is None


@pytest.fixture(scope="module")
def nadir(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The one-altitude nadir scene, 15% too long a focal length, aligned to its camera GNSS."""
    scene = build_nadir_scene(tmp_path_factory.mktemp("nadir") / "ws", (50.0,), 1.15)
    params = AlignParameters(ReferenceOptions(gnss_source="file", gnss_file=scene.gnss_file))
    return {"scene": scene, "summary": align_workspace(load_workspace(scene.root), params).summary}


def model_ground_height(scene_root: Path, similarity: dict[str, Any]) -> float:
    """The median height of the model's points in ENU metres, after the camera GNSS similarity."""
    model = pycolmap.Reconstruction(str(scene_root / "sparse" / "0"))
    fit = Similarity(similarity["scale"], np.array(similarity["rotation"]), np.array(similarity["translation"]))
    return float(np.median(fit.apply(np.array([p.xyz for p in model.points3D.values()]))[:, 2]))


def test_nadir_scene_plants_the_depth_error(nadir: dict[str, Any]) -> None:
    """The delivered ground sits (1.15 - 1) * 50 m = 7.5 m below the truth, and the cameras fit their GNSS."""
    scene, s = nadir["scene"], nadir["summary"]
    assert scene.planted_depth_error_m() == pytest.approx(-7.5)
    truth = scene.true_ground_height_in(LocalFrame(*(s["enu_origin"][k] for k in ("lat", "lon", "h"))))
    assert truth == pytest.approx(-50.0, abs=0.01)  # align's frame is centred on the cameras
    assert model_ground_height(scene.root, s["similarity"]) - truth == pytest.approx(-7.5, rel=0.02)
    assert s["rmse_m"] < 0.1  # camera GNSS is blind to it (0.5 px image noise only)


def test_nadir_profile_flags_the_depth_as_unconstrained(nadir: dict[str, Any]) -> None:
    s = nadir["summary"]
    assert abs(s["depth_stiffness"]) < 1e-4  # no RMS rise at all
    assert s["focal_tolerance"] == FOCAL_TOLERANCE_CAP
    assert 0.85 < s["depth_per_focal"] < 1.0
    assert s["depth_uncertainty_m"] > 0.15 * 57.5  # beyond the planted 7.5 m: the images cannot exclude it
    assert s["focal_drift"] is None and s["focal_prior_reason"] == "no database: no focal prior"


def test_a_second_altitude_is_seen_by_the_camera_gnss_not_by_the_images(tmp_path: Path) -> None:
    """Heights stretched about any plane change no nadir image: the stiffness stays ~0 at two altitudes.

    What a second altitude adds is the camera GNSS: the model's 28.75 m between the flight
    levels against GNSS's 25 m shows as vertical residuals (the lead's issue 18 expected a
    stiffer profile instead; the images alone cannot give it).
    """
    scene = build_nadir_scene(tmp_path / "ws", (50.0, 75.0), 1.15, num_points=400)
    s = align_workspace(load_workspace(scene.root), AlignParameters(
        ReferenceOptions(gnss_source="file", gnss_file=scene.gnss_file))).summary
    assert abs(s["depth_stiffness"]) < 1e-4
    assert s["cv_rmse_m"] > 1.0 and s["cv_rmse_v_m"] > 1.0  # one altitude: under 0.1 m


def test_profile_leaves_the_model_alone_and_is_deterministic() -> None:
    path = sample_workspace() / "sparse" / "0"
    model = pycolmap.Reconstruction(str(path))
    before = np.array(model.camera(1).params)
    first = depth_profile(model, observations_from_objects(model), (0.9,), seed=3)
    second = depth_profile(model, observations_from_objects(model), (0.9,), seed=3)
    assert np.array_equal(np.array(model.camera(1).params), before)
    assert first.runs[0].geometry is not None and second.runs[0].geometry is not None
    assert first.runs[0].geometry.reproj_rms_px == pytest.approx(second.runs[0].geometry.reproj_rms_px, rel=1e-9)


@pytest.mark.parametrize(("drift", "band"), [(0.049, GREEN), (-0.049, GREEN), (0.05, AMBER), (-0.2, RED),
                                              (0.19, AMBER), (0.309, RED)])
def test_pix4d_bands(drift: float, band: str) -> None:
    assert drift_band(drift) == band


def test_no_depth_profile_and_bad_factors(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    run = run_cli(capsys, "align", "--sample", "--no-depth-profile", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["depth_profile_status"] == "skipped" and s["depth_uncertainty_m"] is None
    assert s["focal_drift"] == pytest.approx(0.309, abs=0.001)  # the drift needs no refit
    for bad in ("1,1.1", "0.9,x", "-0.9"):
        failed = run_cli(capsys, "align", "--sample", "--depth-factors", bad, "--json", "-")
        assert failed.code == 2 and len(failed.stderr.strip().splitlines()) == 1 and "Traceback" not in failed.stderr
