"""Byte-identical outputs over reruns: score, align, corrupt and subsample (no timestamps are written)."""

from __future__ import annotations

import hashlib
import stat
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers import run_cli


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.parametrize("args", [
    ("subsample", "--every", "2"),
    ("corrupt", "--fraction", "0.5", "--seed", "9"),
])
def test_degraded_copies_are_byte_identical(args: tuple[str, ...], capsys: pytest.CaptureFixture[str],
                                            synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    runs = []
    for k in range(3):
        out = tmp_path / f"run{k}"
        assert run_cli(capsys, args[0], workspace, *args[1:], "-o", out, "-q").code == 0
        runs.append(digests(out))
    assert runs[0] == runs[1] == runs[2] and len(runs[0]) >= 2


def test_score_and_align_are_byte_identical(capsys: pytest.CaptureFixture[str], brighton_workspace: Path,
                                            tmp_path: Path) -> None:
    for command in ("score", "align"):
        outputs = set()
        for k in range(3):
            target = tmp_path / f"{command}{k}.json"
            threads = ("--threads", str(1 + k % 2)) if command == "score" else ()
            assert run_cli(capsys, command, brighton_workspace, *threads, "--output", target, "-q").code == 0
            outputs.add(target.read_bytes())
        assert len(outputs) == 1


@pytest.mark.usefixtures("team_umask")
def test_results_are_readable_by_the_team(capsys: pytest.CaptureFixture[str],
                                          synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(20, 200)
    assert run_cli(capsys, "score", workspace, "-q").code == 0
    mode = stat.S_IMODE((workspace / "holdout_score.json").stat().st_mode)
    assert mode & 0o044 == 0o044  # group and others can read (umask 022), not mkstemp's 0600
