"""The scripts the walkthroughs run write what the walkthroughs show (``docs/outputs/``, which the pages include)."""

from __future__ import annotations

import functools
import importlib.util
import json
import sqlite3
import sys
from pathlib import Path
from types import ModuleType

import georeferenced
import pytest

from colmap_holdout.io.workspace import load_workspace

REPO = Path(__file__).resolve().parents[1]


def shown(name: str) -> str:
    """The output ``docs/outputs/NAME.txt`` that a walkthrough includes (``scripts/docs_outputs.py`` writes it)."""
    return (REPO / "docs" / "outputs" / f"{name}.txt").read_text()


def script(name: str) -> ModuleType:
    """``scripts/NAME.py`` imported as a module."""
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], name: str, *args: str) -> str:
    """Run the script's ``main`` with ``args`` and return what it printed."""
    monkeypatch.setattr(sys, "argv", [name, *args])
    script(name).main()
    return capsys.readouterr().out


def test_the_walkthrough_scripts_write_what_the_pages_show(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(georeferenced, "read_sample", functools.cache(georeferenced.read_sample))  # one align run
    gcps = tmp_path / "gcp_list.txt"
    printed = run(monkeypatch, capsys, "sample_checkpoints", str(gcps))
    page = shown("sample_checkpoints")
    assert printed.replace(str(tmp_path) + "/", "").strip() in page
    lines = gcps.read_text().splitlines()
    assert lines[0] == "WGS84 UTM 15N" and len(lines) == 99  # 25 checkpoints, 98 observations
    assert lines[1] in page and len({line.split()[-1] for line in lines[1:]}) == 25

    project = tmp_path / "odm_project"
    printed = run(monkeypatch, capsys, "sample_odm_project", str(project))
    page = shown("odm_projects")
    assert printed.replace(str(tmp_path) + "/", "").strip() in page
    workspace = load_workspace(project)
    assert workspace.format == "odm" and len(workspace.registered_names) == 18
    reference = json.loads((project / "opensfm" / "reference_lla.json").read_text())
    assert reference["latitude"] == pytest.approx(46.84260708385044, abs=1e-12)


def test_the_checkpoint_script_writes_the_deliveries_without_camera_gnss(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(georeferenced, "read_sample", functools.cache(georeferenced.read_sample))  # one align run
    monkeypatch.chdir(tmp_path)
    printed = run(monkeypatch, capsys, "sample_checkpoints", "gcp_list.txt", "--without-gnss", "sample_nognss",
                  "--utm-delivery", "delivery_utm")
    page = shown("sample_checkpoints_control")
    assert printed.strip() in page and len(printed.splitlines()) == 4
    bare = load_workspace(tmp_path / "sample_nognss")
    with sqlite3.connect(tmp_path / "sample_nognss" / "database.db") as connection:
        assert connection.execute("SELECT COUNT(*) FROM pose_priors").fetchone() == (0,)
    connection.close()
    assert len(bare.registered_names) == 18
    assert not (tmp_path / "delivery_utm" / "database.db").exists()
    utm = load_workspace(tmp_path / "delivery_utm")
    east = sorted(image.projection_center()[0] for image in utm.reconstruction.images.values())
    assert 576_600 < east[0] < east[-1] < 576_800  # camera centres in UTM 15N metres, near the sample's GNSS

    printed = run(monkeypatch, capsys, "sample_checkpoints", "checkpoints.txt", "--count", "5", "--seed", "4",
                  "--unnamed")
    assert printed.strip() in shown("check_odm_checkpoints")
    lines = (tmp_path / "checkpoints.txt").read_text().splitlines()
    assert lines[0] == "WGS84 UTM 15N" and {len(line.split()) for line in lines[1:]} == {6}  # no GCP names
