"""``remap``: re-mapping from a copied database, v2 train-only stability, the --repeat floor, D2 end to end."""

from __future__ import annotations

import json
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pycolmap
import pytest
from test_db import copied_database, folder_digest, locked_database, one_error_line, run_cli

from colmap_holdout.holdout.split import choose_holdout

SPEC_SUMMARY = ("n_shared", "n_reregistered", "median_rot_err_deg", "median_centre_residual", "confidence",
                "mAA_by_threshold")
TOP_LEVEL = ("schema_version", "tool", "command", "inputs", "parameters", "status", "summary", "images")


def remap(args: list[Any], capsys: pytest.CaptureFixture[str], expect: int = 0) -> tuple[dict[str, Any], str]:
    code, out, err = run_cli(["remap", *args, "--threads", "2"], capsys)
    assert code == expect, err
    output = Path(args[args.index("-o") + 1])
    return json.loads((output / "holdout_stability.json").read_text()), out


def model_names(folder: Path) -> set[str]:
    """Registered names over every model under a sparse/ folder."""
    names: set[str] = set()
    for model in folder.iterdir():
        reconstruction = pycolmap.Reconstruction(model)
        names |= {reconstruction.image(i).name for i in reconstruction.reg_image_ids()}
    return names


def registered(workspace: Path) -> list[str]:
    return sorted(model_names(workspace / "sparse"))


