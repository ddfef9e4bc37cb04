"""``colmap-holdout score`` end to end: outputs, exit codes, bad input."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pycolmap
import pytest
from conftest import copy_workspace
from helpers import assert_one_line_error, assert_one_line_result, rotate_stored_pose, run_cli

from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.io.workspace import registered_names

REQUIRED_TOP = {"schema_version", "tool", "command", "inputs", "parameters", "status", "summary", "views"}
REQUIRED_SUMMARY = {
    "confidence", "mAA_by_threshold", "mAA_fine", "loc_rate", "n_registered", "n_held_out", "held_out",
    "n_trusted_points", "median_rot_err_deg", "p90_rot_err_deg", "median_dir_err_deg", "median_centre_offset",
    "median_centre_offset_rel", "registration_rate", "n_models", "scored_model",
}
REQUIRED_VIEW = {"name", "n_trusted", "n_inliers", "localized", "rot_err_deg", "dir_err_deg", "err_deg",
                 "centre_offset", "reason"}


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_score_writes_schema_next_to_sparse(capsys: pytest.CaptureFixture[str],
                                            synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(30, 300)
    run = run_cli(capsys, "score", workspace)
    assert run.code == 0, run.stderr
    document = json.loads((workspace / "holdout_score.json").read_text())
    assert REQUIRED_TOP <= document.keys()
    assert REQUIRED_SUMMARY <= document["summary"].keys()
    assert all(REQUIRED_VIEW <= row.keys() for row in document["views"])
    assert document["status"] == "ok" and document["summary"]["confidence"] == 1.0
    assert document["summary"]["registration_rate"] == 1.0 and document["summary"]["n_models"] == 1
    assert document["tool"]["pycolmap"] == pycolmap.__version__
    assert "INTERNALLY CONSISTENT" in run.stdout and "does not certify accuracy" in run.stdout.replace("\n", " ")


def test_identical_inputs_give_byte_identical_json(capsys: pytest.CaptureFixture[str],
                                                    synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(30, 300)
    assert run_cli(capsys, "score", workspace, "--seed", "3").code == 0
    first = (workspace / "holdout_score.json").read_bytes()
    assert run_cli(capsys, "score", workspace, "--seed", "3").code == 0
    assert (workspace / "holdout_score.json").read_bytes() == first
    assert run_cli(capsys, "score", workspace, "--seed", "4").code == 0
    assert (workspace / "holdout_score.json").read_bytes() != first


def test_inputs_are_not_modified(capsys: pytest.CaptureFixture[str], brighton_workspace: Path,
                                 tmp_path: Path) -> None:
    workspace = copy_workspace(brighton_workspace, tmp_path / "ws")
    before = {p.relative_to(workspace): digest(p) for p in workspace.rglob("*") if p.is_file()}
    assert run_cli(capsys, "score", workspace, "-q").code == 0
    after = {p.relative_to(workspace): digest(p) for p in workspace.rglob("*") if p.is_file()}
    assert after.pop(Path("holdout_score.json"))
    assert after == before


def test_json_to_stdout_and_explicit_output(capsys: pytest.CaptureFixture[str],
                                            synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    run = run_cli(capsys, "score", workspace, "--json", "-")
    assert run.code == 0 and run.json()["command"] == "score"
    assert not (workspace / "holdout_score.json").exists()
    target = tmp_path / "out.json"
    assert run_cli(capsys, "score", workspace, "--output", target, "-q").code == 0
    assert_one_line_error(run_cli(capsys, "score", workspace, "--output", target))
    assert run_cli(capsys, "score", workspace, "--output", target, "--force", "-q").code == 0


def test_database_images_missing_from_the_model_lower_the_registration_rate(
        capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(20, 200)
    model = pycolmap.Reconstruction(workspace / "sparse" / "0")
    for image_id in sorted(model.reg_image_ids())[:5]:
        model.deregister_frame(model.image(image_id).frame_id)
    model.write_binary(str(workspace / "sparse" / "0"))
    summary = run_cli(capsys, "score", workspace, "--json", "-").json()["summary"]
    assert summary["n_registered"] == 15 and summary["registration_rate"] == 0.75


def test_several_models_are_listed_and_the_largest_scored(capsys: pytest.CaptureFixture[str],
                                                          synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(20, 200)
    small = pycolmap.Reconstruction(workspace / "sparse" / "0")
    for image_id in sorted(small.reg_image_ids())[:12]:
        small.deregister_frame(small.image(image_id).frame_id)
    (workspace / "sparse" / "1").mkdir()
    small.write_binary(str(workspace / "sparse" / "1"))
    shutil.move(workspace / "sparse" / "0", workspace / "sparse" / "2")
    run = run_cli(capsys, "score", workspace, "--json", "-")
    summary = run.json()["summary"]
    assert summary["n_models"] == 2 and summary["scored_model"] == 2
    assert [m["n_registered"] for m in summary["models"]] == [8, 20]
    assert "fragmented" in run.stderr


def test_text_model_via_input_path(capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path],
                                   tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    text = tmp_path / "project" / "sparse" / "0"
    text.mkdir(parents=True)
    pycolmap.Reconstruction(workspace / "sparse" / "0").write_text(str(text))
    run = run_cli(capsys, "score", "--input_path", text, "--database_path", workspace / "database.db", "-q")
    assert run.code == 0, run.stderr
    assert json.loads((tmp_path / "project" / "holdout_score.json").read_text())["summary"]["confidence"] == 1.0


def test_no_evaluable_views_exits_3_with_null_confidence(capsys: pytest.CaptureFixture[str],
                                                         synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(20, 200)
    run = run_cli(capsys, "score", workspace, "--tau", "100")
    assert len(run.stderr.strip().splitlines()) == 1
    assert assert_one_line_result(run, 3) == ("colmap-holdout: score: no held-out view could be evaluated: there is "
                                              "no score (never a pass)")
    document = json.loads((workspace / "holdout_score.json").read_text())
    assert document["status"] == "no_evaluable_views" and document["summary"]["confidence"] is None


def test_gate_not_met_exits_4(capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(30, 300)
    model = pycolmap.Reconstruction(workspace / "sparse" / "0")
    rotate_stored_pose(model, hashed_holdout(registered_names(model))[0], [0.0, 0.0, 4.0])
    model.write_binary(str(workspace / "sparse" / "0"))
    run = run_cli(capsys, "score", workspace, "--min-confidence", "0.95")
    assert len(run.stderr.strip().splitlines()) == 1
    assert assert_one_line_result(run, 4).startswith("colmap-holdout: score: confidence ")
    gate = json.loads((workspace / "holdout_score.json").read_text())["summary"]["gate"]
    assert gate == {**gate, "passed": False, "validated": False}
    assert run_cli(capsys, "score", workspace, "--min-confidence", "0.5", "-q").code == 0


def test_no_barrier_output_says_it_is_not_a_score(capsys: pytest.CaptureFixture[str],
                                                  synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(20, 200)
    run = run_cli(capsys, "score", workspace, "--no-barrier", "--json", "-")
    assert run.code == 0
    assert any("vacuous" in note for note in run.json()["notes"])
    assert "vacuous" in run.stderr


# Damaged models and databases (truncated or garbage .bin/.txt, empty models, foreign or
# non-SQLite databases) are in the bad-input corpus: tests/bad_inputs/, tests/test_bad_inputs.py.


@pytest.mark.parametrize("args", [
    ["score", "/nonexistent/workspace"],
    ["score"],
    ["score", "--input_path", "/nonexistent/model"],
    ["score", "--fraction", "1.5", "--sample"],
    ["score", "--thresholds", "1,x", "--sample"],
    ["score", "--holdout", "not-an-image.jpg", "--sample"],
    ["score", "--sample", "--holdout-list", "/nonexistent/list.txt"],
    ["score", "--no-such-option"],
    ["no-such-command"],
])
def test_bad_usage_exits_2_with_one_line(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    assert_one_line_error(run_cli(capsys, *args))


def test_non_colmap_folder(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    assert_one_line_error(run_cli(capsys, "score", tmp_path))
    (tmp_path / "sparse").mkdir()
    assert_one_line_error(run_cli(capsys, "score", tmp_path))


def test_real_entry_point_on_the_bundled_sample(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "colmap_holdout", "score", "--sample"], cwd=tmp_path,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "holdout_score.json").read_text())["summary"]
    assert summary["confidence"] == 1.0 and summary["n_registered"] == 18 and summary["n_held_out"] == 2
    assert summary["median_rot_err_deg"] < 0.1
    bad = subprocess.run([sys.executable, "-m", "colmap_holdout", "score", str(tmp_path / "nope")],
                         capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr


def test_thread_count_does_not_change_the_json(capsys: pytest.CaptureFixture[str],
                                               synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(60, 300)
    outputs = []
    for threads in ("1", "2", "-1"):
        run = run_cli(capsys, "score", workspace, "--threads", threads, "--fraction", "0.3", "--json", "-")
        assert run.code == 0
        outputs.append(run.stdout)
    assert outputs[0] == outputs[1] == outputs[2]


def test_no_more_retained_images_than_tau_fails_closed(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """SPEC v1: 16 retained images and tau = 16 test nothing (every trusted point is seen by all): exit 3."""
    monkeypatch.chdir(tmp_path)
    starved = run_cli(capsys, "score", "--sample", "--tau", "16", "--json", "-", "-q")
    assert starved.code == 3
    document = starved.json()
    assert document["summary"]["confidence"] is None and document["status"] == "no_evaluable_views"
    assert all("too few retained images (16) for tau = 16" in view["reason"] for view in document["views"])
    above = run_cli(capsys, "score", "--sample", "--tau", "15", "--json", "-", "-q")  # 16 > 15: the views are tried
    assert not any("too few retained" in (view["reason"] or "") for view in above.json()["views"])
