"""COLMAP's SQLite schema: pair ids, the tables that reference images, and version detection.

pycolmap 4.x writes ``rigs``, ``rig_sensors``, ``frames``, ``frame_data`` and a
``pose_priors`` table keyed by ``(corr_data_id, corr_sensor_id, corr_sensor_type)``.
COLMAP 3.x databases have none of the rig tables, and their ``pose_priors`` (3.9+) is
keyed by ``image_id``. Both encode an image pair as
``pair_id = MAX_IMAGE_ID * image_id1 + image_id2`` with ``image_id1 < image_id2``.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pycolmap

from colmap_holdout.db.connection import V4_TABLES, database_error, open_readonly, require_colmap_schema
from colmap_holdout.errors import BadInputError

#: COLMAP's ``kMaxNumImages``: the base of the pair-id encoding.
MAX_IMAGE_ID = 2147483647
#: ``sensor_type`` of a camera in ``frame_data`` and ``pose_priors`` (pycolmap.SensorType.CAMERA).
CAMERA_SENSOR_TYPE = int(pycolmap.SensorType.CAMERA)
#: SQL expressions for the two image ids of a ``pair_id`` column.
SQL_IMAGE_ID1 = f"(pair_id / {MAX_IMAGE_ID})"
SQL_IMAGE_ID2 = f"(pair_id % {MAX_IMAGE_ID})"


def pair_id(image_id1: int, image_id2: int) -> int:
    """The pair id of two images (order-independent), as pycolmap computes it."""
    return int(pycolmap.image_pair_to_pair_id(image_id1, image_id2))


def image_pair(pair: int) -> tuple[int, int]:
    """The two image ids of a pair id, smaller first."""
    first, second = pycolmap.pair_id_to_image_pair(pair)
    return int(first), int(second)


def quote_identifier(name: str) -> str:
    """An SQL identifier in double quotes (table names cannot be bound as parameters)."""
    return '"' + name.replace('"', '""') + '"'


def table_columns(connection: sqlite3.Connection, table: str, schema: str = "main") -> list[str]:
    """The column names of a table, in order."""
    rows = connection.execute(f"PRAGMA {quote_identifier(schema)}.table_info({quote_identifier(table)})")
    return [str(row[1]) for row in rows]


@dataclass(frozen=True)
class SchemaInfo:
    """What kind of COLMAP database a file is."""

    path: Path
    tables: frozenset[str]
    major_version: int
    pose_prior_image_column: str | None

    @property
    def has_frames(self) -> bool:
        """True for the pycolmap 4.x layout (rigs and frames)."""
        return "frames" in self.tables and "frame_data" in self.tables


def inspect_schema(connection: sqlite3.Connection, path: Path) -> SchemaInfo:
    """Check that the database is COLMAP's and tell the 4.x layout from the 3.x one."""
    tables = frozenset(require_colmap_schema(connection, path))
    try:
        prior_column: str | None = None
        if "pose_priors" in tables:
            columns = table_columns(connection, "pose_priors")
            if "corr_data_id" in columns:
                prior_column = "corr_data_id"
            elif "image_id" in columns:
                prior_column = "image_id"
            else:
                raise BadInputError(f"unknown pose_priors layout (columns {columns}): {path}")
        for table, needed in (("images", "image_id"), ("two_view_geometries", "pair_id"), ("matches", "pair_id")):
            if needed not in table_columns(connection, table):
                raise BadInputError(f"not a COLMAP database (table {table!r} has no {needed!r} column): {path}")
    except sqlite3.DatabaseError as exc:
        raise BadInputError(f"cannot read database {path}: {exc}") from exc
    major = 4 if V4_TABLES - {"pose_priors"} <= tables else 3
    return SchemaInfo(path, tables, major, prior_column)


@contextmanager
def read_colmap_database(path: Path) -> Iterator[sqlite3.Connection]:
    """A read-only connection to a database checked to be COLMAP's (locked or foreign: bad input).

    SQLite errors inside the block become one clear line naming ``path``.
    """
    connection = open_readonly(path)
    try:
        inspect_schema(connection, path)
        yield connection
    except sqlite3.Error as exc:
        raise database_error(path, exc) from exc
    finally:
        connection.close()
