"""Elevation at surveyed points in ``check``, ``align`` and ``elevation``, on the real bundled sample.

The checkpoints are coordinate-only survey shots on the sample's open ground: 30 of its own
3D points, mapped through align's GNSS similarity into UTM 15N (``tests/georeferenced.py``).
The products are the sample's 3D points as a delivery would hold them
(``tests/elevation_products.py``): a LAZ, a float32 PLY, Entwine Point Tiles and a DSM.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from elevation_products import sample_points_utm, write_dsm, write_ept, write_laz, write_ply
from georeferenced import Sample, read_sample, write_checkpoints, write_survey_points
from helpers import CliRun, assert_one_line_error, run_cli

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "io"))
from opensfm_writer import write_odm_project  # noqa: E402
from test_opensfm import sample_gnss  # noqa: E402

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("check_elevation")

FAST = ("--no-depth-profile", "--json", "-", "-q")


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


@pytest.fixture(scope="module")
def files(sample: Sample, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The survey point files (headed, raised 1 m, headerless PNEZD) and the products."""
    root = tmp_path_factory.mktemp("elevation")
    files = {"shots": root / "shots.csv", "raised": root / "raised.csv", "headerless": root / "headerless.txt"}
    write_survey_points(files["shots"], sample)
    write_survey_points(files["raised"], sample, raise_m=1.0)
    write_survey_points(files["headerless"], sample, header=False)
    points = sample_points_utm(sample)
    files["laz"] = write_laz(root / "cloud.laz", points)
    files["ply32"] = write_ply(root / "utm32.ply", points)
    files["dsm"] = write_dsm(root / "dsm.tif", points)
    return files


def check(capsys: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, dict[str, Any]]:
    run = run_cli(capsys, "check", *args, *FAST)
    assert run.code in (0, 1, 5), run.stderr
    return run.code, run.json()


def entry(document: dict[str, Any], surface: str) -> dict[str, Any]:
    return next(e for e in document["summary"]["elevation"] if e["surface"] == surface)


