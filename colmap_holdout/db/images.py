"""Reading the images table."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.errors import BadInputError


def image_names(database_path: Path) -> list[str]:
    """The names of every image in a COLMAP database, sorted."""
    connection = open_readonly(database_path)
    try:
        require_colmap_schema(connection, database_path)
        rows = connection.execute("SELECT name FROM images ORDER BY name").fetchall()
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read images from {database_path}: {exc}") from exc
    finally:
        connection.close()
    return [str(row[0]) for row in rows]
