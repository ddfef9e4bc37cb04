"""Durable outputs: every file is fsynced before its rename and its folder after (issue 14).

A killed process is covered by the renames (``tests/test_kill_safety.py``); a power cut
also needs the data and the names on disk. That cannot be observed without cutting the
power, so these tests record the calls themselves: ``os.fsync`` and ``os.replace`` are
wrapped (the real calls still happen), each fsync is resolved to the path its descriptor
names (``/proc/self/fd``), and the order is checked against the rule:

- a file: fsync(temporary) -> replace(temporary, destination) -> fsync(its folder);
- a new workspace: every file and every folder of the staging folder fsynced, bottom up,
  then replace(staging, destination), then fsync(the parent folder).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from colmap_holdout.io.output import write_json_atomic
from tests.helpers import run_cli

pytestmark = pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")


@dataclass(frozen=True)
class Call:
    """One recorded call: ("fsync", path) or ("replace", source, destination)."""

    op: str
    path: str
    destination: str = ""


class Recorder:
    """The fsync and replace calls of the code under test, in order."""

    def __init__(self) -> None:
        self.calls: list[Call] = []

    def fsynced(self, path: Path) -> int:
        """Index of the first fsync of ``path`` (fails when it was never fsynced)."""
        target = str(path)
        for index, call in enumerate(self.calls):
            if call.op == "fsync" and call.path == target:
                return index
        raise AssertionError(f"never fsynced: {path}\n" + "\n".join(map(str, self.calls)))

    def last_fsync(self, path: Path) -> int:
        """Index of the last fsync of ``path``."""
        indices = [i for i, call in enumerate(self.calls) if call.op == "fsync" and call.path == str(path)]
        assert indices, f"never fsynced: {path}"
        return indices[-1]

    def replaced_onto(self, destination: Path) -> tuple[int, Path]:
        """Index and source of the (single) rename onto ``destination``."""
        found = [(i, Path(c.path)) for i, c in enumerate(self.calls)
                 if c.op == "replace" and c.destination == str(destination)]
        assert len(found) == 1, f"{len(found)} renames onto {destination}: {self.calls}"
        return found[0]

    def assert_durable_file(self, destination: Path) -> None:
        """fsync(temporary) -> replace(temporary, destination) -> fsync(folder), nothing in between for it."""
        replaced, temporary = self.replaced_onto(destination)
        assert temporary.parent == destination.parent and temporary.name.startswith(f".{destination.name}.")
        synced = self.fsynced(temporary)
        assert synced < replaced
        after = [i for i, c in enumerate(self.calls) if c.op == "fsync" and c.path == str(destination.parent)]
        assert any(i > replaced for i in after), f"{destination.parent} not fsynced after the rename"


@pytest.fixture
def recorder(monkeypatch: pytest.MonkeyPatch) -> Iterator[Recorder]:
    """Wrap os.fsync and os.replace; the real calls still happen."""
    record = Recorder()
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd: int) -> None:
        record.calls.append(Call("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    def replace(source: str | os.PathLike[str], destination: str | os.PathLike[str], **kwargs: object) -> None:
        record.calls.append(Call("replace", str(Path(source).resolve()), str(Path(destination).absolute())))
        real_replace(source, destination, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    yield record


def test_a_json_output_is_fsynced_then_renamed_then_its_folder_fsynced(recorder: Recorder, tmp_path: Path) -> None:
    destination = (tmp_path / "result.json").resolve()
    write_json_atomic(destination, {"a": 1})
    assert destination.read_text() == '{\n  "a": 1\n}\n'
    assert [c.op for c in recorder.calls] == ["fsync", "replace", "fsync"]
    recorder.assert_durable_file(destination)


def test_a_score_result_is_durable(recorder: Recorder, synthetic_workspace: Callable[..., Path],
                                   capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace().resolve()
    assert run_cli(capsys, "score", workspace, "-q").code == 0
    recorder.assert_durable_file(workspace / "holdout_score.json")


def staged_paths(root: Path) -> tuple[list[Path], list[Path], list[Path]]:
    """The regular files, folders (root included) and symlinks of a finished workspace."""
    files, folders, links = [], [root], []
    for folder, subfolders, names in os.walk(root):
        for name in subfolders + names:
            path = Path(folder) / name
            if path.is_symlink():
                links.append(path)
            elif path.is_dir():
                folders.append(path)
            else:
                files.append(path)
    return files, folders, links


def test_a_subsampled_workspace_is_fsynced_as_a_whole_before_it_appears(
        recorder: Recorder, synthetic_workspace: Callable[..., Path], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace().resolve()
    (workspace / "images").mkdir()
    (workspace / "images" / "image0001.png").write_bytes(b"not read")
    output = (tmp_path / "d1_k2").resolve()
    assert run_cli(capsys, "subsample", workspace, "--every", "2", "-o", output, "-q").code == 0
    appeared, staging = recorder.replaced_onto(output)
    assert staging.parent == output.parent and staging.name.endswith(".partial")
    files, folders, links = staged_paths(output)
    assert {p.name for p in files} == {"database.db", "holdout_subsample.json"}
    assert [p.name for p in links] == ["images"]
    in_staging = {p: staging / p.relative_to(output) for p in files + folders}
    for final, staged in in_staging.items():  # everything durable before the folder gets its name
        assert recorder.last_fsync(staged) < appeared, final
    for folder in folders:  # bottom up: a folder after everything in it
        inside = [p for p in files + folders if p.parent == folder]
        assert all(recorder.last_fsync(in_staging[p]) < recorder.last_fsync(in_staging[folder]) for p in inside)
    assert recorder.last_fsync(staging) == appeared - 1  # the staging folder itself last, then the rename
    assert recorder.last_fsync(output.parent) > appeared  # then the parent, which now names it
    assert not any(c.path.startswith(str(workspace / "images")) for c in recorder.calls)  # links not followed
    recorder.assert_durable_file(staging / "holdout_subsample.json")  # the record, written inside the staging


def test_the_html_report_is_durable(recorder: Recorder, synthetic_workspace: Callable[..., Path],
                                    capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace().resolve()
    run = run_cli(capsys, "report", workspace, "-q")
    assert run.code == 0, run.stderr
    assert (workspace / "holdout_report.html").read_text().startswith("<!DOCTYPE html>")
    recorder.assert_durable_file(workspace / "holdout_report.html")


def test_the_batch_summary_csv_and_each_check_are_durable(recorder: Recorder,
                                                          synthetic_workspace: Callable[..., Path], tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace().resolve()
    summary = (tmp_path / "summary.csv").resolve()
    assert run_cli(capsys, "check", workspace, "--summary", summary, "-q").code == 5
    assert summary.read_text().startswith("workspace,format,verdict,")
    recorder.assert_durable_file(summary)
    recorder.assert_durable_file(workspace / "holdout_check.json")
    assert recorder.replaced_onto(summary)[0] > recorder.replaced_onto(workspace / "holdout_check.json")[0]


def test_a_sweep_level_is_durable_before_its_row_says_it_is_done(
        recorder: Recorder, synthetic_workspace: Callable[..., Path], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace().resolve()
    output = (tmp_path / "sweep").resolve()
    run = run_cli(capsys, "sweep", workspace, "--mode", "fraction", "--levels", "0.2", "-o", output, "-q")
    assert run.code == 0, run.stderr
    level = output / "levels" / "0.2"
    row = level / "row.json"
    done, _ = recorder.replaced_onto(row)
    files, folders, _links = staged_paths(level)
    assert {p.name for p in files} >= {"row.json", "holdout_score.json"}
    for path in files + folders:
        if path != row:
            assert recorder.fsynced(path) < done, path
    assert recorder.last_fsync(level.parent) > done  # levels/ names the level durably
    recorder.assert_durable_file(row)
    recorder.assert_durable_file(output / "sweep.csv")
    recorder.assert_durable_file(output / "sweep.json")
    assert recorder.fsynced(output.parent) < done  # the sweep folder itself, when it was created
