"""``stats`` on variant tables: pairwise ranking accuracy by hand, failure separation, saturation."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import run_cli

from colmap_holdout.experiments.stats.ranking import variant_stats
from colmap_holdout.experiments.true_quality import failure_reason

HEADER = ("capture,variant,status,confidence,median_rot_err_deg,n_registered,n_database_images,registration_rate,"
          "true_mAA")
ROWS = [
    # capture A: true_mAA 0.9 > 0.6 > 0.3 > 0.0 (d has no model)
    "A,a,ok,1.0,0.010,20,20,1.0,0.9",
    "A,b,ok,1.0,0.030,15,20,0.75,0.6",
    "A,c,ok,0.9,0.020,4,20,0.2,0.3",
    "A,d,no_model,,,0,20,0.0,0.0",
    # capture B: x and y tie on the truth (that pair is not counted)
    "B,x,ok,1.0,0.5,10,10,1.0,0.5",
    "B,y,ok,0.8,0.1,10,10,1.0,0.5",
    "B,z,ok,1.0,0.2,9,10,0.9,0.8",
]


def table(tmp_path: Path) -> Path:
    path = tmp_path / "variants.csv"
    path.write_text("\n".join([HEADER, *ROWS]) + "\n", encoding="utf-8")
    return path


def test_pairwise_ranking_accuracy_is_a_hand_count_with_ties_as_half(tmp_path: Path) -> None:
    result = variant_stats([table(tmp_path)])
    by_signal = {r["signal"]: r for r in result.rows}
    # confidence (higher is better). A, rows a b c (d has no confidence): pairs ab (tie: 1/2), ac (right),
    # bc (right) -> 2.5 of 3. B: xz and yz count (xy ties on the truth): xz tie 1/2, yz right -> 1.5 of 2.
    confidence = by_signal["confidence"]
    assert [(e["accuracy"], e["n_pairs"]) for e in confidence["captures"]] == [(2.5 / 3, 3), (0.75, 2)]
    assert confidence["ranking_accuracy"] == pytest.approx(4.0 / 5) and confidence["ranking_pairs"] == 5
    assert (confidence["n_captures_right_sign"], confidence["n_captures_ranked"]) == (2, 2)
    # median e^R (lower is better). A: ab right, ac right, bc wrong -> 2/3. B: xz right, yz wrong -> 1/2.
    rotation = by_signal["median_rot_err_deg"]
    assert rotation["ranking_accuracy"] == pytest.approx(3.0 / 5) and rotation["orientation"] == "lower is better"
    # n_registered (higher is better) over all four rows of A: 6 pairs all right; B: xz wrong, yz wrong -> 6/8.
    registered = by_signal["n_registered"]
    assert (registered["ranking_accuracy"], registered["ranking_pairs"]) == (0.75, 8)
    assert result.summary["truth"] == {"A": "true_mAA", "B": "true_mAA"}


def test_failure_separation_saturation_and_the_cautionary_extreme(tmp_path: Path) -> None:
    summary = variant_stats([table(tmp_path)]).summary
    separation = summary["failure_separation"]
    assert separation["n_failures"] == 1 and separation["failures"][0]["variant"] == "d"
    assert separation["failures"][0]["value"] == 0.0 and separation["perfect"] is True
    saturation = summary["saturation"]
    assert (saturation["n_confidence_1"], saturation["n_evaluable"]) == (4, 6)
    extreme = saturation["cautionary_extreme"]
    assert (extreme["capture"], extreme["variant"], extreme["registration_rate"]) == ("A", "b", 0.75)
    assert (extreme["n_registered"], extreme["n_database_images"], extreme["truth_value"]) == (15, 20, 0.6)


def test_error_m_is_the_truth_when_nothing_else_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "gnss.csv"
    path.write_text("capture,variant,status,confidence,n_registered,error_m\n"
                    "G,a,ok,1.0,18,2.0\nG,b,ok,1.0,12,4.0\nG,c,ok,0.9,16,3.0\n", encoding="utf-8")
    run = run_cli(capsys, "stats", path, "--json", "-")
    assert run.code == 0, run.stderr
    document = run.json()
    assert document["summary"]["truth"] == {"G": "error_m"}
    by_signal = {r["signal"]: r for r in document["signals"]}
    # lower error is better: a > c > b. n_registered 18 > 16 > 12 orders all three pairs right.
    assert by_signal["n_registered"]["ranking_accuracy"] == 1.0
    # confidence: ab tie (1/2), ac right, cb wrong -> 1.5 / 3
    assert by_signal["confidence"]["ranking_accuracy"] == pytest.approx(0.5)
    assert any("blind to completeness" in note for note in document["notes"])


def test_plot_draws_signal_rank_against_true_rank(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    figures = tmp_path / "figures"
    run = run_cli(capsys, "plot", table(tmp_path), "-o", figures)
    assert run.code == 0, run.stderr
    # confidence and median e^R on the 6 rows that have them, n_registered on all 7; the table has no other signal
    assert "variant_ranks.png (19 points, 30 row(s) not shown)" in run.stdout.replace("\n", "")
    assert (figures / "variant_ranks.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_model_with_no_measured_truth_counts_zero_in_old_and_new_tables(tmp_path: Path) -> None:
    header = "capture,variant,status,confidence,n_registered,true_mAA,error_m,truth_reason"
    marked = f"no alignment: no true quality; {failure_reason('true_mAA')}"
    old = tmp_path / "old.csv"  # a table written before the rule: the cell is empty
    old.write_text("\n".join([header, "A,a,ok,1.0,11,1.0,0.002,", "A,b,ok,1.0,11,1.0,0.003,",
                              "A,c,no_error,1.0,3,,,no alignment: no true quality", "A,d,no_model,,0,0.0,,"]) + "\n")
    new = tmp_path / "new.csv"  # the sweep filled it and said so
    new.write_text(old.read_text().replace(",3,,,no alignment: no true quality", f',3,0.0,,"{marked}"')
                   .replace("\nA,", "\nB,"))
    result = variant_stats([old, new])
    assert result.summary["counted_failures"] == {"A": {"n_rows": 1, "variants": ["c"]},
                                                  "B": {"n_rows": 1, "variants": ["c"]}}
    by_signal = {r["signal"]: r for r in result.rows}
    # By hand, per capture: a and b tie on the truth (1.0), c and d are 0.0: pairs ac, ad, bc, bd.
    # n_registered (11, 11, 3, 0): ac, bc, ad, bd right; cd ties on the truth -> 4 of 4.
    # confidence (1, 1, 1, missing): ac and bc tie -> 1 of 2.
    registered = by_signal["n_registered"]
    assert [(e["accuracy"], e["n_pairs"]) for e in registered["captures"]] == [(1.0, 4), (1.0, 4)]
    confidence = by_signal["confidence"]
    assert [(e["accuracy"], e["n_pairs"]) for e in confidence["captures"]] == [(0.5, 2), (0.5, 2)]
    # error_m is never filled: a missing error stays out (0.0 would rank the failure best)
    chosen = variant_stats([old], truth="error_m")
    assert chosen.summary["counted_failures"] == {"A": {"n_rows": 0, "variants": []}}
    assert {r["signal"]: r["ranking_pairs"] for r in chosen.rows}["n_registered"] == 1


def test_a_table_with_no_truth_at_all_is_left_out_with_its_note(tmp_path: Path) -> None:
    path = tmp_path / "none.csv"
    path.write_text("capture,variant,status,confidence,n_registered,true_mAA,gnss_mAA,error_m,truth_reason\n"
                    "C,a,no_error,1.0,11,,,,no alignment: no true quality\n"
                    "C,b,no_error,1.0,3,,,,no alignment: no true quality\n")
    result = variant_stats([path])
    assert result.summary["truth"] == {"C": None}
    assert result.summary["counted_failures"] == {"C": {"n_rows": 0, "variants": []}}
    assert result.notes[0].startswith("C: no true quality") and result.notes[0].endswith("left out")
    assert all(r["ranking_pairs"] == 0 for r in result.rows)
