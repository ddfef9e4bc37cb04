"""The docs site builds with ``mkdocs build --strict``, a broken link or anchor fails it, and the README stays short.

The build runs on a copy of ``docs/`` and ``mkdocs.yml`` in tmp_path, so nothing is written
into the repository.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def site_copy(root: Path) -> Path:
    """``mkdocs.yml`` and ``docs/`` copied into ``root`` (skips when MkDocs or its theme is not installed)."""
    pytest.importorskip("mkdocs", reason="mkdocs is not installed (the 'docs' or 'test' extra)")
    pytest.importorskip("material", reason="mkdocs-material is not installed (the 'docs' or 'test' extra)")
    root.mkdir()
    shutil.copy2(REPO / "mkdocs.yml", root / "mkdocs.yml")
    shutil.copytree(REPO / "docs", root / "docs")
    return root


def build(root: Path) -> subprocess.CompletedProcess[str]:
    """``mkdocs build --strict`` of the site in ``root``, into ``root/site``."""
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(root / "site")],
                          cwd=root, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})


def test_the_docs_build_strictly_and_a_planted_broken_link_or_anchor_fails(tmp_path: Path) -> None:
    clean = site_copy(tmp_path / "clean")
    run = build(clean)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (clean / "site" / "index.html").is_file()
    assert (clean / "site" / "walkthroughs" / "colmap-delivery" / "index.html").is_file()

    broken = site_copy(tmp_path / "broken")
    walkthrough = broken / "docs" / "walkthroughs" / "opendronemap.md"
    walkthrough.write_text(walkthrough.read_text() + "\nSee [the missing page](no-such-page.md).\n")
    home = broken / "docs" / "index.md"
    home.write_text(home.read_text() + "\nSee [a heading](check.md#no-such-heading).\n")
    run = build(broken)
    output = run.stdout + run.stderr
    assert run.returncode == 1, output
    assert "'walkthroughs/no-such-page.md' is not found" in output
    assert "does not contain an anchor '#no-such-heading'" in output
    assert "Aborted with 2 warnings in strict mode" in output


def test_the_readme_is_short_and_starts_with_the_two_commands() -> None:
    readme = (REPO / "README.md").read_text()
    assert len(readme.splitlines()) <= 120
    first_block = readme.split("```bash\n", 1)[1].split("```", 1)[0].splitlines()
    assert first_block == [
        "python3 -m venv .venv && .venv/bin/pip install -q . && .venv/bin/colmap-holdout score --sample",
        "bash scripts/run_tests.sh"]
