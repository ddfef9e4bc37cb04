"""``check --model-frame``: a georeferenced delivery shifted 3 m east passes the fitted check and fails as delivered."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from georeferenced import make_copies, read_sample, write_checkpoints
from helpers import run_cli

from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.delivery.findings.external import judged_figure
from colmap_holdout.delivery.report.html import survey_section

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("check_delivered")


@pytest.fixture(scope="module")
def copies(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return make_copies(read_sample(), tmp_path_factory.mktemp("delivered"))


def test_check_fails_the_shifted_delivery_only_as_delivered(copies: dict[str, Path], tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    fitted = run_cli(capsys, "check", copies["shifted"], "--tolerance", "1", "--no-depth-profile", "--output",
                     tmp_path / "fitted.json")
    assert fitted.code == 5, fitted.stderr  # the fitted check alone cannot see the shift (3D points: UNVERIFIED)
    document = json.loads((tmp_path / "fitted.json").read_text())
    assert document["summary"]["findings"]["external_accuracy"] == "PASS"
    assert document["summary"]["delivered_rmse_m"] is None
    delivered = run_cli(capsys, "check", copies["shifted"], "--tolerance", "1", "--no-depth-profile",
                        "--model-frame", "ecef", "--output", tmp_path / "delivered.json")
    assert delivered.code == 1, delivered.stderr
    document = json.loads((tmp_path / "delivered.json").read_text())
    s = document["summary"]
    assert s["verdict"] == "FAIL" and s["findings"]["external_accuracy"] == "FAIL"
    assert s["delivered_rmse_m"] == pytest.approx(3.03, abs=0.05)
    external = next(f for f in document["findings"] if f["finding"] == "external_accuracy")
    assert "as delivered (ecef, no fit)" in external["headline"]
    assert external["evidence"]["delivered_bias_enu_m"][0] == pytest.approx(3.0, abs=0.1)
    assert document["parameters"]["model_frame"] == "ecef"
    assert "survey statistics: cameras against GNSS" in delivered.stdout  # the survey table on the terminal
    assert "mean (bias) m" in delivered.stdout


def test_judged_figure_prefers_the_delivered_rmse() -> None:
    fitted = {"cv_rmse_m": 0.5, "n_cv": 18, "oos_rmse_m": 0.6, "n_oos": 2, "delivered_rmse_m": None}
    assert judged_figure(fitted) == ("cv_rmse_m", "GNSS cross-validation RMSE over 18 images, each out of sample",
                                     0.5)  # every image out of sample, not the split's two
    delivered = {**fitted, "delivered_rmse_m": 3.0, "delivered_frame": "ecef", "n_delivered": 18}
    assert judged_figure(delivered) == ("delivered_rmse_m", "GNSS RMSE as delivered (ecef, no fit) over 18 images",
                                        3.0)
    assert judged_figure({}) is None


def test_skip_done_keeps_the_model_frame_apart(copies: dict[str, Path], tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    root = tmp_path / "ws"
    shutil.copytree(copies["ecef"], root)
    options = ("--tolerance", "1", "--no-depth-profile", "--model-frame", "ECEF", "--checkpoint-accuracy", "0.02,0.03",
               "--skip-done")
    first = run_cli(capsys, "check", root, *options)
    assert first.code == 5 and "wrote" in first.stdout, first.stderr
    parameters = json.loads((root / "holdout_check.json").read_text())["parameters"]
    assert parameters["model_frame"] == "ecef" and parameters["checkpoint_accuracy"] == [0.02, 0.03]
    again = run_cli(capsys, "check", root, *options)
    assert again.code == 5 and "reused" in again.stdout
    fitted = run_cli(capsys, "check", root, "--tolerance", "1", "--no-depth-profile", "--checkpoint-accuracy",
                     "0.02,0.03", "--skip-done")
    assert fitted.code == 5 and "reused" not in fitted.stdout
    assert json.loads((root / "holdout_check.json").read_text())["summary"]["delivered_rmse_m"] is None


def test_report_shows_the_survey_tables(copies: dict[str, Path], tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    page_path = tmp_path / "report.html"
    run = run_cli(capsys, "report", copies["shifted"], "--tolerance", "1", "--no-depth-profile",
                  "--model-frame", "ecef", "--output", page_path)
    assert run.code == 0, run.stderr
    page = page_path.read_text()
    assert '<h2 id="survey">' in page and '<h3 id="survey_delivered">cameras against GNSS, as delivered (no fit)' \
        in page
    assert '<tr><td>X / E error</td><td class="num">3.0000</td>' in page
    assert "RMSE_H / RMSE_V / RMSE_3D" in page and "NSSDA 95%" in page and "systematic offset of 3 m east" in page
    assert "<th>as delivered (m)</th>" in page
    assert "<script" not in page.lower()


def test_every_survey_block_is_rendered() -> None:
    """Blocks another part adds (``survey_cv``, or one this page has never heard of) render the same way."""
    vectors = [[0.1, -0.2, 0.3], [0.0, 0.1, -0.1], [-0.1, 0.1, -0.2]]
    summary = {"survey_cv": survey_statistics(vectors, what="cameras (CV)").to_dict(),
               "survey_new_kind": survey_statistics(vectors, (0.01, 0.02), what="new kind").to_dict(),
               "survey_broken": None}
    page = survey_section(summary)
    assert '<h3 id="survey_cv">cameras against GNSS, cross-validated' in page
    assert '<h3 id="survey_new_kind">new kind</h3>' in page and "product RMSE_H / RMSE_V" in page
    assert "survey_broken" not in page
    assert page.count("<tr><td>Z / U error</td>") == 2
    assert survey_section({"rmse_m": 1.0}) == ""


def test_check_judges_gcps_as_delivered(copies: dict[str, Path], tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    gcps = tmp_path / "gcp_list.txt"
    write_checkpoints(gcps, read_sample(), 25, 5)
    run = run_cli(capsys, "check", copies["shifted"], "--tolerance", "1", "--no-depth-profile", "--model-frame", "ecef",
                  "--gcps", gcps, "--json", "-")
    assert run.code == 1, run.stderr
    document = run.json()
    points = next(f for f in document["findings"] if f["finding"] == "points_3d")  # the checkpoints judge the points
    gcp_line = next(line for line in points["lines"] if line.startswith("GCP RMSE as delivered (ecef, no fit)"))
    assert float(gcp_line.split(": ")[-1].removesuffix(" m")) == pytest.approx(3.0, abs=0.05)
    assert points["evidence"]["gcp_delivered_rmse_m"] == pytest.approx(3.0, abs=0.05) and points["verdict"] == "FAIL"
    survey = document["align"]["summary"]
    assert {"survey_gcp", "survey_gcp_delivered", "survey_delivered"} <= set(survey)
