"""Fault injection: no fault may turn into ``status: ok`` with a score or accuracy better than the truth.

Each case injects one fault into a real run (synthetic scene with an exact answer, so the
truth is known: confidence 1.0, GNSS RMSE ~0) and checks the outcome. The observed outcome
of every fault is listed in docs/reliability.md.
"""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import sqlite3
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
import pytest
from conftest import synthetic_reconstruction
from helpers import run_cli
from test_align import TRUE_SCALE, true_metric, write_gnss_file

from colmap_holdout import durable
from colmap_holdout.accuracy import align, sim3
from colmap_holdout.accuracy.gnss import frames
from colmap_holdout.accuracy.points import depth
from colmap_holdout.accuracy.points import evidence as points
from colmap_holdout.db import copy as db_copy
from colmap_holdout.delivery import check
from colmap_holdout.harness import degrade
from colmap_holdout.holdout import relocalize, score
from colmap_holdout.io import workspace
from colmap_holdout.remap import stability

Fault = Callable[[pytest.MonkeyPatch, Path], None]


def raising(exc: BaseException) -> Callable[..., Any]:
    def fault(*args: object, **kwargs: object) -> Any:
        raise exc
    return fault


# --- score -------------------------------------------------------------------------------------------

def estimator_raises(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose", raising(TypeError("incompatible arguments")))


def estimator_returns_none(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose", lambda *a, **k: None)


def estimator_returns_nan_pose(mp: pytest.MonkeyPatch, _: Path) -> None:
    nan_pose = pycolmap.Rigid3d(pycolmap.Rotation3d(), [math.nan, math.nan, math.nan])
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose",
               lambda *a, **k: {"cam_from_world": nan_pose, "num_inliers": 500})


def estimator_returns_garbage_pose(mp: pytest.MonkeyPatch, _: Path) -> None:
    wrong = pycolmap.Rigid3d(pycolmap.Rotation3d(np.array([0.3, 0.0, 0.0])), [1.0, 2.0, 3.0])
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose",
               lambda *a, **k: {"cam_from_world": wrong, "num_inliers": 500})


