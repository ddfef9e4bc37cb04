"""Reading COLMAP tables as numpy arrays, one row at a time (memory does not grow with pairs)."""

from __future__ import annotations

import sqlite3
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.db.blobs import MatchArray, decode_descriptors, decode_keypoints, decode_matches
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
    return [pair for pair, _ in verified_inlier_counts(connection)]


#: Pair ids and inlier counts of the two-view geometries with at least ``?`` inliers, by pair id.
SQL_PAIR_INLIERS = "SELECT pair_id, rows FROM two_view_geometries WHERE rows >= ? ORDER BY pair_id"


def verified_inlier_counts(connection: sqlite3.Connection) -> list[tuple[int, int]]:
    """``(pair_id, inlier count)`` of every verified two-view geometry, ascending, from one scan."""
    return [(int(pair), int(rows)) for pair, rows in connection.execute(SQL_PAIR_INLIERS, (1,))]


def require_verified_pairs(connection: sqlite3.Connection, path: Path) -> int:
    """The number of verified pairs; none is bad input (the mapper would have nothing)."""
    try:
        count = int(connection.execute("SELECT count(*) FROM two_view_geometries WHERE rows > 0").fetchone()[0])
    except sqlite3.Error as exc:
        raise database_error(path, exc) from exc
    if count == 0:
        raise no_verified_pairs(path)
    return count


def no_verified_pairs(path: Path) -> BadInputError:
    """The error for a database the mapper would have nothing to map from."""
    return BadInputError(f"the database has no verified two-view geometries (run feature matching first): {path}")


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


def iter_two_view_geometries(connection: sqlite3.Connection,
                             verified_only: bool = True) -> Iterator[TwoViewGeometryRow]:
    """Every two-view geometry in pair-id order, decoded one row at a time."""
    sql = "SELECT pair_id, config, rows, cols, data FROM two_view_geometries"
    if verified_only:
        sql += " WHERE rows > 0"
    for pair, config, rows, cols, data in connection.execute(sql + " ORDER BY pair_id"):
        first, second = image_pair(int(pair))
        yield TwoViewGeometryRow(int(pair), first, second, int(config), decode_matches(int(rows), int(cols), data))


#: Bytes per match: two uint32 keypoint indices.
MATCH_BYTES = 8
#: Rewrites one pair's inliers, given as a writable flat uint32 array (the blob layout), and returns a count.
InlierRewrite = Callable[[NDArray[np.uint32]], int]


def writable_inliers(pair: int, rows: int, data: bytes | None) -> NDArray[np.uint32]:
    """A writable flat copy of an inlier blob, which must hold exactly ``rows`` index pairs."""
    size = 0 if data is None else len(data)
    if data is None or size != rows * MATCH_BYTES:
        raise BadInputError(f"two-view geometry of pair {pair} is corrupt ({size} bytes of data for {rows} inliers)")
    return np.frombuffer(data, dtype=np.uint32).copy()


def rewrite_by_update(connection: sqlite3.Connection, pairs: Iterable[tuple[int, int]],
                      rewrite: InlierRewrite) -> list[int]:
    """Rewrite the inliers of ``(pair_id, rows)`` pairs with SELECT and UPDATE (any Python).

    Each pair's inliers go through ``rewrite``, whose results are returned in order.
    The caller holds the transaction.
    """
    results = []
    for pair, rows in pairs:
        row = connection.execute("SELECT data FROM two_view_geometries WHERE pair_id = ?", (pair,)).fetchone()
        flat = writable_inliers(pair, rows, None if row is None else row[0])
        results.append(rewrite(flat))
        connection.execute("UPDATE two_view_geometries SET data = ? WHERE pair_id = ?", (flat.tobytes(), pair))
    return results


if sys.version_info >= (3, 11):
    def rewrite_in_place(connection: sqlite3.Connection, pairs: Iterable[tuple[int, int]],
                         rewrite: InlierRewrite) -> list[int]:
        """:func:`rewrite_by_update` through SQLite's incremental blob I/O (Python 3.11+).

        A blob keeps its size, so only its bytes change and no row is rebuilt: faster
        than SELECT plus UPDATE, with the same result.
        """
        results = []
        open_blob = connection.blobopen
        for pair, rows in pairs:
            with open_blob("two_view_geometries", "data", pair) as blob:
                flat = writable_inliers(pair, rows, blob.read())
                results.append(rewrite(flat))
                blob.seek(0)
                blob.write(flat)
        return results

    rewrite_inliers = rewrite_in_place
else:
    rewrite_inliers = rewrite_by_update
