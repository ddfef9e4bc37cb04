"""``colmap-holdout stats`` end to end: the JSON per signal, degenerate input, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, run_cli

SIGNAL_FIELDS = {"captures", "naive_r", "naive_ci", "re_r", "re_ci", "i2", "hksj_ci", "min_detectable_r",
                 "n_for_r_0_3", "ranking_accuracy"}
CAPTURE_FIELDS = {"name", "n", "pearson_r", "pearson_ci", "spearman_rho"}
HEADER = "level,n_models,confidence,median_rot_err_deg,error_m,reproj_error_px,mean_track_length\n"


def sweep(path: Path, seed: int, n: int = 8, saturated: bool = False) -> Path:
    """A sweep-like table: error grows with the level, the rotation residual loosely with it."""
    rng = np.random.default_rng(seed)
    error = np.geomspace(0.5, 30.0, n) * rng.uniform(0.8, 1.2, n)
    rot = 0.01 * error ** 0.5 * rng.uniform(0.5, 1.5, n)
    confidence = np.ones(n) if saturated else np.clip(1.0 - error / 60 + rng.normal(0, 0.02, n), 0, 1)
    lines = [f"{i},1,{c:.3f},{r:.5f},{e:.3f},{0.6 - 0.005 * e:.3f},{4.5 - 0.05 * e:.2f}"
             for i, (c, r, e) in enumerate(zip(confidence, rot, error, strict=True))]
    path.write_text(HEADER + "\n".join(lines) + "\n")
    return path


@pytest.fixture
def tables(tmp_path: Path) -> list[Path]:
    return [sweep(tmp_path / "siteA.csv", 1, saturated=True), sweep(tmp_path / "siteB.csv", 2),
            sweep(tmp_path / "siteC.csv", 3, n=10)]


def test_json_per_signal(capsys: pytest.CaptureFixture[str], tables: list[Path]) -> None:
    run = run_cli(capsys, "stats", *tables, "--catastrophic", "10", "--bootstrap", "300", "--json", "-")
    assert run.code == 0, run.stderr
    document = run.json()
    assert document["command"] == "stats" and document["status"] == "ok"
    by_signal = {s["signal"]: s for s in document["signals"]}
    assert set(by_signal) == {"median_rot_err_deg", "confidence"}
    for record in by_signal.values():
        assert SIGNAL_FIELDS | {"auroc", "auroc_ci"} <= record.keys()
        assert [c["name"] for c in record["captures"]] == ["siteA", "siteB", "siteC"]
        assert all(CAPTURE_FIELDS <= c.keys() for c in record["captures"])
        assert record["n_total"] == 26 and record["n_for_r_0_3"] == 85
    confidence = by_signal["confidence"]
    saturated = confidence["captures"][0]
    assert saturated["pearson_r"] is None and "constant" in saturated["reason"]
    assert confidence["k"] == 2 and confidence["excluded"][0]["name"] == "siteA"
    assert confidence["orientation"] == "lower is worse"
    rot = by_signal["median_rot_err_deg"]
    assert rot["k"] == 3 and rot["re_r"] is not None and len(rot["hksj_ci"]) == 2 and 0.0 <= rot["i2"] <= 1.0
    assert rot["auroc"] is not None and rot["auroc_ci"][0] <= rot["auroc"] <= rot["auroc_ci"][1]
    assert any("siteA: confidence is constant" in note for note in document["notes"])


def test_writes_beside_the_first_table_and_never_overwrites(capsys: pytest.CaptureFixture[str],
                                                            tables: list[Path], tmp_path: Path) -> None:
    run = run_cli(capsys, "stats", *tables, "--x", "reproj_error_px", "--x", "mean_track_length")
    assert run.code == 0, run.stderr
    document = json.loads((tmp_path / "holdout_stats.json").read_text())
    assert [s["signal"] for s in document["signals"]] == ["reproj_error_px", "mean_track_length"]
    assert "auroc" not in document["signals"][0]
    assert "reproj_error_px vs error_m" in run.stdout
    target = tmp_path / "mine.json"
    target.write_text("{}")
    assert_one_line_error(run_cli(capsys, "stats", *tables, "--output", target))
    assert run_cli(capsys, "stats", *tables, "--output", target, "--force", "-q").code == 0
    assert json.loads(target.read_text())["command"] == "stats"


def test_small_captures_have_no_interval(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    table = tmp_path / "tiny.csv"
    table.write_text("confidence,median_rot_err_deg,error_m\n1,0.01,1\n0.9,0.03,2\n1,0.02,5\n")
    run = run_cli(capsys, "stats", table, "--json", "-")
    assert run.code == 0, run.stderr
    entry = run.json()["signals"][0]["captures"][0]
    assert entry["pearson_r"] is not None and entry["pearson_ci"] is None and "n >= 4" in entry["reason"]
    assert run.json()["signals"][0]["min_detectable_r"] is None


@pytest.mark.parametrize(("content", "args", "message"), [
    (None, (), "table not found"),
    ("", (), "empty table"),
    ("confidence,error_m\n1,2\n", (), "no column 'median_rot_err_deg'"),
    ("confidence,median_rot_err_deg,error_m\n1,0.1,two\n", (), "not numeric"),
    ("confidence,median_rot_err_deg,error_m\n", (), "no rows"),
])
def test_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path, content: str | None,
                               args: tuple[str, ...], message: str) -> None:
    table = tmp_path / "t.csv"
    if content is not None:
        table.write_text(content)
    run = run_cli(capsys, "stats", table, *args, "--json", "-")
    assert_one_line_error(run)
    assert message in run.stderr


def test_help_has_examples(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "stats", "--help")
    assert run.code == 0 and "Examples:" in run.stdout and "--catastrophic" in run.stdout
