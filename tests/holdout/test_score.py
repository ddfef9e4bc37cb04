"""v1 score on synthetic scenes with known answers, on real captures, and failing closed."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pycolmap
import pytest
from conftest import REPO, synthetic_reconstruction
from helpers import rotate_stored_pose

from colmap_holdout.holdout import relocalize
from colmap_holdout.holdout.score import ScoreParameters, score_reconstruction
from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK
from colmap_holdout.io.workspace import load_workspace, registered_names


def test_perfect_model_scores_one_with_near_zero_errors() -> None:
    reconstruction = synthetic_reconstruction(30, 400)
    status, summary, rows = score_reconstruction(reconstruction, ScoreParameters())
    assert status == STATUS_OK
    assert summary["n_held_out"] == 3
    assert summary["confidence"] == 1.0 and summary["mAA_fine"] == 1.0 and summary["loc_rate"] == 1.0
    assert summary["median_rot_err_deg"] < 1e-6
    assert summary["median_centre_offset"] < 1e-6
    assert all(row["n_trusted"] == 400 for row in rows)


@pytest.mark.parametrize("angle", [0.5, 2.0, 4.0, 10.0])
def test_perturbed_held_out_pose_gives_the_rotation_back(angle: float) -> None:
    reconstruction = synthetic_reconstruction(30, 400)
    held_out = hashed_holdout(registered_names(reconstruction))
    rotate_stored_pose(reconstruction, held_out[0], [0.0, angle, 0.0])
    _, summary, rows = score_reconstruction(reconstruction, ScoreParameters())
    by_name = {row["name"]: row for row in rows}
    assert by_name[held_out[0]]["rot_err_deg"] == pytest.approx(angle, abs=1e-6)
    assert by_name[held_out[0]]["dir_err_deg"] == pytest.approx(0.0, abs=1e-6)
    assert all(by_name[n]["err_deg"] < 1e-6 for n in held_out[1:])
    expected = sum((2 + (angle < t)) / 3 for t in (1, 3, 5)) / 3
    assert summary["confidence"] == pytest.approx(expected)


def test_tau_excludes_points_only_held_out_views_support() -> None:
    reconstruction = synthetic_reconstruction(10, 200, track_length=3)
    params = ScoreParameters(holdout=("camera000001_frame000000.png",), tau=3)
    _, summary, rows = score_reconstruction(reconstruction, params)
    held = reconstruction.find_image_with_name("camera000001_frame000000.png").image_id
    expected = sum(
        len({e.image_id for e in p.track.elements} - {held}) >= 3 for p in reconstruction.points3D.values()
    )
    assert summary["n_trusted_points"] == expected
    assert 0 < expected < reconstruction.num_points3D()


def test_leaked_ablation_uses_every_observed_point() -> None:
    reconstruction = synthetic_reconstruction(10, 200, track_length=3)
    name = "camera000001_frame000000.png"
    observed = reconstruction.find_image_with_name(name).num_points3D
    _, _, barrier_rows = score_reconstruction(reconstruction, ScoreParameters(holdout=(name,), tau=3))
    _, _, leaked_rows = score_reconstruction(reconstruction, ScoreParameters(holdout=(name,), tau=3, barrier=False))
    assert leaked_rows[0]["n_trusted"] == observed > barrier_rows[0]["n_trusted"]


def test_model_without_points_is_no_evaluable_views() -> None:
    reconstruction = synthetic_reconstruction(20, 100)
    reconstruction.delete_all_points2D_and_points3D()
    status, summary, rows = score_reconstruction(reconstruction, ScoreParameters())
    assert status == STATUS_NO_EVALUABLE
    assert summary["confidence"] is None and summary["mAA_by_threshold"] is None
    assert summary["loc_rate"] == 0.0
    assert all(not row["localized"] and "trusted correspondences" in row["reason"] for row in rows)


def test_fewer_than_four_trusted_points_fail_the_view() -> None:
    reconstruction = synthetic_reconstruction(20, 100)
    status, summary, rows = score_reconstruction(reconstruction, ScoreParameters(tau=50))
    assert status == STATUS_NO_EVALUABLE and summary["confidence"] is None
    assert rows[0]["n_trusted"] == 0


def test_a_raising_estimator_fails_closed(monkeypatch: pytest.MonkeyPatch) -> None:
    reconstruction = synthetic_reconstruction(20, 100)

    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("incompatible function arguments")

    monkeypatch.setattr(relocalize.pycolmap, "estimate_and_refine_absolute_pose", broken)
    status, summary, rows = score_reconstruction(reconstruction, ScoreParameters())
    assert status == STATUS_NO_EVALUABLE and summary["confidence"] is None
    assert all(row["reason"].startswith("error: TypeError") for row in rows)


def test_one_failing_view_lowers_the_score(monkeypatch: pytest.MonkeyPatch) -> None:
    reconstruction = synthetic_reconstruction(40, 200)
    held_out = hashed_holdout(registered_names(reconstruction))
    real = relocalize.estimate_pose
    calls: list[int] = []

    def fail_first(*args: object, **kwargs: object) -> object:
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("boom")
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(relocalize, "estimate_pose", fail_first)
    status, summary, _ = score_reconstruction(reconstruction, ScoreParameters())
    assert status == STATUS_OK
    assert summary["confidence"] == pytest.approx((len(held_out) - 1) / len(held_out))
    assert summary["loc_rate"] < 1.0


def test_nan_pose_from_estimator_is_a_failure(monkeypatch: pytest.MonkeyPatch) -> None:
    reconstruction = synthetic_reconstruction(20, 100)
    nan_pose = pycolmap.Rigid3d(pycolmap.Rotation3d(), [math.nan, 0.0, 0.0])
    monkeypatch.setattr(relocalize, "estimate_pose", lambda *a, **k: (nan_pose, 100))
    status, summary, rows = score_reconstruction(reconstruction, ScoreParameters())
    assert status == STATUS_NO_EVALUABLE and summary["confidence"] is None
    assert rows[0]["reason"] == "pose is not finite"


def load_worked_example() -> object:
    spec = importlib.util.spec_from_file_location("worked_example", REPO / "scripts" / "worked_example.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["worked_example"] = module
    spec.loader.exec_module(module)
    return module


def test_worked_example_numbers() -> None:
    results = load_worked_example().run()  # type: ignore[attr-defined]
    barrier, leaked, limit, scaled = (results[k] for k in ("a_barrier", "a_no_barrier", "a_leaked_limit", "b_scaled"))
    assert round(barrier["rot_err_deg"], 2) == 4.00 and round(barrier["dir_err_deg"], 2) == 0.00
    assert barrier["n_trusted"] == 4 and barrier["flagged_at"] == [1.0, 3.0]
    assert leaked["n_trusted"] == 6 and leaked["rot_err_deg"] < barrier["rot_err_deg"]
    assert limit["rot_err_deg"] < 1e-6 and limit["flagged_at"] == []
    assert scaled["rot_err_deg"] < 1e-9 and scaled["dir_err_deg"] < 1e-9
    assert scaled["rms_point_displacement"] > 0.05


@pytest.mark.parametrize("fixture", ["brighton_workspace", "temple_workspace"])
def test_real_nominal_models_are_internally_consistent(fixture: str, request: pytest.FixtureRequest) -> None:
    workspace = load_workspace(request.getfixturevalue(fixture))
    status, summary, rows = score_reconstruction(workspace.reconstruction, ScoreParameters())
    assert status == STATUS_OK
    assert summary["confidence"] == 1.0 and summary["loc_rate"] == 1.0
    assert summary["median_rot_err_deg"] < 0.1
    assert all(row["n_trusted"] >= 50 for row in rows)
    assert workspace.registration_rate == 1.0


def test_real_model_seeds_move_the_split_not_the_verdict(brighton_workspace: Path) -> None:
    workspace = load_workspace(brighton_workspace)
    held = set()
    for seed in range(5):
        _, summary, _ = score_reconstruction(workspace.reconstruction, ScoreParameters(seed=seed))
        held.add(tuple(summary["held_out"]))
        assert summary["confidence"] == 1.0
    assert len(held) > 1
