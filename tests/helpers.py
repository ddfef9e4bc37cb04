"""Test helpers that are not fixtures: running the CLI in-process, editing poses."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
import pytest
from scipy.spatial.transform import Rotation

from colmap_holdout.commands import main


@dataclass
class CliRun:
    code: int
    stdout: str
    stderr: str

    def json(self) -> dict[str, Any]:
        return dict(json.loads(self.stdout))


def run_cli(capsys: pytest.CaptureFixture[str], *args: str | Path) -> CliRun:
    """Run ``colmap-holdout ARGS`` in-process and capture its exit code and streams."""
    capsys.readouterr()
    code = cli_exit_code(*args)
    captured = capsys.readouterr()
    return CliRun(code, captured.out, captured.err)


def cli_exit_code(*args: str | Path) -> int:
    """Run ``colmap-holdout ARGS`` in-process (streams left to pytest) and return its exit code."""
    try:
        main([str(a) for a in args])
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def assert_one_line_error(run: CliRun, code: int = 2) -> None:
    """Exit ``code`` with exactly one line on stderr and no traceback."""
    assert run.code == code, (run.code, run.stderr)
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("colmap-holdout: error: ")
    assert "Traceback" not in run.stderr


def assert_one_line_result(run: CliRun, code: int) -> str:
    """Exit ``code`` (a verdict, an unmet gate, no score) ending on one plain ``colmap-holdout:`` line, no ``error:``.

    Returns that last line. Only bad input (2), an internal error (70) and an interruption say ``error:``.
    """
    assert run.code == code, (run.code, run.stderr)
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert lines and lines[-1].startswith("colmap-holdout: "), run.stderr
    assert "error:" not in lines[-1] and "Traceback" not in run.stderr, run.stderr
    return lines[-1]


def rotate_stored_pose(reconstruction: pycolmap.Reconstruction, name: str, rotvec_deg: list[float]) -> None:
    """Rotate the stored orientation of one image by a known rotation (camera frame), centre kept in t."""
    image = reconstruction.find_image_with_name(name)
    pose = image.cam_from_world()
    delta = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    rotated = pycolmap.Rigid3d(pycolmap.Rotation3d(delta @ pose.rotation.matrix()), pose.translation)
    reconstruction.frame(image.frame_id).set_cam_from_world(image.camera_id, rotated)
