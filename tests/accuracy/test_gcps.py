"""``align --gcps``: OpenDroneMap gcp_list.txt, triangulation through the model, errors against the survey."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import DATA
from helpers import run_cli
from pyproj import Transformer
from test_align import FRAME, centres_by_name, synthetic_model, true_metric, write_gnss_file

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.control.gcps import parse_gcp_list
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.survey_data.overlap import map_counts
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.workspace import load_workspace

#: Known survey errors (ENU metres) injected into each GCP.
INJECTED = np.array([[0.03, -0.02, 0.05], [0.0, 0.0, 0.0], [-0.04, 0.01, -0.02], [0.1, 0.0, 0.0]])


Observations = list[tuple[str, float, float]]


def gcp_points(reconstruction: pycolmap.Reconstruction, count: int) -> list[tuple[np.ndarray, Observations]]:
    """Well-observed 3D points and their exact pixel observations (name, px, py), up to 6 each."""
    chosen = []
    for point_id in sorted(reconstruction.point3D_ids()):
        point = reconstruction.point3D(point_id)
        if point.track.length() < 4:
            continue
        observations = []
        for element in point.track.elements[:6]:
            image = reconstruction.image(element.image_id)
            xy = image.points2D[element.point2D_idx].xy
            observations.append((image.name, float(xy[0]), float(xy[1])))
        chosen.append((np.asarray(point.xyz, dtype=np.float64), observations))
        if len(chosen) == count:
            break
    return chosen


def write_gcp_list(path: Path, header: str, points: list[tuple[np.ndarray, Observations]],
                   errors: np.ndarray) -> Path:
    """Survey = true metric position + error, written in UTM 32N (ellipsoidal heights)."""
    survey_enu = true_metric(np.array([p for p, _ in points])) + errors
    lat, lon, h = FRAME.geodetic(survey_enu)
    east, north, up = Transformer.from_crs("EPSG:4979", "EPSG:32632", always_xy=True).transform(lon, lat, h)
    lines = [header]
    for k, (_, observations) in enumerate(points):
        for name, px, py in observations:
            lines.append(f"{float(east[k])!r} {float(north[k])!r} {float(up[k])!r} {px!r} {py!r} {name} gcp{k}")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def gcp_scene(tmp_path: Path) -> tuple[Path, Path, pycolmap.Reconstruction]:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(c[None])[0] for n, c in centres.items()})
    return root, gnss, reconstruction


def test_gcp_errors_equal_the_injected_survey_errors(gcp_scene: tuple[Path, Path, pycolmap.Reconstruction],
                                                     tmp_path: Path) -> None:
    root, gnss, reconstruction = gcp_scene
    points = gcp_points(reconstruction, len(INJECTED))
    gcps = write_gcp_list(tmp_path / "gcp_list.txt", "WGS84 UTM 32N", points, INJECTED)
    workspace = load_workspace(root)
    without = align_workspace(workspace, AlignParameters(ReferenceOptions(gnss_file=gnss))).summary
    s = align_workspace(workspace, AlignParameters(ReferenceOptions(gnss_file=gnss, gcps=gcps))).summary
    assert s["n_gcps"] == 4 and s["n_gcps_triangulated"] == 4
    rows = {row["gcp"]: row for row in s["gcp_points"]}
    for k, error in enumerate(INJECTED):
        row = rows[f"gcp{k}"]
        # the model point maps to the true position; the survey is off by +error
        assert np.allclose(row["error_enu_m"], -error, atol=1e-6), (k, row)
        assert row["error_m"] == pytest.approx(float(np.linalg.norm(error)), abs=1e-6)
        assert row["n_usable"] == len(points[k][1]) == row["n_inliers"]
    norms = np.linalg.norm(INJECTED, axis=1)
    assert s["gcp_rmse_m"] == pytest.approx(float(np.sqrt(np.mean(norms ** 2))), abs=1e-6)
    assert s["gcp_rmse_h_m"] == pytest.approx(float(np.sqrt(np.mean(np.sum(INJECTED[:, :2] ** 2, axis=1)))),
                                              abs=1e-6)
    assert s["gcp_rmse_v_m"] == pytest.approx(float(np.sqrt(np.mean(INJECTED[:, 2] ** 2))), abs=1e-6)
    # GCPs never enter the fit
    for key in ("rmse_m", "scale", "oos_rmse_m"):
        assert s[key] == without[key]
    # each GCP carries the overlap of its cell; below 3 images it is flagged
    grid = s["overlap_map"]
    counts = np.array(map_counts(grid))
    for row in s["gcp_points"]:
        east, north = row["survey_enu_m"][:2]
        col = int((east - grid["origin_en_m"][0]) // grid["side_m"])
        cell = int((north - grid["origin_en_m"][1]) // grid["side_m"])
        inside = 0 <= cell < counts.shape[0] and 0 <= col < counts.shape[1]
        assert row["overlap"] == (counts[cell, col] if inside else 0)
        assert row["low_overlap"] == (row["overlap"] < 3)
    assert s["gcps_low_overlap"] == [row["gcp"] for row in s["gcp_points"] if row["low_overlap"]]


def test_one_misplaced_camera_does_not_bend_the_gcp_errors(gcp_scene: tuple[Path, Path, pycolmap.Reconstruction],
                                                           tmp_path: Path) -> None:
    """The GCPs go into metres through the fit over the consensus inliers, not one dragged by an outlier camera."""
    root, _gnss, reconstruction = gcp_scene
    centres = centres_by_name(reconstruction)
    truth = {n: true_metric(c[None])[0] for n, c in centres.items()}
    misplaced = sorted(truth)[3]
    truth[misplaced] = truth[misplaced] + np.array([400.0, -300.0, 50.0])  # its GNSS tag is 500 m off
    gnss = write_gnss_file(tmp_path / "gnss_off.txt", truth)
    points = gcp_points(reconstruction, len(INJECTED))
    gcps = write_gcp_list(tmp_path / "gcp_list.txt", "WGS84 UTM 32N", points, INJECTED)
    s = align_workspace(load_workspace(root), AlignParameters(ReferenceOptions(gnss_file=gnss, gcps=gcps))).summary
    assert s["n_outliers"] == 1 and s["outliers"] == [misplaced]
    assert s["camera_fit"] == f"camera similarity (GNSS fit over the {len(truth) - 1} consensus inliers)"
    assert s["rmse_m"] > 50  # the least-squares fit over every image is dragged by metres ...
    rows = {row["gcp"]: row for row in s["gcp_points"]}
    for k, error in enumerate(INJECTED):  # ... the GCP errors are still exactly the injected survey errors
        assert np.allclose(rows[f"gcp{k}"]["error_enu_m"], -error, atol=1e-6), (k, rows[f"gcp{k}"])


def test_gcp_cli_and_untriangulable_points(gcp_scene: tuple[Path, Path, pycolmap.Reconstruction],
                                           tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, gnss, reconstruction = gcp_scene
    points = gcp_points(reconstruction, 3)
    points[2] = (points[2][0], points[2][1][:1] + [("not_registered.png", 10.0, 10.0)])
    gcps = write_gcp_list(tmp_path / "gcp_list.txt", "EPSG:32632", points, INJECTED[:3])
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--gcps", gcps, "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    rows = {row["gcp"]: row for row in s["gcp_points"]}
    assert rows["gcp2"]["triangulated"] is False and rows["gcp2"]["n_usable"] == 1
    assert s["n_gcps_triangulated"] == 2 and s["gcp_rmse_m"] is not None
    assert "ground-control points" in run.stderr


@pytest.mark.parametrize("header", ["WGS84 UTM 32N", "EPSG:32632", "+proj=utm +zone=32 +datum=WGS84 +units=m"])
def test_gcp_headers(tmp_path: Path, header: str) -> None:
    path = tmp_path / "gcp_list.txt"
    path.write_text(f"{header}\n500000 5200000 400 10 20 a.jpg\n500000 5200000 400 30 40 b.jpg\n"
                    "500100 5200000 400 30 40 b.jpg  # unnamed: grouped by coordinates\n")
    gcp_list = parse_gcp_list(path)
    assert gcp_list.crs.to_epsg() == 32632
    assert [o.gcp_name for o in gcp_list.observations] == ["gcp1", "gcp1", "gcp2"]


@pytest.mark.parametrize(("text", "message"), [
    ("EPSG:999999\n1 2 3 4 5 a.jpg\n", "unknown coordinate reference system"),
    ("WGS84 UTM 61N\n1 2 3 4 5 a.jpg\n", "UTM zone 61"),
    ("EPSG:32632\n1 2 3 4 a.jpg\n", "line 2: expected"),
    ("EPSG:32632\n1 2 x 4 5 a.jpg\n", "line 2: not a number"),
    ("EPSG:32632\n", "holds no observation"),
])
def test_bad_gcp_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "gcp_list.txt"
    path.write_text(text)
    with pytest.raises(BadInputError, match=message):
        parse_gcp_list(path)


def test_gcps_without_gnss_fix_the_frame_or_say_why_not(temple_workspace: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """No camera GNSS: the GCPs fix the frame (control similarity); one GCP seen once gives no figure, not an error."""
    path = tmp_path / "gcp_list.txt"
    path.write_text("EPSG:32632\n500000 5200000 400 10 20 templeR0013.png g\n")
    run = run_cli(capsys, "align", temple_workspace, "--reference", DATA / "temple_ring" / "ground_truth" /
                  "colmap_text", "--gcps", path, "--no-depth-profile", "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["gcp_reference"] == "control" and s["n_gcps_triangulated"] == 0
    assert s["control_rmse_m"] is None and "at least 3" in s["control_reason"]
