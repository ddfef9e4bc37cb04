"""Reading the cameras table (model id and image size of each camera)."""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.errors import BadInputError


@dataclass(frozen=True)
class CameraRow:
    """One camera of a database: COLMAP's model id and the image size in pixels."""

    camera_id: int
    model_id: int
    width: int
    height: int


def read_cameras(database_path: Path) -> list[CameraRow]:
    """Every camera of a COLMAP database, by camera id."""
    connection = open_readonly(database_path)
    try:
        require_colmap_schema(connection, database_path)
        rows = connection.execute("SELECT camera_id, model, width, height FROM cameras ORDER BY camera_id").fetchall()
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read cameras from {database_path}: {exc}") from exc
    finally:
        connection.close()
    return [CameraRow(int(r[0]), int(r[1]), int(r[2]), int(r[3])) for r in rows]
