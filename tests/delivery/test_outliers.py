"""The bundled sample with a 10 km error planted in one image's pose prior (in a copy): check names it."""

from __future__ import annotations

import csv
import io
import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli
from test_check import SAMPLE_LSQ_RMSE_M, copy_sample
from tolerance import assert_same_data

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.delivery.report.html import OUTPUT_NAME as REPORT_NAME
from colmap_holdout.io.workspace import load_workspace

#: Degrees of latitude: 0.09 deg is about 10.0 km north.
PLANTED_DLAT = 0.09
#: The sample's nominal consensus RMSE (no outlier: the least-squares fit on all 18 images), derived
#: independently in test_check.py (test_the_kept_sample_figures_are_derived).
NOMINAL_CONSENSUS_RMSE_M = SAMPLE_LSQ_RMSE_M


def plant_prior_error(database: Path, name: str, dlat: float = PLANTED_DLAT) -> None:
    """Move one image's pose prior (WGS84 lat, lon, alt as three float64) by ``dlat`` degrees north."""
    connection = sqlite3.connect(database)
    try:
        row = connection.execute(
            "SELECT pose_priors.pose_prior_id, pose_priors.position FROM pose_priors JOIN images "
            "ON pose_priors.corr_data_id = images.image_id WHERE images.name = ? AND corr_sensor_type = 0",
            (name,)).fetchone()
        position = np.frombuffer(row[1], dtype="<f8").copy()
        position[0] += dlat
        connection.execute("UPDATE pose_priors SET position = ? WHERE pose_prior_id = ?",
                           (position.astype("<f8").tobytes(), row[0]))
        connection.commit()
    finally:
        connection.close()


@pytest.mark.parametrize("planted", ["DJI_0035.JPG", "DJI_0026.JPG"])  # the end of the strip, and its middle
def test_check_names_exactly_the_planted_image(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                               planted: str) -> None:
    root = copy_sample(tmp_path / "ws")
    nominal = align_workspace(load_workspace(root), AlignParameters()).summary
    assert nominal["n_outliers"] == 0 and nominal["outliers"] == []
    assert_same_data(nominal["consensus_rmse_m"], NOMINAL_CONSENSUS_RMSE_M, "consensus_rmse_m")
    plant_prior_error(root / "database.db", planted)

    run = run_cli(capsys, "check", root, "--tolerance", "10", "--json", "-")
    assert run.code == 1, run.stderr
    document = run.json()
    s = document["summary"]
    assert s["verdict"] == "FAIL" and s["findings"]["external_accuracy"] == "FAIL"
    assert s["outliers"] == [planted] and s["n_outliers"] == 1
    assert s["outlier_residuals_m"][0] == pytest.approx(10_000.0, rel=0.01)
    external = document["findings"][2]
    assert planted in external["headline"] and "the camera or its GNSS tag is wrong" in external["headline"]
    align = document["align"]["summary"]
    assert align["consensus_rmse_m"] == pytest.approx(NOMINAL_CONSENSUS_RMSE_M, rel=0.05)
    assert align["n_inliers"] == 17 and align["rmse_m"] > 1000.0  # least squares: kilometres everywhere
    assert align["cv_rmse_m"] < 1.0 and align["n_cv"] == 17
    rows = {row["name"]: row for row in document["align"]["images"]}
    assert [n for n, row in rows.items() if row["outlier"]] == [planted]
    assert rows[planted]["cv_residual_m"] == pytest.approx(10_000.0, rel=0.01)


def test_batch_csv_and_report_show_the_outlier(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    clean = copy_sample(tmp_path / "ws_clean")
    bad = copy_sample(tmp_path / "ws_bad")
    plant_prior_error(bad / "database.db", "DJI_0030.JPG")
    summary = tmp_path / "summary.csv"
    run = run_cli(capsys, "check", str(tmp_path / "ws_*"), "--tolerance", "10", "--summary", summary)
    assert run.code == 1
    rows = {Path(r["workspace"]).name: r for r in csv.DictReader(io.StringIO(summary.read_text()))}
    assert rows["ws_bad"]["verdict"] == "FAIL" and rows["ws_bad"]["n_outliers"] == "1"
    assert rows["ws_bad"]["outliers"] == "DJI_0030.JPG"
    assert rows["ws_clean"]["verdict"] == "PASS" and rows["ws_clean"]["n_outliers"] == "0"
    assert rows["ws_clean"]["outliers"] == "" and float(rows["ws_clean"]["cv_rmse_m"]) < 1.0
    assert "ws_bad: outlier(s) DJI_0030.JPG: the camera or its GNSS tag is wrong" in " ".join(run.stdout.split())

    reused = run_cli(capsys, "check", bad, "--tolerance", "10", "--skip-done")
    assert reused.code == 1 and "reused" in reused.stdout
    stricter = run_cli(capsys, "check", bad, "--tolerance", "10", "--skip-done", "--gnss-accuracy", "0.1")
    assert "reused" not in stricter.stdout  # another sigma: not the same check
    assert json.loads((bad / "holdout_check.json").read_text())["parameters"]["gnss_accuracy_m"] == 0.1

    assert run_cli(capsys, "report", bad, "--tolerance", "10", "-q").code == 0
    page = (bad / REPORT_NAME).read_text()
    assert page.count('class="outlier"') == 1 and "DJI_0030.JPG: outlier" in page
    assert page.index('id="outliers"') < page.index("<h2>Hold-out errors")  # listed first
    assert ">consensus residual</text>" in page  # the map is not coloured by the dragged split fit
    images_table = page[page.index("<h2>Images: GNSS residuals</h2>"):]
    assert images_table.index("DJI_0030.JPG") < images_table.index("DJI_0018.JPG")  # listed first
    assert run_cli(capsys, "report", clean, "--tolerance", "10", "-q").code == 0
    clean_page = (clean / REPORT_NAME).read_text()
    assert 'class="outlier"' not in clean_page and 'id="outliers"' not in clean_page
    assert ">GNSS residual</text>" in clean_page
