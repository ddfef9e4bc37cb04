"""Bad OpenSfM / ODM input: one line naming the file and the problem, exit 2, nothing written or changed."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from helpers import assert_one_line_error, run_cli
from opensfm_writer import write_dataset
from test_bad_inputs import snapshot

from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace


def edit_json(change: Callable[[list[dict[str, Any]]], None]) -> Callable[[Path], None]:
    """A setup that edits the dataset's reconstruction.json in place."""
    def setup(dataset: Path) -> None:
        path = dataset / "reconstruction.json"
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
    return setup


def truncate(dataset: Path) -> None:
    path = dataset / "reconstruction.json"
    path.write_text(path.read_text()[:5000])


def unknown_projection(data: list[dict[str, Any]]) -> None:
    next(iter(data[0]["cameras"].values()))["projection_type"] = "dual"


def missing_camera(data: list[dict[str, Any]]) -> None:
    next(iter(data[0]["shots"].values()))["camera"] = "v2 no such camera"


def rig_instance(data: list[dict[str, Any]]) -> None:
    shots = sorted(data[0]["shots"])[:2]
    data[0]["rig_cameras"] = {"left": {"rotation": [0, 0, 0], "translation": [0, 0, 0]},
                              "right": {"rotation": [0, 0, 0], "translation": [0.3, 0, 0]}}
    data[0]["rig_instances"] = {"0": {"rotation": [0, 0, 0], "translation": [0, 0, 0],
                                      "rig_camera_ids": {shots[0]: "left", shots[1]: "right"}}}


def short_track_line(dataset: Path) -> None:
    path = dataset / "tracks.csv"
    lines = path.read_text().splitlines()
    lines[5] = "\t".join(lines[5].split("\t")[:4])
    path.write_text("\n".join(lines) + "\n")


CASES: dict[str, tuple[Callable[[Path], None], str, str]] = {
    "truncated_json": (truncate, "score", "reconstruction.json: not valid JSON"),
    "unknown_projection": (edit_json(unknown_projection), "align",
                           "has projection type 'dual', which is not supported"),
    "shot_with_missing_camera": (edit_json(missing_camera), "score",
                                 "uses camera 'v2 no such camera', which the reconstruction does not hold"),
    "track_line_too_short": (short_track_line, "score", "tracks.csv line 6: too few columns (4, expected 11"),
    "rig_instance": (edit_json(rig_instance), "check", "is a multi-camera rig; rig instances are not supported"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_opensfm_input(name: str, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    setup, command, expected = CASES[name]
    dataset = tmp_path / "dataset"
    write_dataset(load_workspace(sample_workspace()).reconstruction, dataset)
    setup(dataset)
    before = snapshot(tmp_path)
    run = run_cli(capsys, command, dataset, "-q")
    assert_one_line_error(run)
    assert expected in run.stderr, run.stderr
    assert str(dataset) in run.stderr  # the file is named
    assert snapshot(tmp_path) == before, "an input changed or an output was left behind"
