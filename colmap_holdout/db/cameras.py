"""Reading the cameras table (model id and image size of each camera)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from colmap_holdout.db.images import query_rows


@dataclass(frozen=True)
class CameraRow:
    """One camera of a database: COLMAP's model id and the image size in pixels."""

    camera_id: int
    model_id: int
    width: int
    height: int


def read_cameras(database_path: Path) -> list[CameraRow]:
    """Every camera of a COLMAP database, by camera id."""
    rows = query_rows(database_path, "SELECT camera_id, model, width, height FROM cameras ORDER BY camera_id",
                      "cameras")
    return [CameraRow(int(r[0]), int(r[1]), int(r[2]), int(r[3])) for r in rows]
