"""Every command's output on the bundled sample is byte-identical to the kept one.

The kept outputs were written by ``tests/golden/make_golden.py`` (paths and run times
normalised). A refactoring must leave them alone; a change of behaviour regenerates them
in the same commit, so the diff shows exactly what changed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
from make_golden import OUTPUTS, RUNS, run_all  # noqa: E402


@pytest.fixture(scope="module")
def fresh_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return run_all([sys.executable, "-m", "colmap_holdout"], tmp_path_factory.mktemp("golden"))


@pytest.mark.parametrize("name", [name for name, _ in RUNS])
def test_output_is_byte_identical_to_the_kept_one(name: str, fresh_outputs: dict[str, str]) -> None:
    kept = (OUTPUTS / name).read_text()
    assert fresh_outputs[name] == kept, f"{name} changed: regenerate with tests/golden/make_golden.py if intended"
