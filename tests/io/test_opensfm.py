"""OpenSfM datasets and ODM projects read as they are (SPEC "OpenSfM and OpenDroneMap deliveries")."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import require_data
from georeferenced import georeferenced_copy, read_sample
from helpers import assert_one_line_error, run_cli
from opensfm_writer import write_dataset, write_odm_project

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.gnss.delivered import delivered_fixes
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.reference import PosedImages
from colmap_holdout.holdout.score import ScoreParameters, score_workspace
from colmap_holdout.io.opensfm.cameras import colmap_camera
from colmap_holdout.io.workspace import Workspace, load_workspace
from colmap_holdout.sample import sample_workspace

#: Every projection the reader supports, the COLMAP camera a synthetic scene is built with, and
#: the COLMAP model the reader must give back.
CAMERAS = [
    ("perspective", "RADIAL", [900.0, 512.0, 384.0, 0.02, -0.01], "RADIAL"),
    ("perspective", "SIMPLE_RADIAL", [900.0, 512.0, 384.0, 0.02], "SIMPLE_RADIAL"),
    ("simple_radial", "SIMPLE_RADIAL", [900.0, 500.0, 390.0, 0.02], "SIMPLE_RADIAL"),
    ("radial", "RADIAL", [900.0, 500.0, 390.0, 0.02, -0.01], "RADIAL"),
    ("brown", "FULL_OPENCV", [900.0, 905.0, 500.0, 390.0, 0.02, -0.01, 0.001, -0.0005, 0.003, 0, 0, 0],
     "FULL_OPENCV"),
    ("fisheye", "OPENCV_FISHEYE", [600.0, 600.0, 512.0, 384.0, 0.01, -0.002, 0.0, 0.0], "OPENCV_FISHEYE"),
    ("fisheye_opencv", "OPENCV_FISHEYE", [600.0, 605.0, 500.0, 390.0, 0.01, -0.002, 0.0005, -0.0001],
     "OPENCV_FISHEYE"),
]


def synthetic(model: str, params: list[float], num_images: int = 20) -> pycolmap.Reconstruction:
    """A noise-free synthetic scene with one camera of ``model``."""
    options = pycolmap.SyntheticDatasetOptions()
    options.num_rigs, options.num_cameras_per_rig, options.num_frames_per_rig = 1, 1, num_images
    options.num_points3D = 300
    options.camera_model_id = getattr(pycolmap.CameraModelId, model)
    options.camera_width, options.camera_height = 1024, 768
    options.camera_params = params
    pycolmap.set_random_seed(0)
    return pycolmap.synthesize_dataset(options)


def centres(workspace: Workspace) -> np.ndarray:
    return PosedImages.of(workspace.reconstruction, workspace.registered_names).centres


def sample_gnss() -> dict[str, tuple[float, float, float]]:
    sample = read_sample()
    return {name: (float(sample.lat[k]), float(sample.lon[k]), float(sample.h[k]))
            for k, name in enumerate(sample.names)}


# --- opensfm_berlin: OpenSfM's own reconstruction -------------------------------------------------


def test_berlin_reprojects_with_the_readme_median_through_pycolmap() -> None:
    data = require_data("opensfm_berlin")
    workspace = load_workspace(data)
    assert workspace.format == "opensfm" and workspace.reconstruction.camera(1).model.name == "RADIAL"
    assert workspace.delivery is not None and workspace.delivery.tables is not None
    observations, points = workspace.delivery.tables
    errors = []
    for image_id in workspace.reconstruction.reg_image_ids():
        image = workspace.reconstruction.image(image_id)
        point_ids, xy = observations.of_image(image_id)
        for xyz, pixel in zip(points.xyz[points.index_of(point_ids)], xy, strict=True):
            errors.append(np.linalg.norm(image.project_point(xyz) - pixel))
    assert len(errors) == 3082
    assert abs(float(np.median(errors)) - 0.80) < 0.01


def test_berlin_align_runs_on_its_gps(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    data = require_data("opensfm_berlin")
    run = run_cli(capsys, "align", data, "--json", "-", "-q")
    assert run.code == 0, run.stderr
    document = run.json()
    s = document["summary"]
    assert s["source"] == "opensfm" and s["n_common"] == 3
    assert s["gnss_sigma_m"] == 5.0  # the shots' gps_dop
    assert s["delivered_frame"] == "enu:52.51896296296295,13.400376851851851,0.0"
    assert s["delivered_rmse_m"] > 1.0  # the example was never aligned to its phone GPS (scale 2.07)
    assert document["inputs"]["format"] == "opensfm"
    assert "tracks.csv" in document["inputs"]["files"]


def test_berlin_score_fails_closed_on_three_images(capsys: pytest.CaptureFixture[str]) -> None:
    data = require_data("opensfm_berlin")
    run = run_cli(capsys, "score", data, "--json", "-", "-q")
    assert run.code == 3
    document = run.json()
    assert document["summary"]["confidence"] is None
    assert "too few retained images (2)" in document["views"][0]["reason"]


# --- round trips through the test-only writer ------------------------------------------------------


@pytest.mark.parametrize("kind", ["opensfm", "odm"])
def test_sample_round_trip_gives_the_same_centres_score_and_align(kind: str, tmp_path: Path) -> None:
    colmap = load_workspace(sample_workspace())
    gnss = sample_gnss()
    if kind == "odm":
        root = write_odm_project(colmap.reconstruction, tmp_path / "project", gnss)
    else:
        write_dataset(colmap.reconstruction, tmp_path / "dataset", gnss)
        root = tmp_path / "dataset"
    delivered = load_workspace(root)
    assert delivered.format == kind and delivered.registered_names == colmap.registered_names
    assert np.abs(centres(delivered) - centres(colmap)).max() < 1e-9

    params = ScoreParameters()
    expected, got = score_workspace(colmap, params), score_workspace(delivered, params)
    assert got.summary["held_out"] == expected.summary["held_out"]
    assert got.summary["confidence"] == expected.summary["confidence"]
    assert got.summary["n_trusted_points"] == expected.summary["n_trusted_points"]

    profiled = AlignParameters(ReferenceOptions(depth_profile=kind == "odm"))  # one kind profiles the depth
    align_expected = align_workspace(colmap, profiled).summary
    align_got = align_workspace(delivered, profiled).summary
    assert align_got["source"] == "opensfm" and align_got["n_common"] == align_expected["n_common"] == 18
    assert abs(align_got["rmse_m"] - align_expected["rmse_m"]) < 1e-6
    assert abs(align_got["cv_rmse_m"] - align_expected["cv_rmse_m"]) < 1e-6
    if kind != "odm":
        return
    # The tracks become pycolmap 3D points for the depth profile: the same figures within 2%.
    assert align_got["depth_profile_status"] == "ok" and align_got["depth_units"] == "m"
    for key in ("depth_stiffness", "depth_per_focal", "depth_uncertainty_m"):
        assert align_got[key] == pytest.approx(align_expected[key], rel=0.02), key
    assert align_expected["focal_tolerance_gnss"] is None and align_got["focal_tolerance_gnss"] is None
    assert delivered.reconstruction.num_points3D() == 0  # the workspace itself stays without points


@pytest.mark.parametrize(("projection", "model", "params", "expected_model"), CAMERAS,
                         ids=[f"{c[0]}-{c[1]}" for c in CAMERAS])
def test_synthetic_round_trip_for_every_projection(projection: str, model: str, params: list[float],
                                                   expected_model: str, tmp_path: Path) -> None:
    reconstruction = synthetic(model, params)
    (tmp_path / "colmap" / "sparse" / "0").mkdir(parents=True)
    reconstruction.write_binary(str(tmp_path / "colmap" / "sparse" / "0"))
    colmap = load_workspace(tmp_path / "colmap")
    write_dataset(reconstruction, tmp_path / "dataset", projection=projection, tracks_version=1)
    delivered = load_workspace(tmp_path / "dataset")
    camera = delivered.reconstruction.camera(1)
    assert camera.model.name == expected_model
    assert np.allclose(camera.params, reconstruction.camera(1).params, rtol=1e-12, atol=1e-12)
    assert np.abs(centres(delivered) - centres(colmap)).max() < 1e-9
    expected, got = score_workspace(colmap, ScoreParameters()), score_workspace(delivered, ScoreParameters())
    assert got.summary["held_out"] == expected.summary["held_out"]
    assert got.summary["confidence"] == expected.summary["confidence"] == 1.0
    assert got.summary["n_trusted_points"] == expected.summary["n_trusted_points"]


def opensfm_project(projection: str, obj: dict[str, float], point: np.ndarray) -> np.ndarray:
    """OpenSfM's projection formulas (``opensfm/src/geometry/camera_functions.h``), in normalised coordinates."""
    x, y = point[0] / point[2], point[1] / point[2]
    r2 = x * x + y * y
    if projection in ("fisheye", "fisheye_opencv"):
        r = math.sqrt(r2)
        theta = math.atan(r)
        ks = [obj.get(f"k{i}", 0.0) for i in range(1, 5)]
        theta_d = theta * (1 + sum(k * theta ** (2 * (i + 1)) for i, k in enumerate(ks)))
        xd, yd = x * theta_d / r, y * theta_d / r
    else:
        k1, k2, k3 = obj.get("k1", 0.0), obj.get("k2", 0.0), obj.get("k3", 0.0)
        radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
        p1, p2 = obj.get("p1", 0.0), obj.get("p2", 0.0)
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + 2 * p2 * x * y + p1 * (r2 + 2 * y * y)
    fx = obj.get("focal", obj.get("focal_x", 0.0))
    fy = obj.get("focal", obj.get("focal_y", 0.0))
    return np.array([fx * xd + obj.get("c_x", 0.0), fy * yd + obj.get("c_y", 0.0)])


