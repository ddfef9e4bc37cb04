"""Every command's output on the bundled sample equals the kept one, as data.

The kept outputs were written by ``tests/golden/make_golden.py`` (paths and run times
normalised). A refactoring must leave them alone; a change of behaviour regenerates them
in the same commit, so the diff shows exactly what changed.

Outputs are compared as data through the one tolerant helper (``tests/tolerance.py``): the
same keys in the same order, the same strings, ints, booleans and nulls, and floats equal
within its stated tolerance, because floats that pass through an optimiser (mapping, bundle
adjustment, PnP refinement, LAPACK) differ in the last bits across CPUs. The outputs that
involve no floating-point solver at all are also compared byte for byte.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
from make_golden import OUTPUTS, RUNS, run_all  # noqa: E402
from tolerance import assert_same_data, parse_output  # noqa: E402

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("golden_outputs")

#: Database copies with their ids, counts and hashes: no solver touches them, so every byte holds across CPUs.
BYTE_EXACT = ("subsample.json", "corrupt.json")


@pytest.fixture(scope="module")
def fresh_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return run_all([sys.executable, "-m", "colmap_holdout"], tmp_path_factory.mktemp("golden"))


@pytest.mark.parametrize("name", [name for name, _ in RUNS])
def test_output_equals_the_kept_one_as_data(name: str, fresh_outputs: dict[str, str]) -> None:
    kept = (OUTPUTS / name).read_text()
    assert_same_data(parse_output(name, fresh_outputs[name]), parse_output(name, kept),
                     f"{name} (regenerate with tests/golden/make_golden.py if intended)")


@pytest.mark.parametrize("name", BYTE_EXACT)
def test_solver_free_output_is_byte_identical(name: str, fresh_outputs: dict[str, str]) -> None:
    kept = (OUTPUTS / name).read_text()
    assert fresh_outputs[name] == kept, f"{name} changed: regenerate with tests/golden/make_golden.py if intended"
