"""All SQLite access to COLMAP databases lives in this package.

- :mod:`.connection`: read-only opening of inputs (never writes, never creates side files),
  lock detection, schema check.
- :mod:`.schema`: pair ids, the 4.x / 3.x layouts, identifiers.
- :mod:`.blobs`: BLOB columns to numpy arrays and back.
- :mod:`.tables`: row readers (streaming) and the one in-place update (inliers of a copy).
- :mod:`.copy`: copies and staged, atomically renamed output folders.
- :mod:`.prune`: a pruned copy holding only some images' rows.

pycolmap's own ``Database`` cannot be used on inputs: opening one switches it to WAL
and creates ``-wal``/``-shm`` files beside it. So inputs are read here with read-only
SQLite connections. pycolmap still does the jobs it can do without writing: the pair-id
encoding (``image_pair_to_pair_id``) and the mapping itself, which runs on a copy.
"""

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.db.copy import copy_database, staged_folder
from colmap_holdout.db.images import image_names
from colmap_holdout.db.prune import prune_copy
from colmap_holdout.db.schema import SchemaInfo, image_pair, inspect_schema, pair_id
from colmap_holdout.db.tables import (
    TwoViewGeometryRow,
    image_ids_by_name,
    iter_two_view_geometries,
    read_inliers,
    verified_pair_ids,
)

__all__ = [
    "SchemaInfo",
    "TwoViewGeometryRow",
    "copy_database",
    "image_ids_by_name",
    "image_names",
    "image_pair",
    "inspect_schema",
    "iter_two_view_geometries",
    "open_readonly",
    "pair_id",
    "prune_copy",
    "read_inliers",
    "require_colmap_schema",
    "staged_folder",
    "verified_pair_ids",
]