def estimator_returns_malformed_dict(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose", lambda *a, **k: {"num_inliers": 9})


def pose_accessor_raises(mp: pytest.MonkeyPatch, _: Path) -> None:
    """pycolmap 4.0: ``cam_from_world`` became a method; old code raised on every view."""
    mp.setattr(pycolmap.Image, "cam_from_world", raising(TypeError("'Rigid3d' object is not callable")))


def trusted_set_empty(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(score, "trusted_point_ids", lambda *a, **k: np.zeros(0, dtype=np.int64))


def point_lookup_raises(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(score.PointTable, "index_of",
               raising(KeyError("observation of a 3D point that the model does not hold")))


def rotation_error_is_nan(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(relocalize, "rotation_error_deg", lambda *a: math.nan)


def model_files_vanish_after_load(mp: pytest.MonkeyPatch, root: Path) -> None:
    real = workspace.read_model

    def read_then_delete(path: Path) -> pycolmap.Reconstruction:
        loaded = real(path)
        for name in ("images.bin", "points3D.bin"):
            (path / name).unlink()
        return loaded

    mp.setattr(workspace, "read_model", read_then_delete)


def model_read_out_of_memory(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(workspace.pycolmap, "Reconstruction", raising(MemoryError("std::bad_alloc")))


def database_corrupt_midway(_: pytest.MonkeyPatch, root: Path) -> None:
    database = root / "database.db"
    data = database.read_bytes()
    database.write_bytes(data[:4096] + b"\x00" * (len(data) - 4096))


def disk_full_on_write(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(durable.os, "fsync", raising(OSError(errno.ENOSPC, "No space left on device")))


def rename_denied(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(durable.os, "replace", raising(PermissionError(errno.EACCES, "Permission denied")))


def interrupted_midway(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(score, "view_rows", raising(KeyboardInterrupt()))


def camera_focal_nan(_: pytest.MonkeyPatch, root: Path) -> None:
    model = pycolmap.Reconstruction(root / "sparse" / "0")
    camera = model.camera(1)
    camera.params = [math.nan, math.nan, 512.0, 384.0]
    model.write_binary(str(root / "sparse" / "0"))


def stored_poses_nan(_: pytest.MonkeyPatch, root: Path) -> None:
    model = pycolmap.Reconstruction(root / "sparse" / "0")
    for image_id in model.reg_image_ids():
        image = model.image(image_id)
        model.frame(image.frame_id).set_cam_from_world(
            image.camera_id, pycolmap.Rigid3d(pycolmap.Rotation3d(), [math.nan, 0.0, 0.0]))
    model.write_binary(str(root / "sparse" / "0"))


SCORE_FAULTS: list[Fault] = [camera_focal_nan, stored_poses_nan,
    estimator_raises, estimator_returns_none, estimator_returns_nan_pose, estimator_returns_garbage_pose,
    estimator_returns_malformed_dict, pose_accessor_raises, trusted_set_empty, point_lookup_raises,
    rotation_error_is_nan, model_files_vanish_after_load, model_read_out_of_memory, database_corrupt_midway,
    disk_full_on_write, rename_denied, interrupted_midway,
]


@pytest.mark.parametrize("fault", SCORE_FAULTS, ids=lambda f: f.__name__)
def test_score_faults_never_beat_the_truth(fault: Fault, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str],
                                           synthetic_workspace: Callable[..., Path]) -> None:
    root = synthetic_workspace(30, 300)
    previous = {"status": "previous", "summary": {"confidence": 0.123}}
    (root / "holdout_score.json").write_text(json.dumps(previous))
    with monkeypatch.context() as mp:
        fault(mp, root)
        run = run_cli(capsys, "score", root)
    assert "Traceback" not in run.stderr
    document = json.loads((root / "holdout_score.json").read_text())
    if run.code == 0:
        # Evaluated despite the fault: only possible when the fault was absorbed (the truth is 1.0).
        assert document["status"] == "ok"
        assert fault in (model_files_vanish_after_load, estimator_returns_garbage_pose)
        if fault is estimator_returns_garbage_pose:
            assert document["summary"]["confidence"] == 0.0
    elif run.code == 70:  # an internal error replaces the stale result, never leaves it standing
        assert document["status"] == "error" and document["summary"]["confidence"] is None
    elif document != previous:
        assert document["status"] != "ok" and document["summary"]["confidence"] is None
    assert not list(root.glob(".holdout_score.json.*"))  # no temporary left behind
    assert run.code in (0, 2, 3, 70, 130)


# --- align -------------------------------------------------------------------------------------------

@pytest.fixture
def gnss_workspace(tmp_path: Path) -> Path:
    """A synthetic model with exact GNSS (a known similarity): the truth is RMSE ~0 m."""
    root = tmp_path / "ws"
    (root / "sparse" / "0").mkdir(parents=True)
    reconstruction = synthetic_reconstruction(20, 300)
    reconstruction.write_binary(str(root / "sparse" / "0"))
    centres = {reconstruction.image(i).name: np.asarray(reconstruction.image(i).projection_center())
               for i in reconstruction.reg_image_ids()}
    write_gnss_file(root / "gnss.txt", {n: true_metric(c) for n, c in centres.items()})
    return root


def similarity_fit_raises(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(sim3, "fit_similarity", raising(np.linalg.LinAlgError("SVD did not converge")))
    mp.setattr(align, "fit_similarity", raising(np.linalg.LinAlgError("SVD did not converge")), raising=False)


def similarity_scale_nan(mp: pytest.MonkeyPatch, _: Path) -> None:
    real = sim3.fit_similarity

    def nan_scale(*args: Any, **kwargs: Any) -> Any:
        fitted = real(*args, **kwargs)
        return type(fitted)(math.nan, fitted.rotation, fitted.translation)

    mp.setattr(align, "fit_similarity", nan_scale, raising=False)


def ecef_transform_infinite(mp: pytest.MonkeyPatch, _: Path) -> None:
    real = frames.LocalFrame.enu

    def infinite(self: Any, *args: Any, **kwargs: Any) -> Any:
        return np.full_like(real(self, *args, **kwargs), np.inf)

    mp.setattr(frames.LocalFrame, "enu", infinite)


def gnss_file_vanishes(_: pytest.MonkeyPatch, root: Path) -> None:
    (root / "gnss.txt").unlink()


ALIGN_FAULTS: list[Fault] = [similarity_fit_raises, similarity_scale_nan, ecef_transform_infinite,
                             gnss_file_vanishes, disk_full_on_write, pose_accessor_raises]


@pytest.mark.parametrize("fault", ALIGN_FAULTS, ids=lambda f: f.__name__)
def test_align_faults_never_report_a_good_fit(fault: Fault, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str], gnss_workspace: Path) -> None:
    root = gnss_workspace
    truth = run_cli(capsys, "align", root, "--gnss-source", "file", "--gnss", root / "gnss.txt", "--json", "-")
    assert truth.code == 0 and truth.json()["summary"]["rmse_m"] < 1e-6
    assert truth.json()["summary"]["scale"] == pytest.approx(TRUE_SCALE)
    with monkeypatch.context() as mp:
        fault(mp, root)
        run = run_cli(capsys, "align", root, "--gnss-source", "file", "--gnss", root / "gnss.txt")
    assert "Traceback" not in run.stderr
    result = root / "holdout_align.json"
    if run.code in (3, 70):  # a result file now says there is no figure
        assert json.loads(result.read_text())["status"] in ("no_evaluable_views", "error")
    if run.code == 0:
        summary = json.loads(result.read_text())["summary"]
        pytest.fail(f"{fault.__name__} gave exit 0 with rmse {summary['rmse_m']}")
    assert not result.exists() or json.loads(result.read_text())["status"] != "ok"
    assert not list(root.glob(".holdout_align.json.*"))


def test_fault_list_is_long_enough() -> None:
    assert len({f.__name__ for f in SCORE_FAULTS + ALIGN_FAULTS + HARNESS_AND_CHECK}) >= 30


def test_sqlite_error_type_is_what_a_corrupt_file_raises(tmp_path: Path) -> None:
    """The database fault above is real SQLite behaviour, not an invented exception."""
    path = tmp_path / "x.db"
    connection = sqlite3.connect(path)
    connection.execute("CREATE TABLE t (x)")
    connection.executemany("INSERT INTO t VALUES (?)", [(os.urandom(500),) for _ in range(200)])
    connection.commit()
    connection.close()
    data = path.read_bytes()
    path.write_bytes(data[:4096] + b"\x00" * (len(data) - 4096))
    with pytest.raises(sqlite3.DatabaseError):
        sqlite3.connect(path).execute("SELECT count(*) FROM t").fetchall()



# --- the degradation harness, remap and check ----------------------------------------------------------

def copy_disk_full(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(db_copy.shutil, "copyfile", raising(OSError(errno.ENOSPC, "No space left on device")))


def prune_fails_midway(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(degrade, "prune_copy", raising(sqlite3.OperationalError("disk I/O error")))


def shuffle_fails_midway(mp: pytest.MonkeyPatch, _: Path) -> None:
    real = degrade.permute_second_column
    calls: list[int] = []

    def fail_third(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        if len(calls) == 3:
            raise sqlite3.OperationalError("disk I/O error")
        return real(*args, **kwargs)

    mp.setattr(degrade, "permute_second_column", fail_third)


def scan_fails_during_copy(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(degrade, "verified_inlier_counts", raising(sqlite3.OperationalError("disk I/O error")))


def mapper_raises(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(stability, "run_mapping", raising(RuntimeError("Ceres failed")))


def mapper_returns_nothing(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(stability, "run_mapping", lambda *a, **k: {})


HARNESS_FAULTS: list[tuple[list[str], Fault]] = [
    (["subsample", "--every", "2"], disk_full_on_write),
    (["subsample", "--every", "2"], prune_fails_midway),
    (["corrupt", "--fraction", "0.5", "--seed", "1"], copy_disk_full),
    (["corrupt", "--fraction", "0.5", "--seed", "1"], shuffle_fails_midway),
    (["corrupt", "--fraction", "0.5", "--seed", "1"], scan_fails_during_copy),
    (["remap"], mapper_raises),
    (["remap"], copy_disk_full),
]


@pytest.mark.parametrize(("args", "fault"), HARNESS_FAULTS, ids=lambda x: x.__name__ if callable(x) else x[0])
def test_harness_faults_leave_no_output(args: list[str], fault: Fault, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str],
                                        synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    root = synthetic_workspace(20, 200)
    before = hashlib.sha256((root / "database.db").read_bytes()).hexdigest()
    out = tmp_path / "out"
    with monkeypatch.context() as mp:
        fault(mp, root)
        run = run_cli(capsys, args[0], root, *args[1:], "-o", out)
    assert run.code in (2, 70) and "Traceback" not in run.stderr
    assert not out.exists() and not list(tmp_path.glob(".out.*"))
    assert hashlib.sha256((root / "database.db").read_bytes()).hexdigest() == before


def test_remap_that_maps_nothing_is_no_stability_result(monkeypatch: pytest.MonkeyPatch,
                                                        capsys: pytest.CaptureFixture[str],
                                                        synthetic_workspace: Callable[..., Path],
                                                        tmp_path: Path) -> None:
    root = synthetic_workspace(20, 200)
    with monkeypatch.context() as mp:
        mapper_returns_nothing(mp, root)
        run = run_cli(capsys, "remap", root, "--train-only", "-o", tmp_path / "out")
    document = json.loads((tmp_path / "out" / "holdout_stability.json").read_text())
    assert document["status"] != "ok" and document["summary"]["confidence"] is None, (run.code, document["status"])
    # docs/reliability.md: exit 3, no score, on a plain line (not an error) and without a traceback.
    assert (run.code, run.stderr.strip().splitlines()[-1]) == (
        3, "colmap-holdout: remap: the mapper registered no model: no stability score (never a pass)"), run.stderr
    assert "Traceback" not in run.stderr


def score_internal_error(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(check, "score_workspace", raising(RuntimeError("evaluator bug")))


def align_internal_error(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(check, "align_workspace", raising(RuntimeError("evaluator bug")))


def score_all_views_fail(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose", lambda *a, **k: None)


def depth_refit_unusable(mp: pytest.MonkeyPatch, _: Path) -> None:
    """Every bundle adjustment of the depth profile ends with an unusable solution."""
    mp.setattr(depth, "adjust_fixed_focal", lambda model, seed, refine_focal=False: (0, "FAILURE", False))


def depth_profile_internal_error(mp: pytest.MonkeyPatch, _: Path) -> None:
    mp.setattr(points, "depth_profile", raising(RuntimeError("profile bug")))


def check_database_vanishes(_: pytest.MonkeyPatch, root: Path) -> None:
    (root / "database.db").unlink()


@pytest.fixture(scope="module")
def checked_sample(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the sample checked once without a fault: PASS at 12 m, its holdout_check.json beside it.

    The truth every check fault is measured against (the depth profile's +-6 m fixes the sample's
    3D points at 12 m; at 1 m they are UNVERIFIED), computed once for all of them.
    """
    from conftest import copy_workspace
    from helpers import cli_exit_code

    from colmap_holdout.sample import sample_workspace

    root = copy_workspace(sample_workspace(), tmp_path_factory.mktemp("checked") / "ws")
    assert cli_exit_code("check", root, "--tolerance", "12", "-q") == 0
    assert json.loads((root / "holdout_check.json").read_text())["summary"]["verdict"] == "PASS"
    return root


#: Each check fault's exit code, the verdict its holdout_check.json then holds, and the last line on stderr,
#: as docs/reliability.md states them. An internal error is exit 70 with ``verdict: ERROR`` in the file
#: (never a verdict: the stale PASS is replaced); a verdict ends on a plain line, ``error:`` only for 70.
CHECK_OUTCOMES: dict[str, tuple[int, str, str]] = {
    "score_internal_error": (70, "ERROR", "colmap-holdout: error: internal error: RuntimeError: evaluator bug"),
    "align_internal_error": (70, "ERROR", "colmap-holdout: error: internal error: RuntimeError: evaluator bug"),
    "score_all_views_fail": (1, "FAIL", "colmap-holdout: check: FAIL (failing findings: internal consistency)"),
    "check_database_vanishes": (5, "UNVERIFIED", "colmap-holdout: check: UNVERIFIED (unverified findings: "
                                                 "completeness, external accuracy, 3D points)"),
    "depth_refit_unusable": (5, "UNVERIFIED", "colmap-holdout: check: UNVERIFIED (unverified findings: 3D points)"),
    "depth_profile_internal_error": (70, "ERROR", "colmap-holdout: error: internal error: RuntimeError: profile bug"),
}
CHECK_FAULTS: list[Fault] = [score_internal_error, align_internal_error, score_all_views_fail,
                             check_database_vanishes, depth_refit_unusable, depth_profile_internal_error]


@pytest.mark.xdist_group("check_faults")  # one worker: the fault-free check is computed once
@pytest.mark.parametrize("fault", CHECK_FAULTS, ids=lambda f: f.__name__)
def test_check_faults_never_pass(fault: Fault, checked_sample: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from conftest import copy_workspace

    code, verdict, last_line = CHECK_OUTCOMES[fault.__name__]
    root = copy_workspace(checked_sample, tmp_path / "ws")  # with the fault-free PASS written beside it
    with monkeypatch.context() as mp:
        fault(mp, root)
        run = run_cli(capsys, "check", root, "--tolerance", "12", "-q")
    assert "Traceback" not in run.stderr and "Traceback" not in run.stdout
    assert (run.code, run.stderr.strip().splitlines()[-1]) == (code, last_line), run.stderr
    assert json.loads((root / "holdout_check.json").read_text())["summary"]["verdict"] == verdict


def test_check_fault_outcomes_are_the_documented_ones() -> None:
    """Every check fault is pinned, and docs/reliability.md states the same exit and verdict for it."""
    assert set(CHECK_OUTCOMES) == {f.__name__ for f in CHECK_FAULTS}
    page = (Path(__file__).resolve().parent.parent / "docs" / "reliability.md").read_text()
    for name, (code, verdict, _) in CHECK_OUTCOMES.items():
        row = next((line for line in page.splitlines() if line.startswith(f"| check | `{name}` |")), None)
        assert row is not None, f"docs/reliability.md has no row for {name}"
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        assert cells[2] == str(code) and cells[3].startswith(f"verdict {verdict}"), row


HARNESS_AND_CHECK = [f for _, f in HARNESS_FAULTS] + [mapper_returns_nothing, *CHECK_FAULTS]
