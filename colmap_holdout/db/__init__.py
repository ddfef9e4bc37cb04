"""All SQLite access to COLMAP databases lives in this package."""

from colmap_holdout.db.connection import open_readonly, require_colmap_schema
from colmap_holdout.db.images import image_names

__all__ = ["image_names", "open_readonly", "require_colmap_schema"]
