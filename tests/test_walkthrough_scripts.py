"""The scripts the walkthroughs run write what the walkthroughs show (``docs/walkthroughs/``)."""

from __future__ import annotations

import functools
import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import georeferenced
import pytest

from colmap_holdout.io.workspace import load_workspace

REPO = Path(__file__).resolve().parents[1]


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
    page = (REPO / "docs" / "walkthroughs" / "colmap-delivery.md").read_text()
    assert printed.replace(str(tmp_path) + "/", "").strip() in page
    lines = gcps.read_text().splitlines()
    assert lines[0] == "WGS84 UTM 15N" and len(lines) == 99  # 25 checkpoints, 98 observations
    assert lines[1] in page and len({line.split()[-1] for line in lines[1:]}) == 25

    project = tmp_path / "odm_project"
    printed = run(monkeypatch, capsys, "sample_odm_project", str(project))
    page = (REPO / "docs" / "walkthroughs" / "opendronemap.md").read_text()
    assert printed.replace(str(tmp_path) + "/", "").strip() in page
    workspace = load_workspace(project)
    assert workspace.format == "odm" and len(workspace.registered_names) == 18
    reference = json.loads((project / "opensfm" / "reference_lla.json").read_text())
    assert reference["latitude"] == pytest.approx(46.84260708385044, abs=1e-12)
