"""``check --model-frame``: a georeferenced delivery shifted 3 m east passes the fitted check and fails as delivered."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from georeferenced import make_copies, read_sample
from helpers import run_cli

from colmap_holdout.delivery.check import judged_figure


@pytest.fixture(scope="module")
def copies(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return make_copies(read_sample(), tmp_path_factory.mktemp("delivered"))


def test_check_fails_the_shifted_delivery_only_as_delivered(copies: dict[str, Path], tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    fitted = run_cli(capsys, "check", copies["shifted"], "--tolerance", "1", "--output", tmp_path / "fitted.json")
    assert fitted.code == 0, fitted.stderr  # the fitted check alone cannot see the shift
    document = json.loads((tmp_path / "fitted.json").read_text())
    assert document["summary"]["findings"]["external_accuracy"] == "PASS"
    assert document["summary"]["delivered_rmse_m"] is None
    delivered = run_cli(capsys, "check", copies["shifted"], "--tolerance", "1", "--model-frame", "ecef",
                        "--output", tmp_path / "delivered.json")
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
    fitted = {"oos_rmse_m": 0.5, "n_oos": 2, "delivered_rmse_m": None}
    assert judged_figure(fitted) == ("GNSS out-of-sample RMSE over 2 held-out images", 0.5)
    delivered = {**fitted, "delivered_rmse_m": 3.0, "delivered_frame": "ecef", "n_delivered": 18}
    assert judged_figure(delivered) == ("GNSS RMSE as delivered (ecef, no fit) over 18 images", 3.0)
    assert judged_figure({}) is None