OBJECTS = {
    "perspective": {"focal": 0.9, "k1": 0.05, "k2": -0.02},
    "simple_radial": {"focal_x": 0.9, "focal_y": 0.9, "c_x": 0.01, "c_y": -0.02, "k1": 0.05},
    "radial": {"focal_x": 0.9, "focal_y": 0.93, "c_x": 0.01, "c_y": -0.02, "k1": 0.05, "k2": -0.02},
    "brown": {"focal_x": 0.9, "focal_y": 0.91, "c_x": 0.01, "c_y": -0.02, "k1": 0.05, "k2": -0.02,
              "k3": 0.004, "p1": 0.001, "p2": -0.002},
    "fisheye": {"focal": 0.5, "k1": 0.03, "k2": -0.01},
    "fisheye_opencv": {"focal_x": 0.5, "focal_y": 0.52, "c_x": 0.01, "c_y": -0.02, "k1": 0.03, "k2": -0.01,
                       "k3": 0.002, "k4": -0.001},
}


@pytest.mark.parametrize("projection", sorted(OBJECTS))
def test_converted_camera_projects_as_opensfm_does(projection: str) -> None:
    width, height = 4000, 3000
    obj = {"projection_type": projection, "width": width, "height": height, **OBJECTS[projection]}
    camera = colmap_camera(1, "cam", obj, Path("reconstruction.json"))
    rng = np.random.default_rng(0)
    for point in np.column_stack([rng.uniform(-0.6, 0.6, (50, 2)), np.ones(50)]) * rng.uniform(1, 9, (50, 1)):
        normalised = opensfm_project(projection, obj, point)
        expected = normalised * max(width, height) + np.array([width, height]) / 2
        assert np.abs(camera.img_from_cam(point) - expected).max() < 1e-6


