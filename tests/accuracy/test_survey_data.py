"""The survey quality report's figures: GSD, tie points and track lengths, the overlap grid, the orientation
against the gimbal record; on the bundled sample (direct counts from the model) and on exact synthetic scenes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import DATA
from scipy.spatial.transform import Rotation

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.survey_data.fields import MODEL_UNITS, NO_GRID, SurveyDataRequest, survey_data_fields
from colmap_holdout.accuracy.survey_data.lines import orientation_warnings
from colmap_holdout.accuracy.survey_data.orientation import orientation_against_record, recorded_rotations
from colmap_holdout.accuracy.survey_data.overlap import map_counts, overlap_grid
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("survey_data")

BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"
BACKWARDS = [f"DJI_00{n}.JPG" for n in range(24, 30)]
#: cam_from_enu of a nadir camera, image top to the north: x east, y south, z down.
NADIR = np.diag([1.0, -1.0, -1.0])


@pytest.fixture(scope="module")
def sample_align() -> dict:
    """align on the sample (no depth profile), with its images when they are there."""
    images = BRIGHTON_IMAGES if BRIGHTON_IMAGES.is_dir() else None
    workspace = load_workspace(sample_workspace(), image_path=images)
    result = align_workspace(workspace, AlignParameters(ReferenceOptions(depth_profile=False)))
    return {"summary": result.summary, "rows": {row["name"]: row for row in result.rows}}


def test_sample_gsd_equals_a_direct_computation(sample_align: dict) -> None:
    s = sample_align["summary"]
    model = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    per_image = {}
    for image in model.images.values():
        pose = image.cam_from_world()
        depths = [(pose * model.point3D(p.point3D_id).xyz)[2] for p in image.get_observation_points2D()]
        per_image[image.name] = s["scale"] * np.median(depths) / model.camera(image.camera_id).mean_focal_length()
    assert s["survey_data_units"] == "m"
    assert s["gsd_median_m"] == pytest.approx(np.median(list(per_image.values())), rel=0.01)
    assert s["gsd_median_m"] == pytest.approx(0.0166, abs=0.0001)  # ODM reports 1.6 cm for the same flight
    assert s["gsd_p10_m"] < s["gsd_median_m"] < s["gsd_p90_m"]
    for name, value in per_image.items():
        assert sample_align["rows"][name]["gsd_m"] == pytest.approx(value, rel=1e-9)


def test_sample_tie_points_and_tracks_equal_direct_counts(sample_align: dict) -> None:
    s = sample_align["summary"]
    model = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    lengths = np.array([point.track.length() for point in model.points3D.values()])
    expected = {str(n): int((lengths == n).sum()) for n in range(2, 10)} | {"10+": int((lengths >= 10).sum())}
    assert s["track_length_histogram"] == expected
    assert s["mean_track_length"] == pytest.approx(lengths.mean())
    ties = {image.name: image.num_points3D for image in model.images.values()}
    assert (s["tie_points_min"], s["tie_points_median"], s["tie_points_max"]) == (
        min(ties.values()), float(np.median(list(ties.values()))), max(ties.values()))
    assert all(sample_align["rows"][name]["tie_points"] == n for name, n in ties.items())
    assert s["n_weakly_tied"] == 0  # the fewest is 106


def test_sample_overlap_grid(sample_align: dict) -> None:
    s = sample_align["summary"]
    assert s["overlap_cell_m"] == pytest.approx(100 * s["gsd_median_m"])  # above 1/200 of the block
    shares = [s[k] for k in ("overlap_share_1", "overlap_share_2", "overlap_share_3_4", "overlap_ge5_share")]
    assert sum(shares) == pytest.approx(1.0)
    counts = np.array(map_counts(s["overlap_map"]))
    assert s["area_covered_m2"] == pytest.approx((counts >= 1).sum() * s["overlap_cell_m"] ** 2)
    assert s["overlap_median"] == np.median(counts[counts >= 1]) and s["overlap_max"] <= 18
    assert 0.005e6 < s["area_covered_m2"] < 0.012e6  # ODM: 0.007 km2


@pytest.mark.skipif(not BRIGHTON_IMAGES.is_dir(), reason="the sample's images (../shared/data/brighton_beach) "
                    "are not here")
def test_sample_orientation_names_the_line_flown_backwards(sample_align: dict) -> None:
    s, rows = sample_align["summary"], sample_align["rows"]
    assert s["orientation_outliers"] == BACKWARDS and s["n_orientation_outliers"] == 6
    assert [run["names"] for run in s["orientation_runs"]] == [BACKWARDS]
    others = [row for name, row in rows.items() if name not in BACKWARDS]
    assert len(others) == 12
    assert all(2.0 <= row["orientation_error_deg"] <= 4.2 for row in others)
    assert max(row["orientation_error_after_bias_deg"] for row in others) == pytest.approx(5.2, abs=0.2)
    assert all(176.5 <= rows[name]["orientation_error_deg"] <= 178.7 for name in BACKWARDS)
    assert s["orientation_n_bias"] == 12 and s["orientation_bias_deg"] < 4
    assert orientation_warnings(s)[0].startswith(
        "DJI_0024.JPG-DJI_0029.JPG (6 consecutive) disagree with the gimbal record by 178 degrees: a line flown "
        "backwards, or the record is wrong")


def test_without_a_reference_model_units_and_no_grid() -> None:
    workspace = load_workspace(sample_workspace())
    summary, rows = survey_data_fields(workspace.reconstruction, workspace.scored.path, None, SurveyDataRequest())
    assert summary["survey_data_units"] == MODEL_UNITS and summary["overlap_reason"] == NO_GRID
    assert summary["gsd_median_m"] == pytest.approx(0.0166 / 8.58, rel=0.01)  # the sample's scale is 8.58 m/unit
    assert "overlap_map" not in summary and summary["n_orientation_outliers"] is None
    assert all(row["low_overlap"] is None for row in rows.values())


def attitudes(n: int, rng: np.random.Generator) -> np.ndarray:
    """(yaw, pitch, roll) records of a nadir flight: lines flown both ways, pitch -90."""
    yaw = np.where(np.arange(n) // 10 % 2 == 0, 30.0, -150.0) + rng.normal(0, 1, n)
    return np.column_stack([yaw, np.full(n, -90.0) + rng.normal(0, 0.5, n), rng.normal(0, 0.5, n)])


def test_a_planted_attitude_is_named_alone() -> None:
    rng = np.random.default_rng(3)
    record = attitudes(60, rng)
    bias = Rotation.from_euler("z", 4, degrees=True).as_matrix()
    model = bias @ recorded_rotations(record)
    planted = record.copy()
    planted[17, 0] += 30.0  # the record of image 17 is 30 degrees off in yaw
    names = [f"img{i:03d}.jpg" for i in range(60)]
    result = orientation_against_record(names, model, recorded_rotations(planted), 10.0, [float(i) for i in range(60)])
    s = result.summary()
    assert s["orientation_outliers"] == ["img017.jpg"] and s["orientation_runs"] == []
    assert s["orientation_outlier_errors_deg"][0] == pytest.approx(30.0, abs=4.5)
    assert s["orientation_bias_deg"] == pytest.approx(4.0, abs=1e-6)
    assert s["orientation_heading_bias_deg"] == pytest.approx(4.0, abs=1e-6)
    assert s["orientation_error_after_bias_max_deg"] == pytest.approx(30.0, abs=1e-6)
    assert orientation_warnings(s)[0].startswith("img017.jpg disagrees with the gimbal record by 26 degrees")  # before


def test_no_false_outlier_over_50_seeds_of_2_degree_noise() -> None:
    """The attitude noise is a rotation of 2 degrees (sigma) about each camera axis; 50 x 80 images."""
    names = [f"img{i:03d}.jpg" for i in range(80)]
    worst = 0.0
    for seed in range(50):
        rng = np.random.default_rng(100 + seed)
        recorded = recorded_rotations(attitudes(80, rng))
        noise = Rotation.from_rotvec(rng.normal(0.0, np.radians(2.0), (80, 3))).as_matrix()  # 2 deg about each axis
        result = orientation_against_record(names, recorded @ noise, recorded, 10.0)
        assert not result.outliers.any(), seed
        worst = max(worst, float(result.after_bias_deg.max()))
    assert 4.0 < worst < 10.0


def nadir_camera(model: str = "PINHOLE", params: tuple[float, ...] = (1000.0, 1000.0, 500.0, 375.0),
                 size: tuple[int, int] = (1000, 750)) -> pycolmap.Camera:
    return pycolmap.Camera(model=model, width=size[0], height=size[1], params=list(params), camera_id=1)


def test_lawnmower_overlap_counts_known_footprints_exactly() -> None:
    """Nadir pinhole cameras 50 m up: each footprint is the rectangle |dx| < 25 m, |dy| < 18.75 m."""
    centres = np.array([[x, y, 50.0] for x in (0.0, 30.0, 60.0, 90.0) for y in np.arange(0.0, 91.0, 15.0)])
    axis = np.arange(-40.3, 130.31, 1.0)
    ground = np.array([[e, n, 0.0] for e in axis for n in axis])
    grid = overlap_grid(ground, [nadir_camera()], np.zeros(len(centres), dtype=np.int64),
                        np.repeat(NADIR[None], len(centres), axis=0), centres, 50.0 / 1000.0)
    assert grid.side_m == pytest.approx(5.0)  # 100 GSD
    rows, cols = grid.counts.shape
    east = grid.origin[0] + grid.side_m * (np.arange(cols) + 0.5)
    north = grid.origin[1] + grid.side_m * (np.arange(rows) + 0.5)
    dx = east[None, None, :] - centres[:, 0, None, None]
    dy = north[None, :, None] - centres[:, 1, None, None]
    inside = (np.abs(dx) < 25.0) & (np.abs(dy) < 18.75)
    assert np.min(np.abs(np.abs(dx) - 25.0)) > 0.1 and np.min(np.abs(np.abs(dy) - 18.75)) > 0.1  # no centre on an edge
    np.testing.assert_array_equal(grid.counts, inside.sum(axis=0))
    assert grid.counts.max() >= 5 and (grid.counts == 0).any()
    s = grid.summary()
    assert s["area_covered_m2"] == pytest.approx((inside.sum(axis=0) >= 1).sum() * 25.0)
    assert grid.overlap_at(np.array([[45.0, 45.0], [-39.0, -39.0], [500.0, 0.0]])).tolist() == [
        int(inside.sum(axis=0)[int((45 - grid.origin[1]) // 5), int((45 - grid.origin[0]) // 5)]), 0, 0]


def test_distortion_does_not_fold_far_cells_into_the_frame() -> None:
    """k1 = -0.1: a point 72 degrees off-axis lands inside a 4000 x 3000 image, but its ray does not come back."""
    camera = nadir_camera("SIMPLE_RADIAL", (3000.0, 2000.0, 1500.0, -0.1), (4000, 3000))
    folded = camera.img_from_cam(np.array([np.tan(np.radians(72.0)), 0.0, 1.0]))
    assert folded is not None and 0 <= folded[0] < 4000  # the fold is real
    axis = np.arange(-60.0, 60.01, 0.5)
    ground = np.array([[e, n, 0.0] for e in axis for n in axis])
    centre = np.array([[0.0, 0.0, 10.0]])
    grid = overlap_grid(ground, [camera], np.zeros(1, dtype=np.int64), NADIR[None], centre, 10.0 / 3000.0)
    rows, cols = grid.counts.shape
    east = grid.origin[0] + grid.side_m * (np.arange(cols) + 0.5)
    north = grid.origin[1] + grid.side_m * (np.arange(rows) + 0.5)
    x, y = east[None, :] / 10.0, -north[:, None] / 10.0
    r2 = x ** 2 + y ** 2
    u, v = 3000.0 * x * (1 - 0.1 * r2) + 2000.0, 3000.0 * y * (1 - 0.1 * r2) + 1500.0
    lands = (u >= 0) & (u < 4000) & (v >= 0) & (v < 3000)
    true_view = lands & (r2 < 1.0 / 0.3)  # the monotonic branch of the distortion
    assert (lands & ~true_view).sum() > 100  # many far cells would fold in without the round trip
    np.testing.assert_array_equal(grid.counts, true_view.astype(int))
    assert grid.counts[r2 > np.tan(np.radians(62.0)) ** 2].sum() == 0


def test_an_odm_project_has_the_survey_data_of_the_colmap_sample(tmp_path: Path) -> None:
    """An ODM delivery keeps its points as tables, not pycolmap points: its survey data come from the tables."""
    from opensfm_writer import write_odm_project
    from test_opensfm import sample_gnss

    project = write_odm_project(load_workspace(sample_workspace()).reconstruction, tmp_path / "p", sample_gnss())
    options = AlignParameters(ReferenceOptions(depth_profile=False))
    odm = align_workspace(load_workspace(project), options).summary
    colmap = align_workspace(load_workspace(sample_workspace()), options).summary
    assert odm["survey_data_units"] == "m" and odm["survey_data_reason"] is None
    for key in ("gsd_median_m", "tie_points_median", "track_length_histogram", "overlap_ge5_share",
                "area_covered_m2"):
        assert odm[key] == pytest.approx(colmap[key], rel=1e-9), key
