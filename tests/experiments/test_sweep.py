"""``sweep``: real sweeps end to end, resuming after a kill, re-score modes, failed levels, bad input."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import DATA
from helpers import assert_one_line_error, run_cli

from colmap_holdout.commands import main
from colmap_holdout.experiments.error_reference import error_against, error_label
from colmap_holdout.experiments.sweep import (
    CSV_NAME,
    JSON_NAME,
    LEVELS_FOLDER,
    ROW_COLUMNS,
    ROW_NAME,
    RUN_COLUMNS,
    level_label,
    parse_levels,
)

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("sweep")

TEMPLE_GT = DATA / "temple_ring" / "ground_truth" / "colmap_text"
TOP_LEVEL = ("schema_version", "tool", "command", "inputs", "parameters", "status", "summary", "levels")


def temple_args(workspace: Path, output: Path) -> list[str]:
    """The tiny D1 sweep of the tests: temple at k = 1 and 3 against its ground truth."""
    return ["sweep", str(workspace), "--mode", "sparsity", "--levels", "1,3", "--reference", str(TEMPLE_GT),
            "--capture", "temple_ring", "-o", str(output), "-q"]


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def comparable(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    """Table rows without the columns that describe the run (timings)."""
    return [{k: v for k, v in row.items() if k not in RUN_COLUMNS} for row in rows]


@pytest.fixture(scope="module")
def temple_sweep(temple_workspace: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    output = tmp_path_factory.mktemp("sweep") / "temple_d1"
    try:
        main(temple_args(temple_workspace, output))
    except SystemExit as exc:
        assert exc.code in (0, None), exc.code
    return output


def test_temple_sparsity_sweep_measures_real_numbers(temple_sweep: Path) -> None:
    document = json.loads((temple_sweep / JSON_NAME).read_text())
    assert all(key in document for key in TOP_LEVEL) and document["command"] == "sweep"
    assert document["status"] == "ok"
    by_level = {row["level"]: row for row in document["levels"]}
    assert sorted(by_level) == [1, 3]
    full = by_level[1]
    assert full["status"] == "ok" and full["reason"] is None
    assert full["n_database_images"] == full["n_registered"] == 19 and full["registration_rate"] == 1.0
    assert full["n_models"] == 1 and full["confidence"] == 1.0 and full["loc_rate"] == 1.0
    assert full["n_held_out"] == 2  # round(0.1 * 19)
    assert full["median_rot_err_deg"] < 0.05
    # Ground truth is in metres: a well-mapped temple is right to about a millimetre.
    assert full["error_source"] == "reference"
    assert 2e-4 < full["error_m"] < 5e-3 and full["oos_error_m"] < 5e-3
    assert full["robust_error_m"] <= full["error_m"]
    assert 0.05 < full["reproj_error_px"] < 1.0 and 3.0 < full["mean_track_length"] < 10.0
    assert full["ba_cov_median_pos_std"] > 0 and 0 < full["ba_cov_median_pos_std_rel"] < 0.1
    sparse = by_level[3]
    assert sparse["n_database_images"] == 7 and sparse["n_registered"] <= 7
    assert sparse["status"] in ("ok", "no_evaluable_views", "no_error")
    # The CSV carries the same rows, every documented column, in order.
    table = read_csv(temple_sweep / CSV_NAME)
    assert tuple(table[0]) == ROW_COLUMNS and [r["level"] for r in table] == ["1", "3"]
    assert float(table[0]["error_m"]) == pytest.approx(full["error_m"])
    summary = document["summary"]
    assert summary["computed"] == ["1", "3"] and summary["reused"] == []
    assert summary["error_against"] == "the reference model (ground truth)"
    assert summary["n_confidence_1"] >= 1
    for label in ("1", "3"):
        level = temple_sweep / LEVELS_FOLDER / label
        assert (level / ROW_NAME).is_file() and (level / "holdout_score.json").is_file()
        assert (level / "mapped" / "sparse").is_dir() and not (level / "degraded").exists()


def test_sweep_table_feeds_stats(temple_sweep: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "stats", temple_sweep / CSV_NAME, "--x", "confidence", "--x", "reproj_error_px",
                  "--output", tmp_path / "stats.json", "-q")
    assert run.code == 0, run.stderr
    document = json.loads((tmp_path / "stats.json").read_text())
    assert [record["signal"] for record in document["signals"]] == ["confidence", "reproj_error_px"]
    assert document["signals"][0]["captures"][0]["name"] == "temple_ring"


def test_killed_sweep_resumes_without_recomputing(temple_workspace: Path, temple_sweep: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    output = tmp_path / "killed"
    first_row = output / LEVELS_FOLDER / "1" / ROW_NAME
    process = subprocess.Popen([sys.executable, "-m", "colmap_holdout", *temple_args(temple_workspace, output)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while not first_row.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert first_row.exists(), "the first level never finished"
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait(timeout=30)
    assert not (output / CSV_NAME).exists()  # killed before the table: the sweep was cut midway
    finished_before = {p.parent.name for p in (output / LEVELS_FOLDER).glob(f"*/{ROW_NAME}")}
    stamp = first_row.stat().st_mtime_ns
    first_document = first_row.read_text()

    run = run_cli(capsys, *temple_args(temple_workspace, output))
    assert run.code == 0, run.stderr
    summary = json.loads((output / JSON_NAME).read_text())["summary"]
    assert "1" in summary["reused"] and set(summary["reused"]) == finished_before
    assert set(summary["computed"]) == {"1", "3"} - finished_before
    assert first_row.stat().st_mtime_ns == stamp and first_row.read_text() == first_document
    assert comparable(read_csv(output / CSV_NAME)) == comparable(read_csv(temple_sweep / CSV_NAME))
    assert not list((output / LEVELS_FOLDER).glob("*/.*.partial"))

    again = run_cli(capsys, *temple_args(temple_workspace, output))  # a finished sweep recomputes nothing
    assert again.code == 0 and json.loads((output / JSON_NAME).read_text())["summary"]["computed"] == []


def test_rescore_modes_keep_the_model_and_vary_the_parameter(temple_workspace: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "sweep", temple_workspace, "--mode", "fraction", "--levels", "0.1,0.3",
                  "--reference", TEMPLE_GT, "-o", tmp_path / "fraction", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    rows = run.json()["levels"]
    assert [r["n_held_out"] for r in rows] == [2, 6]  # round(0.1 * 19), round(0.3 * 19)
    assert [r["n_oos"] for r in rows] == [2, 6]  # the alignment's out-of-sample set is the score's
    assert rows[0]["error_m"] == pytest.approx(rows[1]["error_m"])  # same model, same in-sample error
    assert all(r["n_registered"] == 19 and r["confidence"] == 1.0 for r in rows)
    assert not (tmp_path / "fraction" / LEVELS_FOLDER / "0.1" / "mapped").exists()

    run = run_cli(capsys, "sweep", temple_workspace, "--mode", "tau", "--levels", "2,5",
                  "-o", tmp_path / "tau", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    rows = run.json()["levels"]
    assert rows[0]["n_trusted_points"] > rows[1]["n_trusted_points"] > 0
    assert all(r["status"] == "no_error" and "align:" in r["reason"] for r in rows)  # temple has no GNSS


def test_brighton_gnss_error_is_metres(brighton_workspace: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "sweep", brighton_workspace, "--mode", "seeds", "--levels", "0..1",
                  "-o", tmp_path / "seeds", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    rows = run.json()["levels"]
    assert [r["level"] for r in rows] == [0, 1]
    for row in rows:
        assert row["status"] == "ok" and row["error_source"] == "gnss"
        assert 0.1 < row["error_m"] < 3.0 and row["oos_error_m"] is not None  # consumer GPS: metres
        assert row["confidence"] == 1.0 and row["n_registered"] == 18
    assert rows[0]["error_m"] == pytest.approx(rows[1]["error_m"])
    # Against consumer GPS (5 m per axis, the sample's GNSS class), the error is never called true.
    assert all(row["gnss_sigma_m"] == 5.0 for row in rows)
    assert run.json()["summary"]["error_against"] == "the camera GNSS (consumer-grade)"
    shown = run_cli(capsys, "sweep", brighton_workspace, "--mode", "seeds", "--levels", "0..1", "-o",
                    tmp_path / "seeds")  # the same sweep: every level reused
    assert shown.code == 0, shown.stderr
    assert "error against the camera GNSS (consumer-grade) 0." in " ".join(shown.stdout.split())
    assert "true error" not in shown.stdout


def test_only_ground_truth_gives_a_true_error() -> None:
    gnss = [{"error_m": 0.4, "error_source": "gnss", "gnss_sigma_m": 5.0},
            {"error_m": 0.5, "error_source": "gnss", "gnss_sigma_m": 0.05}]
    assert error_against(gnss) == "the camera GNSS (consumer-grade)"  # the worst grade of the rows
    assert error_against(gnss[1:]) == "the camera GNSS (RTK-grade)"
    assert error_against([{"error_m": 0.4, "error_source": "gnss", "gnss_sigma_m": None}]) == "the camera GNSS"
    assert error_against([{"error_m": None, "error_source": "gnss"}]) is None
    truth = error_against([{"error_m": 0.001, "error_source": "reference"}])
    assert error_label(truth) == "true error against the reference model (ground truth)"
    assert error_label(error_against(gnss)) == "error against the camera GNSS (consumer-grade)"
    assert error_label(None) == "error"


def test_levels_that_cannot_map_are_rows_not_crashes(temple_workspace: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "sweep", temple_workspace, "--mode", "sparsity", "--levels", "19",
                  "-o", tmp_path / "k19", "--json", "-")
    assert run.code == 3  # no level evaluable: fail closed, but the table is written
    row = run.json()["levels"][0]
    assert row["status"] == "no_model" and "mapping:" in row["reason"] and row["n_database_images"] == 1
    assert row["confidence"] is None and row["error_m"] is None
    assert read_csv(tmp_path / "k19" / CSV_NAME)[0]["status"] == "no_model"


@pytest.mark.parametrize("args, message", [
    (["--mode", "warp"], "--mode"),
    (["--mode", "sparsity", "--levels", "0"], "at least 1"),
    (["--mode", "sparsity", "--levels", "1,abc"], "not an integer"),
    (["--mode", "sparsity", "--levels", "2,2"], "twice"),
    (["--mode", "corruption", "--levels", "1.5"], "[0, 1]"),
    (["--mode", "fraction", "--levels", "0"], "(0, 1)"),
    (["--mode", "seeds", "--levels", "3..1"], "empty range"),
    (["--mode", "sparsity", "--reference", "/nonexistent/gt"], "--reference"),
])
def test_bad_input_is_one_line(temple_workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               args: list[str], message: str) -> None:
    run = run_cli(capsys, "sweep", temple_workspace, *args, "-o", tmp_path / "out")
    assert_one_line_error(run)
    assert message in run.stderr
    assert not (tmp_path / "out").exists()


def test_existing_output_needs_force(temple_workspace: Path, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine\n")
    assert_one_line_error(run_cli(capsys, "sweep", temple_workspace, "--mode", "tau", "--levels", "2", "-o", busy))
    assert (busy / "notes.txt").read_text() == "mine\n" and not (busy / LEVELS_FOLDER).exists()

    done = tmp_path / "done"
    assert run_cli(capsys, "sweep", temple_workspace, "--mode", "tau", "--levels", "2", "-o", done, "-q").code == 0
    other = run_cli(capsys, "sweep", temple_workspace, "--mode", "tau", "--levels", "2", "--fraction", "0.3",
                    "-o", done)
    assert_one_line_error(other)
    assert "other parameters" in other.stderr
    forced = run_cli(capsys, "sweep", temple_workspace, "--mode", "tau", "--levels", "2", "--fraction", "0.3",
                     "-o", done, "--force", "--json", "-", "-q")
    assert forced.code == 0 and forced.json()["levels"][0]["n_held_out"] == 6


def test_parse_levels_defaults_and_labels() -> None:
    assert parse_levels("sparsity", None) == (1, 2, 3, 4, 5, 6)
    assert parse_levels("corruption", None) == (0.0, 0.2, 0.5, 0.8)
    assert parse_levels("fraction", None) == (0.05, 0.1, 0.2, 0.3, 0.5)
    assert parse_levels("tau", None) == (2, 3, 5) and parse_levels("seeds", None) == tuple(range(10))
    assert parse_levels("seeds", "0..2,7") == (0, 1, 2, 7)
    assert [level_label(v) for v in (1, 0.0, 0.2, 0.05, 12)] == ["1", "0", "0.2", "0.05", "12"]