# --- ODM as a georeferenced delivery ----------------------------------------------------------------


def enu_odm_project(tmp_path: Path, name: str, shift_deg: float = 0.0) -> Path:
    """The sample georeferenced in ENU at its first GNSS position, written as an ODM project."""
    sample = read_sample()
    enu = LocalFrame(*sample.enu_origin).enu(sample.lat, sample.lon, sample.h)
    copy = georeferenced_copy(tmp_path / f"{name}-colmap", sample.centres, enu)
    reconstruction = pycolmap.Reconstruction(str(copy / "sparse" / "0"))
    lat, lon, h = sample.enu_origin
    return write_odm_project(reconstruction, tmp_path / name, sample_gnss(), (lat + shift_deg, lon, h))


def test_odm_enu_project_is_judged_as_delivered_and_a_shifted_reference_fails(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    good = run_cli(capsys, "check", enu_odm_project(tmp_path, "good"), "--no-depth-profile", "--json", "-", "-q")
    shifted = run_cli(capsys, "check", enu_odm_project(tmp_path, "shifted", 1e-4), "--no-depth-profile", "--json",
                      "-", "-q")
    evidence = good.json()["findings"][2]["evidence"]
    # the cameras pass as delivered; the 3D points stay UNVERIFIED (profile skipped here: the round trip profiles it)
    findings = good.json()["summary"]["findings"]
    assert good.code == 5 and findings["external_accuracy"] == "PASS" and findings["points_3d"] == "UNVERIFIED"
    assert evidence["judged"] == "delivered_rmse_m" and evidence["delivered_rmse_m"] < 1.0
    assert good.json()["inputs"]["format"] == "odm"
    bad = shifted.json()["findings"][2]["evidence"]
    assert shifted.code == 1 and shifted.json()["summary"]["verdict"] == "FAIL"
    assert bad["judged"] == "delivered_rmse_m" and 10.0 < bad["delivered_rmse_m"] < 12.5  # 1e-4 deg ~ 11.1 m


def test_odm_projected_reconstruction_is_read_with_the_pitfall_said(tmp_path: Path) -> None:
    project = write_odm_project(load_workspace(sample_workspace()).reconstruction, tmp_path / "p", sample_gnss())
    (project / "opensfm" / "reconstruction.topocentric.json").rename(project / "opensfm" / "reconstruction.json")
    workspace = load_workspace(project)
    result = align_workspace(workspace, AlignParameters(ReferenceOptions(depth_profile=False)))
    assert any("PR 1851" in note for note in result.notes)
    assert "delivered_rmse_m" not in result.summary and result.summary["n_common"] == 18


# --- components, tracks and batches -----------------------------------------------------------------


def test_largest_component_is_scored_and_all_are_counted(tmp_path: Path) -> None:
    reconstruction = load_workspace(sample_workspace()).reconstruction
    path = write_dataset(reconstruction, tmp_path / "d")
    components = json.loads(path.read_text())
    small = {**components[0], "shots": dict(list(components[0]["shots"].items())[:4])}
    path.write_text(json.dumps([small, components[0]]))
    workspace = load_workspace(tmp_path / "d")
    assert [m.n_registered for m in workspace.models] == [4, 18] and workspace.scored.index == 1
    assert score_workspace(workspace, ScoreParameters()).summary["n_models"] == 2


def test_missing_tracks_is_exit_2_for_score_but_align_runs(capsys: pytest.CaptureFixture[str],
                                                          tmp_path: Path) -> None:
    write_dataset(load_workspace(sample_workspace()).reconstruction, tmp_path / "d", sample_gnss())
    (tmp_path / "d" / "tracks.csv").unlink()
    run = run_cli(capsys, "score", tmp_path / "d", "--json", "-")
    assert_one_line_error(run)
    assert "no tracks.csv" in run.stderr
    assert run_cli(capsys, "align", tmp_path / "d", "--json", "-", "-q").code == 0


@pytest.mark.parametrize("command", [("subsample", "--every", "2"), ("corrupt", "--fraction", "0.1"), ("remap",),
                                     ("sweep", "--mode", "sparsity")], ids=lambda c: c[0])
def test_database_commands_point_to_export_colmap(command: tuple[str, ...], capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    project = write_odm_project(load_workspace(sample_workspace()).reconstruction, tmp_path / "p")
    run = run_cli(capsys, command[0], project, *command[1:], "--output", tmp_path / "out")
    assert_one_line_error(run)
    assert "ODM project" in run.stderr and "export_colmap" in run.stderr
    assert not (tmp_path / "out").exists()


def test_batch_mixes_odm_projects_and_colmap_workspaces(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    project = enu_odm_project(tmp_path, "odm")
    colmap = shutil.copytree(sample_workspace(), tmp_path / "colmap")
    listing = tmp_path / "list.txt"
    listing.write_text(f"{project}\n{colmap}\n")
    summary = tmp_path / "summary.csv"
    # --no-depth-profile: both are UNVERIFIED on their 3D points alone (exit 5); the cameras PASS
    run = run_cli(capsys, "check", "--from-file", listing, "--workers", "2", "--summary", summary,
                  "--no-depth-profile", "-q")
    assert run.code == 5, run.stderr
    rows = [line.split(",") for line in summary.read_text().splitlines()]
    assert rows[0][:7] == ["workspace", "format", "verdict", "completeness", "internal_consistency",
                           "external_accuracy", "points_3d"]
    assert {(r[0], r[1], r[2], r[5], r[6]) for r in rows[1:]} == {
        (str(project), "odm", "UNVERIFIED", "PASS", "UNVERIFIED"), (str(colmap), "colmap", "UNVERIFIED", "PASS",
                                                                  "UNVERIFIED")}
    rerun = run_cli(capsys, "check", "--from-file", listing, "--summary", summary, "--force", "--skip-done",
                    "--no-depth-profile", "-q")
    assert rerun.code == 5 and summary.read_text().count(",True,") == 2
    (project / "opensfm" / "tracks.csv").write_text((project / "opensfm" / "tracks.csv").read_text() + "\n")
    run_cli(capsys, "check", "--from-file", listing, "--summary", summary, "--force", "--skip-done",
            "--no-depth-profile", "-q")
    reused = {line.split(",")[0]: ",True," in line for line in summary.read_text().splitlines()[1:]}
    assert reused == {str(project): False, str(colmap): True}


def test_input_path_names_a_reconstruction_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    reconstruction = load_workspace(sample_workspace()).reconstruction
    project = write_odm_project(reconstruction, tmp_path / "project", sample_gnss())
    json_file = project / "opensfm" / "reconstruction.topocentric.json"
    workspace = load_workspace(input_path=json_file)
    assert workspace.format == "odm" and workspace.root == project and len(workspace.registered_names) == 18
    run = run_cli(capsys, "score", "--input_path", json_file, "-q")
    assert run.code == 0, run.stderr
    assert json.loads((project / "holdout_score.json").read_text())["inputs"]["format"] == "odm"


def test_completeness_counts_exif_names_without_images(tmp_path: Path) -> None:
    reconstruction = load_workspace(sample_workspace()).reconstruction
    gnss = sample_gnss()
    gnss["never_registered.jpg"] = next(iter(gnss.values()))
    write_dataset(reconstruction, tmp_path / "d", gnss)
    exif = tmp_path / "d" / "exif" / "DJI_0018.JPG.exif"
    data = json.loads(exif.read_text())
    data["gps"]["dop"] = 2.5
    exif.write_text(json.dumps(data))
    workspace = load_workspace(tmp_path / "d")
    assert workspace.database_images is not None and len(workspace.database_images) == 19
    assert workspace.registration_rate == 18 / 19
    fixes = delivered_fixes(workspace.delivery)
    assert fixes["DJI_0018.JPG"].std_m == (2.5, 2.5, 2.5) and fixes["DJI_0019.JPG"].std_m is None
    assert fixes["DJI_0018.JPG"].detail == "exif/DJI_0018.JPG.exif"
