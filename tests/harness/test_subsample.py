"""``subsample`` (D1): exactly the k-th images survive, with every row of theirs and nothing else."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_db import folder_digest, foreign_database, locked_database, one_error_line, run_cli, table_rows, user_tables

from colmap_holdout.db import open_readonly
from colmap_holdout.db.schema import SQL_IMAGE_ID1, SQL_IMAGE_ID2

#: Rows that reference an image the output no longer has (each query must return 0).
ORPHAN_QUERIES = {
    "keypoints": "SELECT count(*) FROM keypoints k LEFT JOIN images i ON i.image_id = k.image_id "
                 "WHERE i.image_id IS NULL",
    "descriptors": "SELECT count(*) FROM descriptors d LEFT JOIN images i ON i.image_id = d.image_id "
                   "WHERE i.image_id IS NULL",
    "matches": f"SELECT count(*) FROM matches m LEFT JOIN images a ON a.image_id = {SQL_IMAGE_ID1} "
               f"LEFT JOIN images b ON b.image_id = {SQL_IMAGE_ID2} WHERE a.image_id IS NULL OR b.image_id IS NULL",
    "two_view_geometries": f"SELECT count(*) FROM two_view_geometries g "
                           f"LEFT JOIN images a ON a.image_id = {SQL_IMAGE_ID1} "
                           f"LEFT JOIN images b ON b.image_id = {SQL_IMAGE_ID2} "
                           f"WHERE a.image_id IS NULL OR b.image_id IS NULL",
    "pose_priors": "SELECT count(*) FROM pose_priors p LEFT JOIN images i ON i.image_id = p.corr_data_id "
                   "WHERE p.corr_sensor_type = 0 AND i.image_id IS NULL",
    "frame_data": "SELECT count(*) FROM frame_data f LEFT JOIN images i ON i.image_id = f.data_id "
                  "WHERE f.sensor_type = 0 AND i.image_id IS NULL",
    "frames without data": "SELECT count(*) FROM frames f LEFT JOIN frame_data d ON d.frame_id = f.frame_id "
                           "WHERE d.frame_id IS NULL",
    "frame_data without frame": "SELECT count(*) FROM frame_data d LEFT JOIN frames f ON f.frame_id = d.frame_id "
                                "WHERE f.frame_id IS NULL",
}


def test_every_2_keeps_even_indexed_names_and_their_rows(brighton_workspace: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(brighton_workspace)
    output = tmp_path / "every2"
    code, out, _err = run_cli(["subsample", brighton_workspace, "--every", "2", "-o", output], capsys)
    assert code == 0
    assert "images kept" in out and "9 of 18" in out
    assert folder_digest(brighton_workspace) == before  # the input is byte-identical, no side files

    source, target = brighton_workspace / "database.db", output / "database.db"
    names = sorted(r[1] for r in table_rows(source, "images"))
    kept = sorted(r[1] for r in table_rows(target, "images"))
    assert kept == names[0::2]

    connection = open_readonly(target)
    for what, query in ORPHAN_QUERIES.items():
        assert connection.execute(query).fetchone()[0] == 0, what
    n_pairs = connection.execute("SELECT count(*) FROM two_view_geometries").fetchone()[0]
    connection.close()
    assert n_pairs == 9 * 8 // 2  # every pair of kept images survives

    # Kept rows are the input's rows, unchanged; cameras and rigs are copied whole.
    for table in user_tables(source):
        rows_in, rows_out = table_rows(source, table), table_rows(target, table)
        assert set(rows_out) <= set(rows_in), table
    assert table_rows(target, "cameras") == table_rows(source, "cameras")
    assert table_rows(target, "sqlite_sequence") == table_rows(source, "sqlite_sequence")

    record = json.loads((output / "holdout_subsample.json").read_text())
    assert record["command"] == "subsample" and record["status"] == "ok"
    assert record["summary"]["kept"] == kept and record["summary"]["n_images_kept"] == 9
    assert record["summary"]["rows_by_table"]["keypoints"] == {"input": 18, "output": 9}
    assert [row["index"] for row in record["images"]] == list(range(0, 18, 2))


def test_offset_and_force(brighton_workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    output = tmp_path / "every3"
    assert run_cli(["subsample", brighton_workspace, "--every", "3", "--offset", "1", "-o", output, "-q"],
                   capsys)[0] == 0
    names = sorted(r[1] for r in table_rows(brighton_workspace / "database.db", "images"))
    assert sorted(r[1] for r in table_rows(output / "database.db", "images")) == names[1::3]

    code, _out, err = run_cli(["subsample", brighton_workspace, "--every", "2", "-o", output], capsys)
    assert code == 2 and "output exists" in one_error_line(err)
    assert len(table_rows(output / "database.db", "images")) == 6  # untouched
    assert run_cli(["subsample", brighton_workspace, "--every", "2", "-o", output, "--force", "-q"], capsys)[0] == 0
    assert len(table_rows(output / "database.db", "images")) == 9
    assert sorted(p.name for p in tmp_path.iterdir()) == ["every3"]  # no staging folder left behind


@pytest.mark.parametrize("args, message", [
    (["--every", "0"], "--every must be at least 1"),
    (["--every", "2", "--offset", "2"], "--offset must be in"),
])
def test_bad_arguments_exit_2(brighton_workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                              args: list[str], message: str) -> None:
    code, _out, err = run_cli(["subsample", brighton_workspace, *args, "-o", tmp_path / "out"], capsys)
    assert code == 2 and message in one_error_line(err)
    assert not (tmp_path / "out").exists()


def test_bad_databases_exit_2(locked_database: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = folder_digest(locked_database)
    code, _out, err = run_cli(["subsample", locked_database, "--every", "2", "-o", tmp_path / "a"], capsys)
    assert code == 2 and "locked" in one_error_line(err)
    foreign = foreign_database(tmp_path / "photos.db")
    code, _out, err = run_cli(["subsample", "--database_path", foreign, "--every", "2", "-o", tmp_path / "b"], capsys)
    assert code == 2 and "not a COLMAP database" in one_error_line(err)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    assert {k: v for k, v in folder_digest(locked_database).items() if k == "database.db"} == \
        {k: v for k, v in before.items() if k == "database.db"}

__all__ = ["locked_database"]  # a fixture shared from test_db
