"""Security: no write through a planted symlink, overwrite only with --force, parameterised SQL."""

from __future__ import annotations

import ast
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import REPO
from helpers import assert_one_line_error, run_cli

pytestmark = pytest.mark.usefixtures("team_umask")


def test_planted_symlink_at_the_default_output_is_replaced_not_followed(
        capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (workspace / "holdout_score.json").symlink_to(victim)
    assert run_cli(capsys, "score", workspace, "-q").code == 0
    assert victim.read_text() == "precious"
    assert not (workspace / "holdout_score.json").is_symlink()


def test_symlinked_explicit_output_needs_force_and_is_never_followed(
        capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    link = tmp_path / "result.json"
    link.symlink_to(victim)
    assert_one_line_error(run_cli(capsys, "score", workspace, "--output", link))
    assert run_cli(capsys, "score", workspace, "--output", link, "--force", "-q").code == 0
    assert victim.read_text() == "precious" and not link.is_symlink()


def test_symlinked_output_folder_is_not_written_into(capsys: pytest.CaptureFixture[str],
                                                     synthetic_workspace: Callable[..., Path],
                                                     tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("keep")
    link = tmp_path / "out"
    link.symlink_to(elsewhere, target_is_directory=True)
    assert_one_line_error(run_cli(capsys, "subsample", workspace, "--every", "2", "-o", link))
    assert run_cli(capsys, "subsample", workspace, "--every", "2", "-o", link, "--force", "-q").code == 0
    assert sorted(p.name for p in elsewhere.iterdir()) == ["keep.txt"]
    assert not link.is_symlink() and (link / "database.db").is_file()


def test_existing_outputs_need_force(capsys: pytest.CaptureFixture[str], synthetic_workspace: Callable[..., Path],
                                     tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    for command in (["subsample", "--every", "2"], ["corrupt", "--fraction", "0.2", "--seed", "1"], ["remap"]):
        out = tmp_path / command[0]
        assert run_cli(capsys, command[0], workspace, *command[1:], "-o", out, "-q").code == 0
        before = sorted(p.name for p in out.iterdir())
        assert_one_line_error(run_cli(capsys, command[0], workspace, *command[1:], "-o", out))
        assert sorted(p.name for p in out.iterdir()) == before
        assert run_cli(capsys, command[0], workspace, *command[1:], "-o", out, "--force", "-q").code == 0


#: Interpolated names reviewed by hand: (file, expression) -> why it is safe.
REVIEWED = {
    ("colmap_holdout/db/prune.py", "name"): "quote_identifier(table) on the line above",
    ("colmap_holdout/db/prune.py", "filters[table]"): "fixed WHERE clauses from row_filters()",
    ("colmap_holdout/db/prune.py", "where"): "a WHERE clause built from the fixed filters in row_filters()",
    ("colmap_holdout/db/tables.py", "', '.join('?' * len(chunk))"): "only '?' placeholders",
}
SQL_WORDS = re.compile(r"\b(SELECT|INSERT|UPDATE|DELETE|PRAGMA|CREATE|DROP|ATTACH|WHERE)\b")


def sql_interpolations() -> list[str]:
    """Every f-string that reads as SQL and interpolates anything but ``quote_identifier(...)``,
    a module constant, or a reviewed expression."""
    offenders = []
    for path in sorted((REPO / "colmap_holdout").rglob("*.py")):
        relative = str(path.relative_to(REPO))
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.JoinedStr):
                continue
            literal = "".join(v.value for v in node.values if isinstance(v, ast.Constant) and isinstance(v.value, str))
            if not SQL_WORDS.search(literal):
                continue
            for value in (v for v in node.values if isinstance(v, ast.FormattedValue)):
                text = ast.unparse(value.value)
                constant = text.isidentifier() and text.isupper()  # a fixed SQL fragment defined in the code
                if not (text.startswith("quote_identifier(") or constant or (relative, text) in REVIEWED):
                    offenders.append(f"{relative}:{node.lineno}: {{{text}}} in {literal[:50]!r}")
    return offenders


def test_sql_is_parameterised() -> None:
    assert sql_interpolations() == []
