"""A pruned copy of a database: the kept images and every row that belongs to them.

The copy runs inside SQLite (``INSERT ... SELECT`` from the attached, read-only input),
so rows stream from file to file and memory does not grow with the number of pairs.
Image ids are preserved, so pair ids stay valid and rows compare one to one with the
input's.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable
from pathlib import Path

from colmap_holdout.db.connection import database_error, open_readonly, readonly_uri
from colmap_holdout.db.copy import finish_output, open_output
from colmap_holdout.db.schema import (
    CAMERA_SENSOR_TYPE,
    SQL_IMAGE_ID1,
    SQL_IMAGE_ID2,
    SchemaInfo,
    inspect_schema,
    quote_identifier,
)
from colmap_holdout.db.tables import table_row_counts

KEPT = "(SELECT image_id FROM temp.kept_images)"
#: Tables whose rows are filtered; frames before frame_data (which refers to main.frames).
FILTER_ORDER = ("images", "keypoints", "descriptors", "matches", "two_view_geometries",
                "pose_priors", "frames", "frame_data")


def row_filters(info: SchemaInfo) -> dict[str, str]:
    """The WHERE clause that keeps a table's rows of the kept images (absent: keep every row)."""
    pair_filter = f"{SQL_IMAGE_ID1} IN {KEPT} AND {SQL_IMAGE_ID2} IN {KEPT}"
    filters = {
        "images": f"image_id IN {KEPT}",
        "keypoints": f"image_id IN {KEPT}",
        "descriptors": f"image_id IN {KEPT}",
        "matches": pair_filter,
        "two_view_geometries": pair_filter,
    }
    if info.pose_prior_image_column == "image_id":
        filters["pose_priors"] = f"image_id IN {KEPT}"
    elif info.pose_prior_image_column == "corr_data_id":
        filters["pose_priors"] = f"NOT (corr_sensor_type = {CAMERA_SENSOR_TYPE} AND corr_data_id NOT IN {KEPT})"
    if info.has_frames:
        filters["frames"] = (f"frame_id IN (SELECT frame_id FROM src.frame_data "
                             f"WHERE sensor_type = {CAMERA_SENSOR_TYPE} AND data_id IN {KEPT})")
        filters["frame_data"] = (f"frame_id IN (SELECT frame_id FROM main.frames) "
                                 f"AND (sensor_type != {CAMERA_SENSOR_TYPE} OR data_id IN {KEPT})")
    return filters


def schema_statements(connection: sqlite3.Connection) -> tuple[list[tuple[str, str]], list[str]]:
    """``(name, CREATE TABLE)`` of every user table, then the index, trigger and view statements."""
    rows = connection.execute(
        "SELECT type, name, sql FROM sqlite_master WHERE sql IS NOT NULL AND name NOT LIKE 'sqlite_%' "
        "ORDER BY rowid").fetchall()
    tables = [(str(name), str(sql)) for kind, name, sql in rows if kind == "table"]
    others = [str(sql) for kind, _name, sql in rows if kind != "table"]
    return tables, others


def prune_copy(source: Path, destination: Path, kept_image_ids: Iterable[int]) -> dict[str, tuple[int, int]]:
    """Write ``destination``: the rows of ``source`` that belong to the kept images only.

    Cameras, rigs and any table that does not refer to images are copied whole.
    Returns ``table -> (rows in source, rows in destination)``.
    """
    reader = open_readonly(source)
    try:
        info = inspect_schema(reader, source)
        tables, others = schema_statements(reader)
        has_sequence = "sqlite_sequence" in info.tables
        before = table_row_counts(reader, {name for name, _ in tables})
    except sqlite3.Error as exc:
        raise database_error(source, exc) from exc
    finally:
        reader.close()
    filters = row_filters(info)
    order = [t for t in FILTER_ORDER if t in before] + sorted(set(before) - set(FILTER_ORDER))
    writer = open_output(destination)
    try:
        writer.execute("ATTACH DATABASE ? AS src", (readonly_uri(source),))
        writer.execute("BEGIN")
        for _name, sql in tables:
            writer.execute(sql)
        writer.execute("CREATE TEMP TABLE kept_images (image_id INTEGER PRIMARY KEY)")
        writer.executemany("INSERT OR IGNORE INTO temp.kept_images VALUES (?)", ((int(i),) for i in kept_image_ids))
        for table in order:
            name = quote_identifier(table)
            where = f" WHERE {filters[table]}" if table in filters else ""
            writer.execute(f"INSERT INTO main.{name} SELECT * FROM src.{name}{where}")
        if has_sequence:
            writer.execute("DELETE FROM main.sqlite_sequence")
            writer.execute("INSERT INTO main.sqlite_sequence SELECT * FROM src.sqlite_sequence")
        for sql in others:
            writer.execute(sql)
        writer.execute("COMMIT")
        after = table_row_counts(writer, set(before))
        writer.execute("DETACH DATABASE src")
    except sqlite3.Error as exc:
        writer.close()
        raise database_error(source, exc, "copy") from exc
    finish_output(writer)
    return {table: (before[table], after[table]) for table in sorted(before)}