def test_remap_reregisters_every_image(brighton_workspace: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(brighton_workspace)
    document, out = remap([brighton_workspace, "-o", tmp_path / "full"], capsys)
    assert folder_digest(brighton_workspace) == before  # input byte-identical, no -wal/-shm left beside it
    assert all(key in document for key in TOP_LEVEL) and document["status"] == "ok"
    s = document["summary"]
    assert all(key in s for key in SPEC_SUMMARY)
    assert s["n_reregistered"] == s["n_mapped_images"] == s["n_shared"] == 18
    assert s["median_rot_err_deg"] < 0.01 and s["confidence"] == 1.0
    assert model_names(tmp_path / "full" / "sparse") == set(registered(brighton_workspace))
    assert (tmp_path / "full" / "database.db").is_file() and len(document["images"]) == 18
    assert "registered images" not in out and "STABLE UNDER RE-MAPPING" in out


def test_train_only_v2_with_repeat_floor_brighton(brighton_workspace: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(brighton_workspace)
    output = tmp_path / "v2"
    document, _out = remap([brighton_workspace, "--train-only", "--repeat", "2", "-o", output], capsys)
    assert folder_digest(brighton_workspace) == before
    held_out = choose_holdout(registered(brighton_workspace), 0.10, 42)
    s = document["summary"]
    assert s["held_out"] == held_out and s["n_held_out"] == 2
    assert not model_names(output / "sparse") & set(held_out)  # no held-out image ever entered the model
    assert s["n_reregistered"] == s["n_shared"] == 16
    # BA-independent, so not the millidegree of v1, but sub-degree on a nominal capture.
    assert 1e-4 < s["median_rot_err_deg"] < 1.0
    assert s["mAA_by_threshold"] == {"1": 1.0, "3": 1.0, "5": 1.0} and s["confidence"] == 1.0
    assert s["median_centre_residual_rel"] < 0.01  # below 1% of the camera extent
    assert s["floor_median_rot_err_deg"] is not None and s["floor_median_centre_residual"] is not None
    assert s["floor_median_rot_err_deg"] < s["median_rot_err_deg"]
    assert s["repeat_seeds"] == [43, 44] and len(s["repeat_pairs"]) == 1
    assert sorted(p.name for p in (output / "repeat").iterdir()) == ["0", "1"]
    rows = {row["name"]: row for row in document["images"]}
    assert all(rows[name]["held_out"] and not rows[name]["reregistered"] for name in held_out)


def test_train_only_v2_temple_with_explicit_holdout(temple_workspace: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    names = registered(temple_workspace)
    chosen = [names[3], names[11]]
    output = tmp_path / "v2"
    document, _out = remap([temple_workspace, "--train-only", "--holdout", chosen[0], "--holdout", chosen[1],
                            "-o", output], capsys)
    s = document["summary"]
    assert s["held_out"] == sorted(chosen)
    assert model_names(output / "sparse") == set(names) - set(chosen)
    assert s["n_shared"] == 17 and 1e-4 < s["median_rot_err_deg"] < 1.0 and s["confidence"] == 1.0


def test_remap_recovers_a_synthetic_scene(synthetic_workspace: Callable[..., Path], tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """Noise-free synthetic scene: the re-mapped poses match the true ones up to a similarity."""
    workspace = synthetic_workspace(num_images=12, num_points=300)
    document, _out = remap([workspace, "-o", tmp_path / "mapped"], capsys)
    s = document["summary"]
    assert s["n_reregistered"] == s["n_shared"] == 12
    assert s["median_rot_err_deg"] < 0.01 and s["median_centre_residual_rel"] < 1e-4


def test_global_mapper(brighton_workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    document, _out = remap([brighton_workspace, "--mapper", "global", "-o", tmp_path / "global"], capsys)
    s = document["summary"]
    assert s["mapper"] == "global" and s["n_reregistered"] == 18 and s["median_rot_err_deg"] < 1.0


def test_d2_corruption_then_remap_then_score(temple_workspace: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """D2 at f = 0.8 on a 7-image subsample of temple: every step completes and says what it found.

    (Mapping a corrupted graph is slow: 10 images took 12 s, 7 take 6.)
    """
    before = folder_digest(temple_workspace)
    sparse, corrupted, mapped = tmp_path / "every3", tmp_path / "f08", tmp_path / "f08_mapped"
    assert run_cli(["subsample", temple_workspace, "--every", "3", "-o", sparse, "-q"], capsys)[0] == 0
    assert run_cli(["corrupt", sparse, "--fraction", "0.8", "--seed", "1", "-o", corrupted, "-q"], capsys)[0] == 0
    record = json.loads((corrupted / "holdout_corrupt.json").read_text())["summary"]
    assert record["n_chosen"] == round(0.8 * record["n_verified_pairs"])
    document, _out = remap([corrupted, "--no-structure-less-fallback", "--max-runtime", "60", "-o", mapped], capsys)
    s = document["summary"]
    assert document["status"] == "ok" and s["n_shared"] is None  # nothing to compare with: mapping only
    assert 2 <= s["n_reregistered"] < 7  # the corruption costs registrations
    code, _out, err = run_cli(["score", mapped], capsys)
    assert code in (0, 3), err
    score = json.loads((mapped / "holdout_score.json").read_text())
    assert score["status"] in ("ok", "no_evaluable_views")
    assert score["summary"]["n_registered"] == s["n_reregistered"]
    assert folder_digest(temple_workspace) == before


def test_interrupted_remap_leaves_nothing(temple_workspace: Path, tmp_path: Path) -> None:
    """Ctrl-C during mapping: exit 130, no output folder, no staging folder left beside it."""
    output = tmp_path / "interrupted"
    process = subprocess.Popen([sys.executable, "-m", "colmap_holdout", "remap", str(temple_workspace),
                                "--repeat", "3", "--threads", "2", "-q", "-o", str(output)],
                               stderr=subprocess.PIPE, text=True)
    time.sleep(3.0)
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []


def test_bad_input_exit_2(brighton_workspace: Path, locked_database: Path, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    bare = copied_database(brighton_workspace, tmp_path / "bare")
    unmatched = copied_database(brighton_workspace, tmp_path / "unmatched")
    connection = sqlite3.connect(unmatched / "database.db")
    connection.execute("UPDATE two_view_geometries SET rows = 0, data = NULL")
    connection.commit()
    connection.close()
    existing = tmp_path / "exists"
    existing.mkdir()
    cases = [
        ([brighton_workspace, "--repeat", "1", "-o", tmp_path / "o"], "--repeat needs at least 2"),
        ([bare, "--train-only", "-o", tmp_path / "o"], "--train-only needs the workspace's model"),
        ([unmatched, "-o", tmp_path / "o"], "no verified two-view geometries"),
        ([locked_database, "-o", tmp_path / "o"], "locked"),
        ([brighton_workspace, "-o", existing], "output exists"),
        ([brighton_workspace, "--train-only", "--holdout", "nope.jpg", "-o", tmp_path / "o"], "not registered"),
    ]
    for args, message in cases:
        code, _out, err = run_cli(["remap", *args], capsys)
        assert code == 2 and message in one_error_line(err), (args, err)
    assert not (tmp_path / "o").exists() and list(existing.iterdir()) == []


__all__ = ["locked_database"]  # a fixture shared from test_db
