"""Reading the ``pose_priors`` table (COLMAP 4: per-sensor priors; COLMAP 3.10+: per image)."""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.db.schema import table_columns
from colmap_holdout.errors import BadInputError

#: ``PosePrior::CoordinateSystem`` values (pycolmap.PosePriorCoordinateSystem).
COORDINATE_SYSTEMS = {-1: "UNDEFINED", 0: "WGS84", 1: "CARTESIAN"}
#: ``SensorType::CAMERA``: the prior belongs to an image (corr_data_id is the image id).
SENSOR_CAMERA = 0

SQL_V4 = """
SELECT images.name, pose_priors.position, pose_priors.position_covariance, pose_priors.coordinate_system
FROM pose_priors JOIN images ON pose_priors.corr_data_id = images.image_id
WHERE pose_priors.corr_sensor_type = ?
ORDER BY images.name
"""
SQL_V3 = """
SELECT images.name, pose_priors.position, pose_priors.position_covariance, pose_priors.coordinate_system
FROM pose_priors JOIN images ON pose_priors.image_id = images.image_id
ORDER BY images.name
"""


@dataclass(frozen=True)
class PosePriorRow:
    """One image's stored position prior, decoded from its blobs."""

    name: str
    position: tuple[float, float, float]
    covariance: tuple[float, ...] | None
    coordinate_system: str


def decode_doubles(blob: bytes | None, count: int) -> tuple[float, ...] | None:
    """A blob of ``count`` little-endian float64 values, or None when absent or the wrong size."""
    if blob is None or len(blob) != 8 * count:
        return None
    return tuple(float(v) for v in np.frombuffer(blob, dtype="<f8"))


def read_pose_priors(database_path: Path) -> list[PosePriorRow]:
    """Every image's position prior (empty when the database has no ``pose_priors`` table)."""
    connection = open_readonly(database_path)
    try:
        tables = require_colmap_schema(connection, database_path)
        if "pose_priors" not in tables:
            return []
        columns = set(table_columns(connection, "pose_priors"))
        if "corr_data_id" in columns:
            rows = connection.execute(SQL_V4, (SENSOR_CAMERA,)).fetchall()
        elif "image_id" in columns:
            rows = connection.execute(SQL_V3).fetchall()
        else:
            raise BadInputError(f"unknown pose_priors layout in {database_path}")
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read pose_priors from {database_path}: {exc}") from exc
    finally:
        connection.close()
    priors = []
    for name, position_blob, covariance_blob, system in rows:
        position = decode_doubles(position_blob, 3)
        if position is None:
            continue
        priors.append(PosePriorRow(
            name=str(name),
            position=(position[0], position[1], position[2]),
            covariance=decode_doubles(covariance_blob, 9),
            coordinate_system=COORDINATE_SYSTEMS.get(int(system), f"unknown ({system})"),
        ))
    return priors