def test_survey_shots_on_the_sample_pass_its_3d_points(files: dict[str, Path], sample: Sample,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    code, document = check(capsys, "--sample", "--checkpoints", files["shots"])
    points = entry(document, "points3D")
    assert code == 0 and document["summary"]["findings"]["points_3d"] == "PASS"
    assert points["verdict"] == "PASS" and points["n_measured"] == 30 and points["nva"]["n"] == 30
    rows = [r for r in document["summary"]["elevation_points"] if r["surface"] == "points3D"]
    dz = np.array([r["dz_m"] for r in rows])
    assert points["nva"]["rmse_m"] == pytest.approx(float(np.sqrt(np.mean(dz ** 2))), abs=1e-12)
    assert points["nva"]["mean_m"] == pytest.approx(float(dz.mean()), abs=1e-12)
    assert points["nva"]["rmse_m"] < 0.1  # the plane through each shot's neighbours, within 3 m
    headline = next(f["headline"] for f in document["findings"] if f["finding"] == "points_3d")
    assert "NVA RMSE at 30 surveyed check heights" in headline
    assert "products" not in document["summary"]["findings"]  # the sample holds no product
    kinds = document["align"]["summary"]["checkpoint_files"]
    assert kinds == [{"path": str(files["shots"]), "kind": "survey points", "n": 30}]


def test_raised_shots_fail_the_3d_points_with_the_bias_named(files: dict[str, Path],
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    _, good = check(capsys, "--sample", "--checkpoints", files["shots"], "--tolerance", "0.5")
    code, raised = check(capsys, "--sample", "--checkpoints", files["raised"], "--tolerance", "0.5")
    before, after = entry(good, "points3D")["nva"], entry(raised, "points3D")["nva"]
    assert code == 1 and raised["summary"]["findings"]["points_3d"] == "FAIL"
    assert after["mean_m"] == pytest.approx(before["mean_m"] - 1.0, abs=1e-6)  # dz = surface - checkpoint
    headline = next(f["headline"] for f in raised["findings"] if f["finding"] == "points_3d")
    assert f"bias {after['mean_m']:+.3f} m" in headline and "beyond tolerance" in headline
    assert "systematic_bias" in entry(raised, "points3D")["warning_codes"]


def test_a_survey_point_file_leaves_the_frame_as_it_was(files: dict[str, Path]) -> None:
    workspace = load_workspace(sample_workspace())
    plain = align_workspace(workspace, AlignParameters(ReferenceOptions(depth_profile=False))).summary
    shots = align_workspace(workspace, AlignParameters(ReferenceOptions(
        depth_profile=False, checkpoints=(str(files["shots"]),)))).summary
    assert shots["camera_fit"] == plain["camera_fit"] and "gcp_reference" not in shots
    assert shots["similarity"] == plain["similarity"] and shots["cv_rmse_m"] == plain["cv_rmse_m"]
    assert shots["gsd_median_m"] == plain["gsd_median_m"]


def test_headed_and_headerless_files_give_the_same_figures(files: dict[str, Path],
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    _, headed = check(capsys, "--sample", "--checkpoints", files["shots"])
    _, headerless = check(capsys, "--sample", "--checkpoints", files["headerless"], "--checkpoint-crs", "EPSG:32615")
    assert entry(headed, "points3D")["nva"] == entry(headerless, "points3D")["nva"]


def run_elevation(capsys: pytest.CaptureFixture[str], root: Path, *args: str | Path) -> CliRun:
    return run_cli(capsys, "elevation", *args, "-o", root / "holdout_elevation.json", "-q")


def test_elevation_writes_the_json_and_the_control_report(files: dict[str, Path], tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    run = run_elevation(capsys, tmp_path, files["dsm"], files["laz"], "--checkpoints", files["shots"],
                        "--vertical-tolerance", "0.5")
    document = json.loads((tmp_path / "holdout_elevation.json").read_text())
    report = (tmp_path / "holdout_elevation.csv").read_text().splitlines()
    verdicts = {e["surface"]: e["verdict"] for e in document["summary"]["elevation"]}
    assert run.code == {"PASS": 0, "UNVERIFIED": 5, "FAIL": 1}[document["summary"]["verdict"]]
    assert report[0].startswith("surface,name,e,n,z_survey,z_surface,dz_m,code,state")
    assert len(report) == 1 + 2 * 30 and set(verdicts) == {"dsm.tif", "cloud.laz"}
    dsm = entry(document, "dsm.tif")
    assert dsm["kind"] == "dem" and dsm["n_measured"] + dsm["n_steep"] + dsm["n_no_surface"] == 30
    assert dsm["frame"].startswith("WGS 84 / UTM zone 15N")
    raised = run_elevation(capsys, tmp_path, files["dsm"], "--checkpoints", files["raised"],
                           "--vertical-tolerance", "0.5", "--force")
    assert raised.code == 1  # every shot 1 m above the DSM


def test_a_float32_ply_in_utm_reports_its_resolution(files: dict[str, Path], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    run_elevation(capsys, tmp_path, files["ply32"], "--product-crs", "EPSG:32615", "--checkpoints", files["shots"],
                  "--vertical-tolerance", "0.5")
    ply = entry(json.loads((tmp_path / "holdout_elevation.json").read_text()), "utm32.ply")
    assert ply["coordinate_resolution_m"] == 0.5  # float32 steps at northing 5,188,000
    assert "float32_resolution" in ply["warning_codes"]
    assert any("utm32.ply stores float32 coordinates up to 5,188," in w and "steps of 0.5 m" in w
               for w in ply["warnings"])


@pytest.mark.parametrize("extra", [[], ["--vertical-tolerance", "3gsd"]])
def test_elevation_needs_a_vertical_tolerance_in_metres(files: dict[str, Path], tmp_path: Path, extra: list[str],
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    run = run_elevation(capsys, tmp_path, files["dsm"], "--checkpoints", files["shots"], *extra)
    assert_one_line_error(run)
    assert "--vertical-tolerance" in run.stderr and not list(tmp_path.iterdir())


def bad_file(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(("text", "extra", "expected"), [
    ("EPSG:32615\nname,easting,northing,elevation\na,576725.0,5188186.0,high\n", [], "line 3"),
    ("EPSG:32615\nname,easting,northing,elevation\na,576725.0,5188186.0,152.8\na,576726.0,5188187.0,152.9\n",
     [], "'a'"),
    ("a,5188186.0,576725.0,152.8\n", [], "--checkpoint-crs"),
    ("a,5188186.0,576725.0,152.8\nb,5188196.0,576735.0,152.9\n", ["--checkpoint-crs", "EPSG:32615",
                                                                  "--point-order", "PENZD"], "10 km"),
])
def test_bad_survey_point_files_are_one_line(files: dict[str, Path], tmp_path: Path, text: str, extra: list[str],
                                             expected: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = bad_file(tmp_path, "bad.csv", text)
    out = tmp_path / "out"
    out.mkdir()
    run = run_elevation(capsys, out, files["dsm"], "--checkpoints", path, "--vertical-tolerance", "0.5", *extra)
    assert_one_line_error(run)
    assert expected in run.stderr and "np." not in run.stderr and not list(out.iterdir())


def test_a_vertical_datum_whose_geoid_grid_is_missing_is_bad_input(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """NAVD88 heights (EPSG:5703) go to the 3D points' ellipsoidal frame through a geoid grid PROJ lacks here."""
    from pyproj.transformer import TransformerGroup

    if TransformerGroup("EPSG:32615+5703", "EPSG:4979").best_available:
        pytest.skip("this PROJ has the NAVD88 geoid grid")
    path = bad_file(tmp_path, "navd88.csv", "EPSG:32615+5703\nname,easting,northing,elevation\n"
                    "a,576725.0,5188186.0,152.8\nb,576730.0,5188190.0,152.8\n")
    run = run_cli(capsys, "check", "--sample", "--checkpoints", path, "--no-depth-profile", "-o",
                  tmp_path / "out.json", "-q")
    assert_one_line_error(run)
    assert "needs the grid" in run.stderr and not (tmp_path / "out.json").exists()


def test_a_product_that_is_not_a_cloud_or_a_grid_is_bad_input(files: dict[str, Path], tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    other = bad_file(tmp_path, "model.obj", "v 0 0 0\n")
    out = tmp_path / "out"
    out.mkdir()
    run = run_elevation(capsys, out, other, "--checkpoints", files["shots"], "--vertical-tolerance", "0.5")
    assert_one_line_error(run)
    assert "model.obj" in run.stderr and not list(out.iterdir())


@pytest.fixture(scope="module")
def odm_project(sample: Sample, files: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An ODM project of the sample with its own DSM and Entwine Point Tiles (UTM 15N)."""
    project = write_odm_project(load_workspace(sample_workspace()).reconstruction,
                                tmp_path_factory.mktemp("odm") / "project", sample_gnss())
    points = sample_points_utm(sample)
    write_dsm(project / "odm_dem" / "dsm.tif", points)
    write_ept(project / "entwine_pointcloud", points)
    return project


def test_an_odm_projects_products_are_found_and_tested(odm_project: Path, files: dict[str, Path],
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, document = check(capsys, odm_project, "--checkpoints", files["shots"])
    surfaces = {e["surface"]: e for e in document["summary"]["elevation"]}
    assert set(surfaces) == {"points3D", "dsm.tif", "ept.json"}
    assert surfaces["dsm.tif"]["kind"] == "dem" and surfaces["ept.json"]["kind"] == "cloud"
    assert document["summary"]["findings"]["products"] == document["summary"]["products_verdict"]
    assert document["summary"]["products_verdict"] in ("PASS", "UNVERIFIED")
    assert surfaces["dsm.tif"]["nva"]["rmse_m"] < 0.1


def test_found_products_without_checkpoints_are_unverified(odm_project: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    code, document = check(capsys, odm_project)
    assert code == 5 and document["summary"]["findings"]["products"] == "UNVERIFIED"
    finding = next(f for f in document["findings"] if f["finding"] == "products")
    assert finding["headline"] == "products not tested: give --checkpoints"
    code, skipped = check(capsys, odm_project, "--no-products")
    assert "products" not in skipped["summary"]["findings"]
    assert any("products not tested (--no-products)" in note for note in skipped["summary"]["elevation_notes"])


def test_image_marked_checkpoints_test_the_products_and_control_points_never(
        sample: Sample, files: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    gcps = tmp_path / "gcp_list.txt"
    write_checkpoints(gcps, sample, 12, 2, 0.05)
    _, document = check(capsys, "--sample", "--gcps", gcps, "--checkpoints", "cp00,cp01,cp02,cp03,cp04,cp05",
                        "--product", files["dsm"])
    rows = [r for r in document["summary"]["elevation_points"] if r["surface"] == "dsm.tif"]
    states = {r["name"]: r["state"] for r in rows}
    assert len(rows) == 12
    assert {states[f"cp{k:02d}"] for k in range(6, 12)} == {"control"}
    assert all(states[f"cp{k:02d}"] != "control" for k in range(6))


def test_survey_shots_in_a_coarse_datum_warn_on_the_3d_points(files: dict[str, Path], tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    """NAD83 State Plane (EPSG:2251, feet) goes to WGS84 through a 4 m zero shift, which no fit absorbs here."""
    from pyproj import CRS, Transformer

    rows = [line.split(",") for line in files["shots"].read_text().splitlines()[2:]]
    east, north, height = (np.array([float(r[k]) for r in rows]) for k in (1, 2, 3))
    feet = CRS.from_epsg(2251).axis_info[0].unit_conversion_factor
    x, y = Transformer.from_crs("EPSG:32615", "EPSG:2251", always_xy=True).transform(east, north)
    plane = tmp_path / "state_plane.csv"
    plane.write_text("EPSG:2251\nname,easting,northing,elevation\n" + "".join(
        f"{r[0]},{float(x[k])!r},{float(y[k])!r},{float(height[k] / feet)!r}\n" for k, r in enumerate(rows)))
    _, document = check(capsys, "--sample", "--checkpoints", plane)
    points = entry(document, "points3D")
    warning = points["warnings"][points["warning_codes"].index("coarse_datum")]
    assert "NAD83 to WGS 84 (1)" in warning and "stated accuracy 4 m" in warning
    _, plain = check(capsys, "--sample", "--checkpoints", files["shots"])
    assert "coarse_datum" not in entry(plain, "points3D")["warning_codes"]  # WGS84 UTM: exact


def test_a_fused_cloud_is_tested_only_beside_the_scored_model(files: dict[str, Path], tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """COLMAP's dense/fused.ply is in the model frame of dense/sparse: tested when that is the scored model."""
    import shutil

    import pycolmap
    from helpers import rotate_stored_pose
    from test_report_elevation import write_fused

    workspace = shutil.copytree(sample_workspace(), tmp_path / "ws")
    write_fused(workspace)
    _, same = check(capsys, workspace, "--checkpoints", files["shots"])
    fused = entry(same, "fused.ply")
    assert fused["kind"] == "cloud" and fused["frame"].startswith("ENU metres, through the camera similarity")
    assert fused["n_measured"] + fused["n_steep"] + fused["n_no_surface"] == 30
    dense = pycolmap.Reconstruction(str(workspace / "dense" / "sparse"))
    rotate_stored_pose(dense, sorted(dense.image(i).name for i in dense.reg_image_ids())[0], [0.0, 0.0, 1.0])
    dense.write_binary(str(workspace / "dense" / "sparse"))
    _, other = check(capsys, workspace, "--checkpoints", files["shots"])
    assert "fused.ply" not in {e["surface"] for e in other["summary"]["elevation"]}
    assert other["summary"]["products_untested"] == [
        {"product": str(workspace / "dense" / "fused.ply"),
         "reason": "dense/sparse is not the scored model (other images or poses)"}]
    assert other["summary"]["findings"]["products"] == "UNVERIFIED"
