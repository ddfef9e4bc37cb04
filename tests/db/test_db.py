"""colmap_holdout.db: schema, blobs, read-only access, locks, copies (real databases, real SQLite)."""

from __future__ import annotations

import hashlib
import shutil
import sqlite3
import subprocess
import sys
import types
from collections.abc import Iterator, Sequence
from pathlib import Path

import helpers
import numpy as np
import pycolmap
import pytest

from colmap_holdout.db import (
    copy_database,
    inspect_schema,
    iter_two_view_geometries,
    open_readonly,
    prune_copy,
    read_inliers,
    staged_folder,
    verified_pair_ids,
)
from colmap_holdout.db.blobs import decode_matches, encode_matches
from colmap_holdout.db.copy import copy_database_reading
from colmap_holdout.db.schema import MAX_IMAGE_ID, SQL_IMAGE_ID1, SQL_IMAGE_ID2, image_pair, pair_id
from colmap_holdout.db.tables import (
    image_ids_by_name,
    read_descriptors,
    read_keypoints,
    read_matches,
    verified_inlier_counts,
)
from colmap_holdout.errors import BadInputError

LOCK_HOLDER = (
    "import sqlite3, sys, time\n"
    "c = sqlite3.connect(sys.argv[1], isolation_level=None)\n"
    "c.execute('BEGIN EXCLUSIVE')\n"
    "print('locked', flush=True)\n"
    "time.sleep(120)\n"
)


# --- helpers shared by the degradation and remap tests (imported from this module) ----

