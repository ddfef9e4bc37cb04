"""Reading COLMAP tables as numpy arrays, one row at a time (memory does not grow with pairs)."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.db.blobs import MatchArray, decode_descriptors, decode_keypoints, decode_matches, encode_matches
from colmap_holdout.db.connection import database_error
from colmap_holdout.db.schema import image_pair, quote_identifier
from colmap_holdout.errors import BadInputError


@dataclass(frozen=True)
class TwoViewGeometryRow:
    """One verified pair: its ids, COLMAP's configuration code and the inlier matches."""

    pair_id: int
    image_id1: int
    image_id2: int
    config: int
    inliers: MatchArray


def image_ids_by_name(connection: sqlite3.Connection) -> dict[str, int]:
    """``name -> image_id`` for every image."""
    return {str(name): int(image_id) for image_id, name in connection.execute("SELECT image_id, name FROM images")}


def table_row_counts(connection: sqlite3.Connection, tables: set[str] | frozenset[str]) -> dict[str, int]:
    """Row count of each named table."""
    return {t: int(connection.execute(f"SELECT count(*) FROM {quote_identifier(t)}").fetchone()[0])
            for t in sorted(tables)}


def verified_pair_ids(connection: sqlite3.Connection) -> list[int]:
    """Pair ids of the verified two-view geometries (inlier count > 0), ascending."""
    return verified_pairs_and_inliers(connection)[0]


#: Pair ids and inlier counts of the two-view geometries with at least ``?`` inliers, by pair id.
SQL_PAIR_INLIERS = "SELECT pair_id, rows FROM two_view_geometries WHERE rows >= ? ORDER BY pair_id"


def verified_pairs_and_inliers(connection: sqlite3.Connection) -> tuple[list[int], int]:
    """Verified pair ids (ascending) and the total inlier matches, from one scan of the table."""
    rows = connection.execute(SQL_PAIR_INLIERS, (1,)).fetchall()
    return [int(pair) for pair, _ in rows], sum(int(n) for _, n in rows)


def require_verified_pairs(connection: sqlite3.Connection, path: Path) -> int:
    """The number of verified pairs; none is bad input (the mapper would have nothing)."""
    try:
        count = int(connection.execute("SELECT count(*) FROM two_view_geometries WHERE rows > 0").fetchone()[0])
    except sqlite3.Error as exc:
        raise database_error(path, exc) from exc
    if count == 0:
        raise BadInputError(f"the database has no verified two-view geometries (run feature matching first): {path}")
    return count


def read_inliers(connection: sqlite3.Connection, pair: int) -> MatchArray:
    """The inlier matches of one pair (empty when the pair has none)."""
    row = connection.execute("SELECT rows, cols, data FROM two_view_geometries WHERE pair_id = ?", (pair,)).fetchone()
    if row is None:
        raise KeyError(f"no two-view geometry for pair {pair}")
    return decode_matches(int(row[0]), int(row[1]), row[2])


def read_matches(connection: sqlite3.Connection, pair: int) -> MatchArray:
    """The raw (unverified) matches of one pair."""
    row = connection.execute("SELECT rows, cols, data FROM matches WHERE pair_id = ?", (pair,)).fetchone()
    if row is None:
        raise KeyError(f"no matches for pair {pair}")
    return decode_matches(int(row[0]), int(row[1]), row[2])


def read_keypoints(connection: sqlite3.Connection, image_id: int) -> NDArray[np.float32]:
    """The keypoints of one image as an ``(n, cols)`` float32 array."""
    row = connection.execute("SELECT rows, cols, data FROM keypoints WHERE image_id = ?", (image_id,)).fetchone()
    if row is None:
        raise KeyError(f"no keypoints for image {image_id}")
    return decode_keypoints(int(row[0]), int(row[1]), row[2])


def read_descriptors(connection: sqlite3.Connection, image_id: int) -> NDArray[np.generic]:
    """The descriptors of one image as an ``(n, cols)`` array."""
    row = connection.execute("SELECT rows, cols, data FROM descriptors WHERE image_id = ?", (image_id,)).fetchone()
    if row is None:
        raise KeyError(f"no descriptors for image {image_id}")
    return decode_descriptors(int(row[0]), int(row[1]), row[2])


def iter_inlier_blobs(connection: sqlite3.Connection, pairs: Sequence[int],
                      batch: int = 256) -> Iterator[tuple[int, int, int, bytes | None]]:
    """``(pair_id, rows, cols, blob)`` of the given pairs (ascending), undecoded, ``batch`` per query."""
    for start in range(0, len(pairs), batch):
        chunk = [int(p) for p in pairs[start:start + batch]]
        sql = (f"SELECT pair_id, rows, cols, data FROM two_view_geometries "
               f"WHERE pair_id IN ({', '.join('?' * len(chunk))}) ORDER BY pair_id")
        for pair, rows, cols, data in connection.execute(sql, chunk):
            yield int(pair), int(rows), int(cols), data


def iter_two_view_geometries(connection: sqlite3.Connection,
                             verified_only: bool = True) -> Iterator[TwoViewGeometryRow]:
    """Every two-view geometry in pair-id order, decoded one row at a time."""
    sql = "SELECT pair_id, config, rows, cols, data FROM two_view_geometries"
    if verified_only:
        sql += " WHERE rows > 0"
    for pair, config, rows, cols, data in connection.execute(sql + " ORDER BY pair_id"):
        first, second = image_pair(int(pair))
        yield TwoViewGeometryRow(int(pair), first, second, int(config), decode_matches(int(rows), int(cols), data))


def write_inliers(connection: sqlite3.Connection, pair: int, inliers: MatchArray) -> None:
    """Replace the inlier matches of one pair (same count; the caller holds the transaction)."""
    cursor = connection.execute("UPDATE two_view_geometries SET rows = ?, cols = 2, data = ? WHERE pair_id = ?",
                                (len(inliers), encode_matches(inliers), pair))
    if cursor.rowcount != 1:
        raise KeyError(f"no two-view geometry for pair {pair}")
