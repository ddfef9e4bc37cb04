"""``corrupt`` (D2): exactly round(f * P) verified pairs shuffled, seeded, everything else identical."""

from __future__ import annotations

import json
import sqlite3
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from test_db import (
    copied_database,
    folder_digest,
    foreign_database,
    locked_database,
    one_error_line,
    run_cli,
    table_rows,
    user_tables,
    verified_pair_count,
)

from colmap_holdout.db import tables
from colmap_holdout.db.blobs import decode_matches
from colmap_holdout.harness import degrade


def corrupt(source: Path, output: Path, fraction: float, seed: int, capsys: pytest.CaptureFixture[str]) -> dict:
    code, _out, err = run_cli(["corrupt", source, "--fraction", fraction, "--seed", seed, "-o", output, "-q"], capsys)
    assert code == 0, err
    return json.loads((output / "holdout_corrupt.json").read_text())


def geometries(database: Path) -> dict[int, tuple[object, ...]]:
    return {int(row[0]): row for row in table_rows(database, "two_view_geometries")}


def test_fraction_0_equals_input_table_by_table(brighton_workspace: Path, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(brighton_workspace)
    record = corrupt(brighton_workspace, tmp_path / "f0", 0.0, 0, capsys)
    assert record["summary"]["n_chosen"] == 0 and record["summary"]["chosen_pair_ids"] == []
    source, target = brighton_workspace / "database.db", tmp_path / "f0" / "database.db"
    assert user_tables(target) == user_tables(source)
    for table in user_tables(source):
        assert table_rows(target, table) == table_rows(source, table), table
    assert folder_digest(brighton_workspace) == before


def test_fraction_half_shuffles_exactly_the_chosen_pairs(brighton_workspace: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(brighton_workspace)
    source = brighton_workspace / "database.db"
    first = corrupt(brighton_workspace, tmp_path / "a", 0.5, 7, capsys)
    again = corrupt(brighton_workspace, tmp_path / "b", 0.5, 7, capsys)
    other = corrupt(brighton_workspace, tmp_path / "c", 0.5, 8, capsys)
    assert folder_digest(brighton_workspace) == before

    s = first["summary"]
    n_verified = verified_pair_count(source)  # the fixture's own (90 here), not a stored value
    assert s["n_verified_pairs"] == n_verified > 80 and s["n_chosen"] == round(0.5 * n_verified)
    chosen = s["chosen_pair_ids"]
    assert len(set(chosen)) == s["n_chosen"] and chosen == again["summary"]["chosen_pair_ids"]
    assert chosen != other["summary"]["chosen_pair_ids"]

    original, shuffled = geometries(source), geometries(tmp_path / "a" / "database.db")
    assert original.keys() == shuffled.keys()
    changed = sorted(pair for pair in original if original[pair] != shuffled[pair])
    assert changed == chosen  # exactly the chosen pairs differ; every other pair is byte-identical
    for pair in chosen:
        old, new = original[pair], shuffled[pair]
        assert old[1] > 0 and new[1:3] == old[1:3] and new[4:] == old[4:]  # count, config, F/E/H unchanged
        a, b = decode_matches(old[1], old[2], old[3]), decode_matches(new[1], new[2], new[3])
        np.testing.assert_array_equal(a[:, 0], b[:, 0])
        np.testing.assert_array_equal(np.sort(a[:, 1]), np.sort(b[:, 1]))  # a permutation ...
        assert np.count_nonzero(a[:, 1] != b[:, 1]) > 0  # ... that moves something
    assert table_rows(tmp_path / "b" / "database.db", "two_view_geometries") == list(shuffled.values())
    for table in set(user_tables(source)) - {"two_view_geometries"}:
        assert table_rows(tmp_path / "a" / "database.db", table) == table_rows(source, table), table
    assert [row["pair_id"] for row in first["pairs"]] == chosen
    assert s["n_inliers_moved"] == sum(row["n_moved"] for row in first["pairs"]) > 0


@pytest.mark.parametrize("fraction", ["1.5", "-0.1"])
def test_fraction_out_of_range_exit_2(brighton_workspace: Path, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str], fraction: str) -> None:
    code, _out, err = run_cli(["corrupt", brighton_workspace, "--fraction", fraction, "-o", tmp_path / "x"], capsys)
    assert code == 2 and "--fraction must be between 0 and 1" in one_error_line(err)
    assert not (tmp_path / "x").exists()


def test_bad_databases_exit_2(brighton_workspace: Path, locked_database: Path, tmp_path: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:
    empty = copied_database(brighton_workspace, tmp_path / "unmatched")
    connection = sqlite3.connect(empty / "database.db")
    connection.execute("DELETE FROM two_view_geometries")
    connection.commit()
    connection.close()
    cases = [
        ([empty], "no verified two-view geometries"),
        ([locked_database], "locked"),
        (["--database_path", foreign_database(tmp_path / "photos.db")], "not a COLMAP database"),
        ([tmp_path / "missing"], "not found"),
    ]
    for source, message in cases:
        code, _out, err = run_cli(["corrupt", *source, "--fraction", "0.5", "-o", tmp_path / "out"], capsys)
        assert code == 2 and message in one_error_line(err), err
    assert not (tmp_path / "out").exists()
    existing = tmp_path / "exists"
    existing.mkdir()
    code, _out, err = run_cli(["corrupt", brighton_workspace, "--fraction", "0.5", "-o", existing], capsys)
    assert code == 2 and "output exists" in one_error_line(err)

__all__ = ["locked_database"]  # a fixture shared from test_db


def test_fraction_1_on_a_synthetic_scene_corrupts_every_pair(synthetic_workspace: Callable[..., Path],
                                                            tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace(num_images=12, num_points=300)
    record = corrupt(workspace, tmp_path / "all", 1.0, 3, capsys)
    original, shuffled = geometries(workspace / "database.db"), geometries(tmp_path / "all" / "database.db")
    assert record["summary"]["n_chosen"] == record["summary"]["n_verified_pairs"] == len(original) == 66
    assert all(original[pair] != shuffled[pair] for pair in original)


def test_shuffle_consumes_the_generator_like_permutation() -> None:
    """Records made before the in-place shuffle stay reproducible: the same seed moves the same keypoints."""
    inliers = np.random.default_rng(0).integers(0, 5000, (180, 2)).astype(np.uint32)
    flat = inliers.reshape(-1).copy()
    ours, reference = np.random.default_rng([5, 1]), np.random.default_rng([5, 1])
    moved = degrade.permute_second_column(flat, ours)
    expected = reference.permutation(inliers[:, 1])
    np.testing.assert_array_equal(flat[1::2], expected)
    np.testing.assert_array_equal(flat[0::2], inliers[:, 0])
    assert moved == np.count_nonzero(expected != inliers[:, 1]) > 170
    assert ours.random() == reference.random()  # both generators are in the same state afterwards


def test_a_shuffle_that_is_the_identity_is_rolled() -> None:
    flat = np.array([0, 7, 1, 8], dtype=np.uint32)
    for seed in range(64):  # a 2-element shuffle is the identity for about half of the seeds
        trial = flat.copy()
        assert degrade.permute_second_column(trial, np.random.default_rng(seed)) == 2
        assert trial.tolist() == [0, 8, 1, 7]
    same = np.array([0, 4, 1, 4], dtype=np.uint32)
    assert degrade.permute_second_column(same, np.random.default_rng(0)) == 0  # nothing can move


def test_in_place_and_update_rewrites_agree(brighton_workspace: Path, tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Blob I/O (Python 3.11+) and the SELECT/UPDATE fallback write the same database."""
    expected = tables.rewrite_in_place if sys.version_info >= (3, 11) else tables.rewrite_by_update
    assert degrade.rewrite_inliers is expected
    fast = corrupt(brighton_workspace, tmp_path / "fast", 0.8, 5, capsys)
    monkeypatch.setattr(degrade, "rewrite_inliers", tables.rewrite_by_update)
    portable = corrupt(brighton_workspace, tmp_path / "portable", 0.8, 5, capsys)
    n_verified = verified_pair_count(brighton_workspace / "database.db")
    assert fast["pairs"] == portable["pairs"] and len(fast["pairs"]) == round(0.8 * n_verified) > 0
    for table in user_tables(brighton_workspace / "database.db"):
        assert table_rows(tmp_path / "fast" / "database.db", table) == \
            table_rows(tmp_path / "portable" / "database.db", table), table
