"""Match-graph queries: the inlier count of every verified pair, without decoding its matches."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator

from colmap_holdout.db.schema import image_pair
from colmap_holdout.db.tables import SQL_PAIR_INLIERS


def pair_inlier_counts(connection: sqlite3.Connection, min_inliers: int = 1) -> Iterator[tuple[int, int, int]]:
    """``(image_id1, image_id2, inliers)`` of every two-view geometry with at least ``min_inliers``."""
    for pair, rows in connection.execute(SQL_PAIR_INLIERS, (max(1, int(min_inliers)),)):
        first, second = image_pair(int(pair))
        yield first, second, int(rows)
