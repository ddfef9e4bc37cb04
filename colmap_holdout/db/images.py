"""Reading the images table."""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.errors import BadInputError


def query_rows(database_path: Path, sql: str, what: str) -> list[tuple[Any, ...]]:
    """Every row of one read-only query on a COLMAP database (bad input if it cannot be read)."""
    connection = open_readonly(database_path)
    try:
        require_colmap_schema(connection, database_path)
        return connection.execute(sql).fetchall()
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read {what} from {database_path}: {exc}") from exc
    finally:
        connection.close()


def image_names(database_path: Path) -> list[str]:
    """The names of every image in a COLMAP database, sorted."""
    return [str(row[0]) for row in query_rows(database_path, "SELECT name FROM images ORDER BY name", "images")]
