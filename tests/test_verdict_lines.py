"""A verdict is not an error (SPEC "Outputs"): FAIL and UNVERIFIED end on a plain line, ``error:`` is for 2 and 70.

And the bare ``colmap-holdout`` prints the help as ``--help`` does, exit 0.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers import assert_one_line_result, run_cli

from colmap_holdout.commands import EXIT_FAIL, EXIT_UNVERIFIED


def test_check_unverified_and_fail_lines_carry_no_error(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    unverified = run_cli(capsys, "check", "--sample", "--no-depth-profile")
    assert assert_one_line_result(unverified, EXIT_UNVERIFIED) == (
        "colmap-holdout: check: UNVERIFIED (unverified findings: 3D points)")
    failed = run_cli(capsys, "check", "--sample", "--tolerance", "0.45", "--no-depth-profile", "--force", "-q")
    assert assert_one_line_result(failed, EXIT_FAIL) == (
        "colmap-holdout: check: FAIL (failing findings: external accuracy)")
    assert "error:" not in unverified.stdout + failed.stdout
    assert "CHECK: UNVERIFIED" in unverified.stdout
    written = (tmp_path / "holdout_check.json").read_text()
    assert "np." not in unverified.stdout + written  # no numpy repr in any line, warning or note


def test_batch_verdict_line_carries_no_error(capsys: pytest.CaptureFixture[str],
                                             synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    """Two workspaces without GNSS: UNVERIFIED over both; one that cannot be checked (ERROR) makes it FAIL."""
    first, second = synthetic_workspace(16, 200), synthetic_workspace(18, 200)
    run = run_cli(capsys, "check", first, second, "--no-depth-profile", "-q")
    assert assert_one_line_result(run, EXIT_UNVERIFIED) == (
        "colmap-holdout: check: UNVERIFIED over 2 workspaces (2 UNVERIFIED)")
    (tmp_path / "broken").mkdir()
    broken = run_cli(capsys, "check", first, tmp_path / "broken", "--no-depth-profile", "-q")
    assert assert_one_line_result(broken, EXIT_FAIL) == (
        "colmap-holdout: check: FAIL over 2 workspaces (1 ERROR, 1 UNVERIFIED)")


def test_report_prints_the_verdict_without_error(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """``report`` exits 0 whatever the verdict (it is on the page); its line names the verdict, never ``error:``."""
    monkeypatch.chdir(tmp_path)
    run = run_cli(capsys, "report", "--sample", "--no-depth-profile")
    assert run.code == 0 and run.stderr == "", run.stderr
    assert run.stdout.startswith("check verdict: UNVERIFIED (") and "error:" not in run.stdout


def test_bad_input_and_internal_error_keep_error(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """The other side of the rule: exit 2 and exit 70 still say ``error:``."""
    bad = run_cli(capsys, "check", tmp_path / "missing")
    assert bad.code == 2 and bad.stderr.startswith("colmap-holdout: error: "), bad.stderr
    from colmap_holdout.delivery import check

    def bug(*args: object, **kwargs: object) -> None:
        raise RuntimeError("evaluator bug")

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(check, "score_workspace", bug)
    internal = run_cli(capsys, "check", "--sample", "--no-depth-profile", "-q")
    assert internal.code == 70
    assert internal.stderr.strip() == "colmap-holdout: error: internal error: RuntimeError: evaluator bug"


def test_the_bare_command_prints_the_help_as_help_does() -> None:
    bare = subprocess.run([sys.executable, "-m", "colmap_holdout"], capture_output=True, text=True, check=False)
    helped = subprocess.run([sys.executable, "-m", "colmap_holdout", "--help"], capture_output=True, text=True,
                            check=False)
    assert (bare.returncode, bare.stderr) == (0, "")
    assert bare.stdout == helped.stdout and bare.stdout.startswith("Usage: colmap-holdout [OPTIONS] COMMAND")
    assert "\n  check " in bare.stdout and "error:" not in bare.stdout
