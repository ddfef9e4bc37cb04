"""``align --reference``: ground-truth model comparison, and scripts/convert_ground_truth.py."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import DATA, REPO
from helpers import assert_one_line_error, rotate_stored_pose, run_cli
from scipy.spatial.transform import Rotation
from test_align import TRUE_ROTATION, TRUE_SCALE, TRUE_TRANSLATION, synthetic_model

from colmap_holdout.accuracy.reference import EXTENT_FRACTIONS
from colmap_holdout.holdout.metrics import threshold_key

TEMPLE_GT = DATA / "temple_ring" / "ground_truth"
CONVERTER = REPO / "scripts" / "convert_ground_truth.py"


def known_sim3() -> pycolmap.Sim3d:
    return pycolmap.Sim3d(TRUE_SCALE, pycolmap.Rotation3d(TRUE_ROTATION), TRUE_TRANSLATION)


def test_temple_reference_gives_millimetre_centre_errors(temple_workspace: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "align", temple_workspace, "--reference", TEMPLE_GT / "colmap_text",
                  "--ref-thresholds", "0.001,0.002,0.005", "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["n_ref_common"] == 19 and s["n_ref_missing"] == 0
    assert 1e-5 < s["median_centre_err"] < 0.005  # metres: millimetres
    assert s["max_centre_err"] < 0.01
    assert s["median_rot_err_deg"] < 2.0
    assert s["ref_thresholds"] == [0.001, 0.002, 0.005] and s["ref_thresholds_derived"] is False
    assert s["centre_mAA_by_threshold"]["0.005"] == 1.0
    assert s["n_ref_oos"] == 2 and s["ref_oos_median_centre_err"] < 0.01
    assert s["sample_of"]["ref_oos_median_centre_err"] == "out_of_sample"
    rows = run.json()["images"]
    assert all(row["ref_centre_err"] < 0.01 for row in rows)
    assert sum("ref_oos_centre_err" in row for row in rows) == 2
    assert "median centre error" in run.stderr


def test_synthetic_reference_exact_and_injected_rotation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    reference = pycolmap.Reconstruction(reconstruction)
    reference.transform(known_sim3())
    name = sorted(reference.images[i].name for i in reference.reg_image_ids())[3]
    rotate_stored_pose(reference, name, [0.0, 2.0, 0.0])  # 2 degrees, centre moves only through t
    image = reference.find_image_with_name(name)
    # keep the centre where it was: only the orientation is wrong
    centre = TRUE_SCALE * TRUE_ROTATION @ reconstruction.find_image_with_name(name).projection_center() \
        + TRUE_TRANSLATION
    pose = image.cam_from_world()
    fixed = pycolmap.Rigid3d(pose.rotation, -pose.rotation.matrix() @ centre)
    reference.frame(image.frame_id).set_cam_from_world(image.camera_id, fixed)
    (tmp_path / "ref").mkdir()
    reference.write_text(str(tmp_path / "ref"))
    run = run_cli(capsys, "align", root, "--reference", tmp_path / "ref", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["ref_scale"] == pytest.approx(TRUE_SCALE, rel=1e-9)
    assert s["max_centre_err"] < 1e-6 and s["centre_mAA"] == 1.0
    assert s["median_rot_err_deg"] < 1e-6
    rows = {row["name"]: row for row in run.json()["images"]}
    assert rows[name]["ref_rot_err_deg"] == pytest.approx(2.0, abs=1e-6)
    assert s["ref_thresholds_derived"] is True
    assert s["ref_thresholds"] == pytest.approx([f * s["ref_extent"] for f in EXTENT_FRACTIONS])
    assert set(s["centre_mAA_by_threshold"]) == {threshold_key(t) for t in s["ref_thresholds"]}


def test_reference_with_too_few_common_names(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, _ = synthetic_model(tmp_path / "ws")
    run = run_cli(capsys, "align", root, "--reference", TEMPLE_GT / "colmap_text", "--json", "-")
    assert_one_line_error(run)
    assert "only 0 registered image names are common" in run.stderr


def test_convert_middlebury_matches_the_shipped_model(tmp_path: Path) -> None:
    subset = tmp_path / "subset"
    done = subprocess.run([sys.executable, CONVERTER, "middlebury", TEMPLE_GT / "templeR_par.txt", subset,
                           "--images", DATA / "temple_ring" / "images"], capture_output=True, text=True, check=True)
    assert "19 posed images, 1 camera(s)" in done.stdout  # only the images present, sizes read from them
    output = tmp_path / "gt"
    done = subprocess.run([sys.executable, CONVERTER, "middlebury", TEMPLE_GT / "templeR_par.txt", output,
                           "--size", "640x480"], capture_output=True, text=True, check=True)
    assert "47 posed images, 1 camera(s)" in done.stdout
    converted = pycolmap.Reconstruction(str(output))
    shipped = pycolmap.Reconstruction(str(TEMPLE_GT / "colmap_text"))
    by_name = {image.name: image for image in converted.images.values()}
    for image in shipped.images.values():
        a, b = by_name[image.name].cam_from_world(), image.cam_from_world()
        assert np.allclose(a.rotation.matrix(), b.rotation.matrix(), atol=1e-12)
        assert np.allclose(a.translation, b.translation, atol=1e-12)
    camera = converted.cameras[1]
    assert (camera.width, camera.height) == (640, 480)
    assert camera.params.tolist() == pytest.approx([1520.4, 1525.9, 302.32, 246.87])


def test_convert_strecha_cameras(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    folder = tmp_path / "cams"
    folder.mkdir()
    expected = {}
    for index in range(4):
        r_world_to_cam = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        centre = rng.normal(size=3) * 5
        name = f"{index:04d}.png"
        expected[name] = (r_world_to_cam, centre)
        k = "2759.48 0 1520.69\n0 2764.16 1006.81\n0 0 1\n"
        r_rows = "\n".join(" ".join(f"{v!r}" for v in row) for row in r_world_to_cam.T.tolist())
        (folder / f"{name}.camera").write_text(f"{k}0 0 0\n{r_rows}\n{' '.join(map(repr, centre.tolist()))}\n"
                                               "3072 2048\n")
    output = tmp_path / "gt"
    subprocess.run([sys.executable, CONVERTER, "strecha", folder, output], capture_output=True, text=True, check=True)
    converted = pycolmap.Reconstruction(str(output))
    assert converted.num_reg_images() == 4 and converted.num_cameras() == 1
    for image in converted.images.values():
        r, centre = expected[image.name]
        assert np.allclose(image.cam_from_world().rotation.matrix(), r, atol=1e-12)
        assert np.allclose(image.projection_center(), centre, atol=1e-10)
    assert converted.cameras[1].params.tolist() == pytest.approx([2759.48, 2764.16, 1520.69, 1006.81])


def test_convert_rejects_bad_input(tmp_path: Path) -> None:
    bad = tmp_path / "bad_par.txt"
    bad.write_text("1\nimg.png 1 0 0 0 1 0 0 0\n")
    done = subprocess.run([sys.executable, CONVERTER, "middlebury", bad, tmp_path / "out", "--size", "640x480"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "expected 21 numbers" in done.stderr
