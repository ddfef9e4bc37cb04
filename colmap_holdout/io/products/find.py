"""Which kind of product a path is, and the products a delivery holds of its own."""

from __future__ import annotations

from pathlib import Path

from colmap_holdout.errors import BadInputError

LAS_SUFFIXES = (".las", ".laz")
PLY_SUFFIXES = (".ply",)
GRID_SUFFIXES = (".tif", ".tiff")
EPT_FILE = "ept.json"
#: A delivery's own products, in this order (SPEC "Elevation at surveyed points"): COLMAP's dense
#: cloud, then ODM's georeferenced cloud, its Entwine Point Tiles, its DSM and its DTM.
DELIVERY_PRODUCTS = (
    "dense/fused.ply",
    "odm_georeferencing/odm_georeferenced_model.laz",
    "entwine_pointcloud/ept.json",
    "odm_dem/dsm.tif",
    "odm_dem/dtm.tif",
)
EXPECTED = "a point cloud (.ply, .las, .laz, or an Entwine ept.json or its folder) or a grid (.tif, .tiff)"


def cloud_format(path: Path, what: str = "product") -> str:
    """``"las"``, ``"ply"`` or ``"ept"``; anything else is bad input naming the file."""
    path = Path(path)
    if (path.is_dir() and (path / EPT_FILE).is_file()) or path.name.lower() == EPT_FILE:
        return "ept"
    suffix = path.suffix.lower()
    if suffix in LAS_SUFFIXES:
        return "las"
    if suffix in PLY_SUFFIXES:
        return "ply"
    raise BadInputError(f"{what} {path}: not a point cloud (.ply, .las, .laz, or an Entwine ept.json or its folder)")


def product_kind(path: Path, what: str = "product") -> str:
    """``"cloud"`` or ``"dem"`` by the file's name; a missing file, or anything else, is bad input naming it."""
    path = Path(path)
    if not path.exists():
        raise BadInputError(f"{what} {path}: no such file")
    if path.suffix.lower() in GRID_SUFFIXES and path.is_file():
        return "dem"
    try:
        cloud_format(path, what)
    except BadInputError:
        raise BadInputError(f"{what} {path}: expected {EXPECTED}") from None
    return "cloud"


def find_products(root: Path) -> list[Path]:
    """The delivery's own products that exist under ``root``, in :data:`DELIVERY_PRODUCTS` order."""
    return [Path(root) / name for name in DELIVERY_PRODUCTS if (Path(root) / name).is_file()]
