"""Opening COLMAP databases safely: read-only for inputs, with schema checks."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from colmap_holdout.errors import BadInputError

#: Tables every COLMAP database has, from 3.x to 4.x.
CORE_TABLES = frozenset({"cameras", "images", "keypoints", "descriptors", "matches", "two_view_geometries"})
#: Tables that pycolmap 4.x adds.
V4_TABLES = frozenset({"rigs", "frames", "pose_priors"})

SQLITE_MAGIC = b"SQLite format 3\x00"


def readonly_uri(path: Path) -> str:
    """A URI that can never write to the database or create files beside it.

    COLMAP 4 databases use WAL; a plain read-only open of one creates ``-wal``/``-shm``
    files in the input folder. With no pending WAL the file is complete, so it is
    opened as immutable; with a pending WAL the writer's side files already exist.
    """
    wal = path.with_name(path.name + "-wal")
    mode = "mode=ro" if wal.is_file() and wal.stat().st_size > 0 else "immutable=1"
    return f"{path.resolve().as_uri()}?{mode}"


def open_readonly(path: Path) -> sqlite3.Connection:
    """Open a database for reading only: the file can never be modified through it."""
    if not path.is_file():
        raise BadInputError(f"database not found: {path}")
    with path.open("rb") as handle:
        if handle.read(len(SQLITE_MAGIC)) != SQLITE_MAGIC:
            raise BadInputError(f"not an SQLite database: {path}")
    try:
        connection = sqlite3.connect(readonly_uri(path), uri=True)
        connection.execute("SELECT count(*) FROM sqlite_master").fetchone()
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read database {path}: {exc}") from exc
    return connection


def table_names(connection: sqlite3.Connection) -> set[str]:
    """The names of the tables in a database."""
    rows = connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
    return {str(row[0]) for row in rows}


def require_colmap_schema(connection: sqlite3.Connection, path: Path) -> set[str]:
    """Raise :class:`BadInputError` unless the database has COLMAP's core tables."""
    try:
        tables = table_names(connection)
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read database {path}: {exc}") from exc
    missing = sorted(CORE_TABLES - tables)
    if missing:
        raise BadInputError(f"not a COLMAP database (no table {missing[0]!r}): {path}")
    return tables
