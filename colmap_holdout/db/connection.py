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


def open_readonly(path: Path) -> sqlite3.Connection:
    """Open a database for reading only: the file can never be modified through it."""
    if not path.is_file():
        raise BadInputError(f"database not found: {path}")
    with path.open("rb") as handle:
        if handle.read(len(SQLITE_MAGIC)) != SQLITE_MAGIC:
            raise BadInputError(f"not an SQLite database: {path}")
    try:
        connection = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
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
