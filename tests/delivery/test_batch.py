"""Batch ``check``: many workspaces, one broken, a process pool, the summary CSV and the exit rule."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from pathlib import Path

import pytest
from helpers import run_cli
from test_check import SAMPLE_CV_RMSE_M, SAMPLE_OOS_RMSE_M
from tolerance import assert_same_data

from colmap_holdout.delivery.batch import BatchRow, expand_workspaces, sort_rows, worst_verdict
from colmap_holdout.io.parallel import InlineExecutor, ProcessExecutor, TaskOutcome
from colmap_holdout.sample import sample_workspace


def sample_copies(root: Path, count: int) -> list[Path]:
    """``count`` private copies of the bundled sample."""
    source = sample_workspace()
    folders = []
    for index in range(count):
        folder = root / f"ws{index:02d}"
        folder.mkdir(parents=True)
        shutil.copy2(source / "database.db", folder / "database.db")
        shutil.copytree(source / "sparse", folder / "sparse")
        folders.append(folder)
    return folders


def test_twenty_workspaces_one_broken(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    folders = sample_copies(tmp_path / "deliveries", 20)
    (folders[7] / "sparse" / "0" / "images.bin").write_bytes(b"not a model")
    summary = tmp_path / "summary.csv"
    run = run_cli(capsys, "check", str(tmp_path / "deliveries" / "ws*"), "--workers", "2", "--summary", summary,
                  "--no-depth-profile")  # the 3D points are then not assessed: UNVERIFIED
    assert run.code == 1, run.stderr  # a broken workspace counts as FAIL for the batch
    assert "batch verdict: FAIL (1 ERROR, 19 UNVERIFIED)" in run.stdout
    rows = list(csv.DictReader(io.StringIO(summary.read_text())))
    assert len(rows) == 20
    assert rows[0]["verdict"] == "ERROR" and rows[0]["workspace"].endswith("ws07")
    assert "corrupt model file" in rows[0]["error"] and "images.bin" in rows[0]["error"]
    assert [r["verdict"] for r in rows[1:]] == ["UNVERIFIED"] * 19
    assert [r["workspace"] for r in rows[1:]] == sorted(r["workspace"] for r in rows[1:])
    for row in rows[1:]:
        assert_same_data(float(row["oos_rmse_m"]), SAMPLE_OOS_RMSE_M, "oos_rmse_m")
        assert_same_data(float(row["cv_rmse_m"]), SAMPLE_CV_RMSE_M, "cv_rmse_m")
        assert row["n_outliers"] == "0" and row["outliers"] == ""
        assert float(row["confidence"]) == 1.0 and row["error"] == ""
        assert row["external_accuracy"] == "PASS" and row["points_3d"] == "UNVERIFIED"
        assert row["depth_uncertainty_m"] == "" and float(row["focal_drift"]) == pytest.approx(0.309, abs=0.001)
        assert json.loads(Path(row["output"]).read_text())["summary"]["verdict"] == "UNVERIFIED"
        assert float(row["gsd_median_m"]) == pytest.approx(0.0166, abs=1e-4) and row["n_weakly_tied"] == "0"
        assert 0.3 < float(row["overlap_ge5_share"]) < 0.7 and row["n_orientation_outliers"] == ""  # no images
    assert list(rows[0])[-7:-3] == ["gsd_median_m", "overlap_ge5_share", "n_weakly_tied", "n_orientation_outliers"]
    assert list(rows[0])[-3:] == ["elevation_nva_rmse_m", "n_elevation_points", "products_verdict"]  # no elevation:
    assert {(r["elevation_nva_rmse_m"], r["n_elevation_points"], r["products_verdict"]) for r in rows} == {("", "", "")}
    assert not (folders[7] / "holdout_check.json").exists()


def test_from_file_skip_done_and_json(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    folders = sample_copies(tmp_path, 3)
    listing = tmp_path / "list.txt"
    listing.write_text("# deliveries\nws00\nws01  # second\n" + f"{folders[2]}\nws00\nmissing_ws\n")
    first = run_cli(capsys, "check", "--from-file", listing, "--tolerance", "12", "--json", "-")
    assert first.code == 1
    document = first.json()
    assert document["summary"]["counts"] == {"ERROR": 1, "PASS": 3}  # the depth fixed to +-6 m, within 12 m
    assert document["workspaces"][0]["error"].startswith("workspace not found")
    again = run_cli(capsys, "check", "--from-file", listing, "--tolerance", "12", "--skip-done", "--json", "-")
    reused = [row["reused"] for row in again.json()["workspaces"] if row["verdict"] == "PASS"]
    assert reused == [True, True, True]
    assert again.json()["workspaces"][1:] == [dict(row, reused=True) for row in document["workspaces"][1:]]


def test_expand_keeps_order_and_unmatched_patterns(tmp_path: Path) -> None:
    for name in ("b", "a", "c"):
        (tmp_path / name).mkdir()
    found = expand_workspaces([str(tmp_path / "[ab]"), tmp_path / "c", str(tmp_path / "a"), str(tmp_path / "z*")])
    assert found == [tmp_path / "a", tmp_path / "b", tmp_path / "c", tmp_path / "z*"]


def test_sort_and_exit_rule() -> None:
    rows = [BatchRow("d", "PASS"), BatchRow("c", "UNVERIFIED"), BatchRow("b", "FAIL"), BatchRow("a", "ERROR")]
    assert [r.workspace for r in sort_rows(rows)] == ["a", "b", "c", "d"]
    assert worst_verdict(rows) == "FAIL" and worst_verdict(rows[:2]) == "UNVERIFIED"
    assert worst_verdict(rows[:1]) == "PASS" and worst_verdict([rows[3], rows[0]]) == "FAIL"


def die_on_three(value: int) -> int:
    """A job whose worker dies (as a native crash would) on one input."""
    if value == 3:
        os._exit(13)
    if value == 4:
        raise ValueError("bad value 4")
    return value * value


def test_a_dying_worker_costs_only_its_own_job() -> None:
    outcomes = ProcessExecutor(2).run(die_on_three, list(range(7)))
    assert [o.value for o in outcomes] == [0, 1, 4, None, None, 25, 36]
    assert outcomes[3].error is not None and "worker process died" in outcomes[3].error
    assert outcomes[4].error == "ValueError: bad value 4"
    inline = InlineExecutor().run(die_on_three, [1, 4])
    assert inline == [TaskOutcome(0, 1), TaskOutcome(1, error="ValueError: bad value 4")]
