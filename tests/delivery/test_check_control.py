"""``check`` on GCP checkpoints: a delivery in its survey CRS, and OpenSfM / ODM deliveries with no camera GNSS.

The bundled sample is georeferenced in UTM 15N the way COLMAP's model_aligner does it and
written without its database (no camera GNSS); its checkpoints are its own 3D points,
surveyed with 5 cm of seeded noise (``tests/georeferenced.py``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
import pytest
from georeferenced import Sample, georeferenced_copy, read_sample, utm_delivery, write_checkpoints
from helpers import run_cli

from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "io"))
from opensfm_writer import write_dataset, write_odm_project  # noqa: E402

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("check_control")

NOISE_M = 0.05
SEED = 2


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


def check(capsys: pytest.CaptureFixture[str], *args: str | Path) -> tuple[int, dict[str, Any]]:
    run = run_cli(capsys, "check", *args, "--tolerance", "0.5", "--no-depth-profile", "--json", "-", "-q")
    assert run.code in (0, 1, 5), run.stderr
    return run.code, run.json()


def verdicts(document: dict[str, Any]) -> tuple[str, str]:
    findings = document["summary"]["findings"]
    return findings["external_accuracy"], findings["points_3d"]


def test_delivery_in_utm_is_accepted_on_its_checkpoints_alone(sample: Sample, tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    utm = utm_delivery(tmp_path / "utm", sample)  # no database, no images: no camera GNSS at all
    good, shifted = tmp_path / "checkpoints.txt", tmp_path / "shifted.txt"
    write_checkpoints(good, sample, 12, SEED, NOISE_M)
    write_checkpoints(shifted, sample, 12, SEED, NOISE_M, shift_enu=dict.fromkeys(range(12), np.array([0.0, 1.0, 0])))
    _, document = check(capsys, utm, "--model-frame", "EPSG:32615", "--gcps", good)
    s = document["align"]["summary"]
    assert verdicts(document) == ("PASS", "PASS") and s["gcp_reference"] == "model_frame"
    assert s["n_checkpoints"] == 12 and s["checkpoint_rmse_m"] < 0.2
    assert "judged: 12 checkpoints (control: 0 points)" in document["findings"][2]["lines"]
    assert any("judged as a checkpoint" in note for note in document["align"]["notes"])
    # the declared frame gives metres and an up axis: the survey data are the sample's own, in metres
    sample_gsd = run_cli(capsys, "align", sample_workspace(), "--no-depth-profile", "--json", "-").json()["summary"]
    assert s["survey_data_units"] == sample_gsd["survey_data_units"] == "m"
    assert s["gsd_median_m"] == pytest.approx(sample_gsd["gsd_median_m"], rel=0.01)
    assert s["overlap_ge5_share"] == pytest.approx(sample_gsd["overlap_ge5_share"], abs=0.05)
    _, moved = check(capsys, utm, "--model-frame", "EPSG:32615", "--gcps", shifted)
    assert verdicts(moved) == ("FAIL", "FAIL")
    assert moved["align"]["summary"]["checkpoint_rmse_m"] == pytest.approx(1.0, abs=0.1)


def test_opensfm_dataset_without_gps_is_checked_through_the_control_similarity(
        sample: Sample, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_dataset(load_workspace(sample_workspace()).reconstruction, tmp_path / "dataset")  # no exif: no GPS
    write_checkpoints(tmp_path / "dataset" / "gcp_list.txt", sample, 12, SEED, NOISE_M)
    _, document = check(capsys, tmp_path / "dataset")
    s = document["align"]["summary"]
    assert document["inputs"]["format"] == "opensfm" and s["gcp_reference"] == "control" and s["n_common"] == 0
    assert verdicts(document) == ("PASS", "PASS") and s["gcp_cv_rmse_m"] < 0.2


def test_odm_own_gcps_are_in_sample_and_checkpoints_beside_them_decide(
        sample: Sample, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    enu = LocalFrame(*sample.enu_origin).enu(sample.lat, sample.lon, sample.h)
    copy = georeferenced_copy(tmp_path / "colmap", sample.centres, enu)
    project = write_odm_project(pycolmap.Reconstruction(str(copy / "sparse" / "0")), tmp_path / "project", None,
                                sample.enu_origin)
    write_checkpoints(project / "gcp_list.txt", sample, 12, SEED, NOISE_M)
    code, own = check(capsys, project)
    s = own["align"]["summary"]
    assert own["inputs"]["format"] == "odm" and s["gcp_reference"] == "model_frame" and s["gcp_in_sample"]
    assert code == 5 and verdicts(own)[0] == "UNVERIFIED" and "in-sample" in own["findings"][2]["headline"]
    assert s["checkpoint_rmse_m"] is None and s["control_rmse_m"] < 0.2 and s["n_control"] == 12
    assert s["gcp_rmse_m"] is None  # never the in-sample control points (SPEC: gcp_rmse_m)
    assert own["findings"][3]["verdict"] != "PASS"
    assert own["inputs"]["gcps"] == str(project / "gcp_list.txt")  # found: the project's own, used unasked
    run = run_cli(capsys, "check", project, "--tolerance", "0.5", "--no-depth-profile", "--output", tmp_path / "c.json")
    named = (f"images folder: {project / 'images'} GCPs: {project / 'gcp_list.txt'} (found, not given: the ODM "
             "project's own (in-sample: ODM fitted the model to it))")
    assert "".join(named.split()) in "".join(run.stdout.split())  # one line each (rich folds long paths)
    checkpoints = tmp_path / "checkpoints.txt"
    write_checkpoints(checkpoints, sample, 5, SEED + 1, NOISE_M, prefix=None)
    _, beside = check(capsys, project, "--checkpoints", checkpoints)
    b = beside["align"]["summary"]
    assert verdicts(beside) == ("PASS", "PASS") and (b["n_checkpoints"], b["n_control"]) == (5, 12)
    assert sorted(row["gcp"] for row in b["gcp_points"] if row["role"] == "checkpoint") == [
        f"chk{k}" for k in range(1, 6)]


def test_odm_own_gcps_with_camera_gnss_never_fill_gcp_rmse(sample: Sample, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    """With camera GNSS too, the project's own (in-sample) GCPs are reported as control, never as gcp_rmse_m."""
    from test_opensfm import sample_gnss

    enu = LocalFrame(*sample.enu_origin).enu(sample.lat, sample.lon, sample.h)
    copy = georeferenced_copy(tmp_path / "colmap", sample.centres, enu)
    project = write_odm_project(pycolmap.Reconstruction(str(copy / "sparse" / "0")), tmp_path / "project",
                                sample_gnss(), sample.enu_origin)
    write_checkpoints(project / "gcp_list.txt", sample, 12, SEED, NOISE_M)
    code, own = check(capsys, project)
    s = own["align"]["summary"]
    assert s["n_common"] == 18 and s["gcp_in_sample"] and s["gcp_reference"] == "model_frame"
    assert s["control_rmse_m"] < 0.2 and s["n_control"] == 12 and s["checkpoint_rmse_m"] is None
    assert s["gcp_rmse_m"] is None  # SPEC: gcp_rmse_m never includes control points
    assert code == 5 and own["findings"][3]["verdict"] == "UNVERIFIED"
    completeness = own["findings"][0]["lines"][0]
    assert completeness == "registration rate: 1.000 (18/18 images of the project in the scored model)"
    assert "GCP checkpoints: none, only the delivery's own GCPs (in-sample: ODM fitted the model to them); name " \
           "checkpoints or give them in their own file (--checkpoints)" in own["findings"][3]["lines"]