def run_cli(args: Sequence[object], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run ``colmap-holdout ARGS`` in-process (tests/helpers.py): exit code, stdout, stderr."""
    run = helpers.run_cli(capsys, *(str(a) for a in args))
    return run.code, run.stdout, run.stderr


def folder_digest(folder: Path) -> dict[str, str]:
    """sha256 of every file under a folder (side files like -wal/-shm show up as new keys)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def table_rows(database: Path, table: str) -> list[tuple[object, ...]]:
    """Every row of a table, in rowid order, read without writing anything."""
    connection = open_readonly(database)
    try:
        return connection.execute(f'SELECT * FROM "{table}" ORDER BY rowid').fetchall()
    finally:
        connection.close()


def verified_pair_count(database: Path) -> int:
    """The two-view geometries with inliers, counted by SQL.

    Geometric verification (RANSAC on Eigen) runs when the fixture is built, so this count is
    the fixture's own, not a stored value: a pair near the inlier minimum may go either way on
    another CPU.
    """
    connection = open_readonly(database)
    try:
        return int(connection.execute("SELECT count(*) FROM two_view_geometries WHERE rows > 0").fetchone()[0])
    finally:
        connection.close()


def user_tables(database: Path) -> list[str]:
    """The table names of a database (SQLite's own included, e.g. sqlite_sequence)."""
    connection = open_readonly(database)
    try:
        return sorted(str(r[0]) for r in connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'"))
    finally:
        connection.close()


def one_error_line(err: str) -> str:
    """The single stderr line of a failed command (asserts there is exactly one)."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def locked_database(tmp_path: Path, brighton_workspace: Path) -> Iterator[Path]:
    """A copy of brighton's workspace whose database another process holds an exclusive lock on."""
    workspace = copied_database(brighton_workspace, tmp_path / "locked")
    holder = subprocess.Popen([sys.executable, "-c", LOCK_HOLDER, str(workspace / "database.db")],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        yield workspace
    finally:
        holder.kill()
        holder.wait()


def copied_database(workspace: Path, destination: Path) -> Path:
    """A new folder holding a writable copy of a workspace's database only."""
    destination.mkdir()
    shutil.copy(workspace / "database.db", destination / "database.db")
    return destination


def foreign_database(path: Path) -> Path:
    """An SQLite file that is not a COLMAP database."""
    connection = sqlite3.connect(path)
    connection.execute("CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT)")
    connection.execute("INSERT INTO photos VALUES (1, 'a.jpg')")
    connection.commit()
    connection.close()
    return path


# --- tests ------------------------------------------------------------------------------

def test_pair_ids_agree_with_pycolmap_and_sql(brighton_workspace: Path) -> None:
    assert pair_id(1, 2) == pair_id(2, 1) == MAX_IMAGE_ID + 2 == pycolmap.image_pair_to_pair_id(1, 2)
    assert image_pair(pair_id(7, 3)) == (3, 7)
    connection = open_readonly(brighton_workspace / "database.db")
    rows = connection.execute(f"SELECT pair_id, {SQL_IMAGE_ID1}, {SQL_IMAGE_ID2} FROM two_view_geometries").fetchall()
    connection.close()
    assert len(rows) == 18 * 17 // 2  # exhaustive matching writes one row per pair, verified or not
    for pair, first, second in rows:
        assert tuple(pycolmap.pair_id_to_image_pair(pair)) == (first, second)


def test_schema_detects_pycolmap4_layout(brighton_workspace: Path) -> None:
    path = brighton_workspace / "database.db"
    connection = open_readonly(path)
    info = inspect_schema(connection, path)
    connection.close()
    assert info.major_version == 4
    assert info.has_frames
    assert info.pose_prior_image_column == "corr_data_id"


def test_blobs_decode_like_pycolmap(brighton_workspace: Path, tmp_path: Path) -> None:
    """Our decoding of keypoints, descriptors, matches and inliers equals pycolmap's Database (on a copy)."""
    before = folder_digest(brighton_workspace)
    copy = tmp_path / "copy.db"
    copy_database(brighton_workspace / "database.db", copy)
    connection = open_readonly(brighton_workspace / "database.db")
    database = pycolmap.Database.open(str(copy))
    try:
        ids = image_ids_by_name(connection)
        first, second = ids["DJI_0018.JPG"], ids["DJI_0019.JPG"]
        keypoints = read_keypoints(connection, first)
        (n_keypoints,) = connection.execute("SELECT rows FROM keypoints WHERE image_id = ?", (first,)).fetchone()
        assert keypoints.dtype == np.float32 and keypoints.shape == (n_keypoints, 6) and n_keypoints > 1000
        np.testing.assert_array_equal(keypoints, database.read_keypoints(first))
        descriptors = read_descriptors(connection, first)
        assert descriptors.dtype == np.uint8 and descriptors.shape == (n_keypoints, 128)
        np.testing.assert_array_equal(descriptors, np.asarray(database.read_descriptors(first).data))
        # Rows are stored for the ordered pair (smaller id first); pycolmap swaps columns otherwise.
        first, second = sorted((first, second))
        np.testing.assert_array_equal(read_matches(connection, pair_id(first, second)),
                                      database.read_matches(first, second))
        np.testing.assert_array_equal(read_inliers(connection, pair_id(first, second)),
                                      database.read_two_view_geometry(first, second).inlier_matches)
    finally:
        database.close()
        connection.close()
    assert folder_digest(brighton_workspace) == before


def test_inlier_rows_stream(brighton_workspace: Path) -> None:
    connection = open_readonly(brighton_workspace / "database.db")
    rows = iter_two_view_geometries(connection)
    assert isinstance(rows, types.GeneratorType)  # one row decoded at a time
    decoded = list(rows)
    assert [r.pair_id for r in decoded] == verified_pair_ids(connection)
    n_pairs, n_inliers = connection.execute(
        "SELECT count(*), sum(rows) FROM two_view_geometries WHERE rows > 0").fetchone()
    assert len(decoded) == n_pairs > 80 and sum(len(r.inliers) for r in decoded) == n_inliers > 10000
    first = decoded[0]
    assert first.inliers.dtype == np.uint32 and first.inliers.shape[1] == 2
    assert decode_matches(len(first.inliers), 2, encode_matches(first.inliers)).tolist() == first.inliers.tolist()
    connection.close()


def test_open_readonly_leaves_wal_input_untouched(brighton_workspace: Path) -> None:
    before = folder_digest(brighton_workspace)
    connection = open_readonly(brighton_workspace / "database.db")
    assert connection.execute("SELECT count(*) FROM images").fetchone()[0] == 18
    with pytest.raises(sqlite3.OperationalError):
        connection.execute("DELETE FROM images")
    connection.close()
    assert folder_digest(brighton_workspace) == before


def test_foreign_and_garbage_files_are_bad_input(tmp_path: Path) -> None:
    path = foreign_database(tmp_path / "photos.db")
    connection = open_readonly(path)
    with pytest.raises(BadInputError, match="not a COLMAP database"):
        inspect_schema(connection, path)
    connection.close()
    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(b"not a database at all")
    with pytest.raises(BadInputError, match="not an SQLite database"):
        open_readonly(garbage)


def test_locked_database_is_bad_input(locked_database: Path) -> None:
    with pytest.raises(BadInputError, match="locked by another process"):
        open_readonly(locked_database / "database.db")


def test_staged_folder_is_all_or_nothing(tmp_path: Path) -> None:
    destination = tmp_path / "out"
    with pytest.raises(RuntimeError), staged_folder(destination) as staging:
        (staging / "half.txt").write_text("half")
        raise RuntimeError("killed")
    assert not destination.exists() and list(tmp_path.iterdir()) == []
    with staged_folder(destination) as staging:
        (staging / "done.txt").write_text("1")
    assert (destination / "done.txt").read_text() == "1"
    with pytest.raises(BadInputError, match="output exists"), staged_folder(destination):
        pass
    with staged_folder(destination, force=True) as staging:
        (staging / "done.txt").write_text("2")
    assert (destination / "done.txt").read_text() == "2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def colmap3_database(path: Path, source: Path) -> Path:
    """A COLMAP 3.x layout (no rigs/frames; pose_priors keyed by image_id) filled from a 4.x database."""
    reader = open_readonly(source)
    writer = sqlite3.connect(path)
    writer.executescript("""
        CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER NOT NULL,
            width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, prior_focal_length INTEGER NOT NULL);
        CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT NULL UNIQUE,
            camera_id INTEGER NOT NULL);
        CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB,
            coordinate_system INTEGER NOT NULL, position_covariance BLOB);
        CREATE TABLE keypoints (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER NOT NULL,
            data BLOB);
        CREATE TABLE descriptors (image_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
            cols INTEGER NOT NULL, data BLOB);
        CREATE TABLE matches (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL, cols INTEGER NOT NULL,
            data BLOB);
        CREATE TABLE two_view_geometries (pair_id INTEGER PRIMARY KEY NOT NULL, rows INTEGER NOT NULL,
            cols INTEGER NOT NULL, data BLOB, config INTEGER NOT NULL, F BLOB, E BLOB, H BLOB, qvec BLOB, tvec BLOB);
        CREATE UNIQUE INDEX index_name ON images(name);
    """)
    copies = {
        "cameras": "SELECT camera_id, model, width, height, params, prior_focal_length FROM cameras",
        "images": "SELECT image_id, name, camera_id FROM images",
        "pose_priors": "SELECT corr_data_id, position, coordinate_system, position_covariance FROM pose_priors",
        "keypoints": "SELECT image_id, rows, cols, data FROM keypoints",
        "descriptors": "SELECT image_id, rows, cols, data FROM descriptors",
        "matches": "SELECT pair_id, rows, cols, data FROM matches",
        "two_view_geometries": "SELECT pair_id, rows, cols, data, config, F, E, H, qvec, tvec FROM two_view_geometries",
    }
    for table, select in copies.items():
        rows = reader.execute(select).fetchall()
        writer.executemany(f"INSERT INTO {table} VALUES ({', '.join('?' * len(rows[0]))})", rows)
    writer.commit()
    writer.close()
    reader.close()
    return path


def test_colmap3_layout_is_read_and_pruned(brighton_workspace: Path, tmp_path: Path) -> None:
    old = colmap3_database(tmp_path / "colmap3.db", brighton_workspace / "database.db")
    connection = open_readonly(old)
    info = inspect_schema(connection, old)
    ids = image_ids_by_name(connection)
    connection.close()
    assert info.major_version == 3 and not info.has_frames and info.pose_prior_image_column == "image_id"
    kept = [ids[name] for name in sorted(ids)[::3]]
    counts = prune_copy(old, tmp_path / "pruned.db", kept)
    assert counts["images"] == (18, 6) and counts["pose_priors"] == (18, 6) and counts["keypoints"] == (18, 6)
    assert counts["two_view_geometries"][1] == 15  # 6 choose 2
    pruned = open_readonly(tmp_path / "pruned.db")
    assert sorted(r[0] for r in pruned.execute("SELECT image_id FROM pose_priors")) == sorted(kept)
    pruned.close()


def test_copy_carries_a_pending_wal_without_touching_the_input(brighton_workspace: Path, tmp_path: Path) -> None:
    """A database with committed pages still in its -wal file is copied whole (backup API)."""
    source = copied_database(brighton_workspace, tmp_path / "wal") / "database.db"
    writer = sqlite3.connect(source, isolation_level=None)
    writer.execute("PRAGMA journal_mode = WAL")  # as COLMAP leaves its databases (the shipped sample is not)
    writer.execute("PRAGMA wal_autocheckpoint = 0")
    writer.execute("UPDATE cameras SET prior_focal_length = 1 - prior_focal_length")
    wal = source.with_name("database.db-wal")
    assert wal.stat().st_size > 0
    main_file = hashlib.sha256(source.read_bytes()).hexdigest()
    try:
        copy_database(source, tmp_path / "copy.db")
        assert hashlib.sha256(source.read_bytes()).hexdigest() == main_file
        expected = writer.execute("SELECT * FROM cameras").fetchall()
    finally:
        writer.close()
    assert table_rows(tmp_path / "copy.db", "cameras") == expected
    assert table_rows(tmp_path / "copy.db", "cameras") != table_rows(brighton_workspace / "database.db", "cameras")


def test_copy_database_reading_reads_what_it_copies(brighton_workspace: Path, tmp_path: Path) -> None:
    """The read runs on the input while the file is copied; its errors are read errors, and the input is untouched."""
    source = brighton_workspace / "database.db"
    before = folder_digest(brighton_workspace)
    counts = copy_database_reading(source, tmp_path / "copy.db", verified_inlier_counts)
    connection = sqlite3.connect(tmp_path / "copy.db")
    try:
        assert counts == verified_inlier_counts(connection) and len(counts) == verified_pair_count(source) > 80
        assert sum(n for _, n in counts) == connection.execute(
            "SELECT sum(rows) FROM two_view_geometries WHERE rows > 0").fetchone()[0]
    finally:
        connection.close()
    assert (tmp_path / "copy.db").read_bytes() == source.read_bytes()

    def broken(_: sqlite3.Connection) -> None:
        raise sqlite3.OperationalError("disk I/O error")

    with pytest.raises(BadInputError, match=r"^cannot read database .*: disk I/O error$"):
        copy_database_reading(source, tmp_path / "again.db", broken)
    assert (tmp_path / "again.db").read_bytes() == source.read_bytes()  # the copy still finished before the error
    assert folder_digest(brighton_workspace) == before
