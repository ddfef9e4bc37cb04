"""A variant whose model cannot be aligned to the truth counts as a failure (0.0), in the sweep and in ``stats``.

Real data: the first 8 temple_ring views at 320 px against the Middlebury ground truth.
``rich`` (512 SIFT features, exhaustive) and ``lean`` (the same features, sequential with
overlap 2) register all 8 (true mAA 0.804 and 0.857, measured with seeds 0, 7 and 42).
``starved`` (96 features, sequential with overlap 1) registers 2 of the 8 views with
seed 7 (and 42; 3 with seed 0, which a three-point similarity can now align since issue 19):
too few for any similarity to the reference.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Any

import pytest
from conftest import DATA, require_data
from helpers import run_cli
from test_variants import small_image_folder

from colmap_holdout.experiments.sweep import SweepParameters
from colmap_holdout.experiments.true_quality import COUNTED_FAILURE
from colmap_holdout.experiments.variant_sweep import (
    VariantSettings,
    execute_variants,
    plan_variants,
    resolve_variant_input,
)
from colmap_holdout.experiments.variants import Variant

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("unmeasured_truth")

GROUND_TRUTH = DATA / "temple_ring" / "ground_truth" / "colmap_text"
VARIANTS = (Variant(name="rich", max_num_features=512),
            Variant(name="lean", max_num_features=512, pairing="sequential", overlap=2),
            Variant(name="starved", max_num_features=96, pairing="sequential", overlap=1))


def sweep(capture: Path, output: Path, reference: Path | None, reevaluate: bool = False) -> list[dict[str, Any]]:
    """The rows of the three-variant sweep of ``capture`` (built, or re-evaluated from the kept models)."""
    params = SweepParameters(mode="variants", levels=(), seed=7, reference=reference, capture="temple8")
    settings = VariantSettings(VARIANTS, max_image_size=320)
    plan = plan_variants(resolve_variant_input(capture, None, None), params, settings, output,
                         reevaluate=reevaluate)
    return execute_variants(plan).rows


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, list[dict[str, Any]]]:
    """The capture, its sweep folder and rows (mapped once for the module)."""
    require_data("temple_ring")
    root = tmp_path_factory.mktemp("unmeasured")
    capture = small_image_folder(root, 8)
    output = root / "sweep"
    return capture, output, sweep(capture, output, GROUND_TRUTH)


def by_variant(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {row["variant"]: row for row in rows}


def test_a_model_too_small_to_align_has_true_mAA_zero(built: tuple[Path, Path, list[dict[str, Any]]]) -> None:
    _, output, rows = built
    rows_by = by_variant(rows)
    starved = rows_by["starved"]
    # the mapper made a model, smaller than the others', and align could not fit it to the reference
    assert starved["status"] in ("no_error", "no_evaluable_views") and starved["error_m"] is None
    assert 1 <= starved["n_registered"] <= 2  # a similarity needs 3
    assert "align: --reference" in starved["reason"]
    # it counts as a failure: 0.0, and truth_reason keeps saying why
    assert starved["true_mAA"] == 0.0
    assert starved["truth_reason"].startswith("no alignment: no true quality")
    assert f"true_mAA: {COUNTED_FAILURE}" in starved["truth_reason"]
    # temple has no GNSS: gnss_mAA is not invented
    assert starved["gnss_mAA"] is None
    for name in ("rich", "lean"):
        assert rows_by[name]["status"] == "ok" and 0 < rows_by[name]["true_mAA"] <= 1
        assert COUNTED_FAILURE not in (rows_by[name]["truth_reason"] or "")
    # the table stats reads carries the 0.0 too
    with (output / "sweep.csv").open(encoding="utf-8") as handle:
        table = {row["variant"]: row for row in csv.DictReader(handle)}
    assert float(table["starved"]["true_mAA"]) == 0.0


def test_stats_counts_the_failed_variants_pairs(built: tuple[Path, Path, list[dict[str, Any]]],
                                                capsys: pytest.CaptureFixture[str]) -> None:
    _, output, rows = built
    rows_by = by_variant(rows)
    assert rows_by["rich"]["true_mAA"] != rows_by["lean"]["true_mAA"]
    assert rows_by["rich"]["n_registered"] == rows_by["lean"]["n_registered"] == 8
    run = run_cli(capsys, "stats", output / "sweep.csv", "--json", "-")
    assert run.code == 0, run.stderr
    document = run.json()
    assert document["summary"]["counted_failures"] == {"temple8": {"n_rows": 1, "variants": ["starved"]}}
    registered = next(r for r in document["signals"] if r["signal"] == "n_registered")
    # By hand: three pairs differ in true_mAA (rich/lean, rich/starved, lean/starved).
    # n_registered ties rich and lean (8 = 8): 1/2; it ranks starved (2 or 3 of 8) below both: 1 + 1.
    assert registered["ranking_pairs"] == 3
    assert registered["ranking_accuracy"] == pytest.approx((0.5 + 1 + 1) / 3)
    run = run_cli(capsys, "stats", output / "sweep.csv", "--output", output / "stats.json")
    assert run.code == 0, run.stderr
    printed = " ".join(run.stdout.split())  # rich wraps lines at the console's width
    assert "counted as failures (a model with no measured true quality, truth 0.0): temple8 1 (starved)" in printed


def test_reevaluate_applies_the_same_rule(built: tuple[Path, Path, list[dict[str, Any]]],
                                          tmp_path: Path) -> None:
    capture, output, rows = built
    copy = tmp_path / "sweep"
    shutil.copytree(output, copy, symlinks=True)
    again = by_variant(sweep(capture, copy, GROUND_TRUTH, reevaluate=True))
    assert again["starved"]["true_mAA"] == 0.0 and COUNTED_FAILURE in again["starved"]["truth_reason"]
    for row in rows:
        assert again[row["variant"]]["map_s"] == row["map_s"]  # kept models: nothing was mapped again
        assert again[row["variant"]]["true_mAA"] == pytest.approx(row["true_mAA"], abs=1e-9)


def test_a_capture_with_no_truth_source_stays_empty_and_left_out(
        built: tuple[Path, Path, list[dict[str, Any]]], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capture, output, _ = built
    copy = tmp_path / "sweep"
    shutil.copytree(output, copy, symlinks=True)
    rows = sweep(capture, copy, None, reevaluate=True)  # no --reference, and temple has no GNSS
    for row in rows:
        assert row["true_mAA"] is None and row["gnss_mAA"] is None, row
        assert row["truth_reason"] == "no alignment: no true quality"
    run = run_cli(capsys, "stats", copy / "sweep.csv", "--json", "-")
    assert run.code == 0, run.stderr
    document = run.json()
    assert document["summary"]["truth"] == {"temple8": None}
    assert document["summary"]["counted_failures"] == {"temple8": {"n_rows": 0, "variants": []}}
    assert any("temple8: no true quality" in note and "left out" in note for note in document["notes"])
    assert all(r["ranking_pairs"] == 0 and r["ranking_accuracy"] is None for r in document["signals"])
