"""Readers of a delivery's products: dense clouds (PLY, LAS/LAZ, Entwine Point Tiles) and grids (GeoTIFF).

Each reads only what lies near a set of query positions (checkpoints, or a reference
surface's 3D points): a cloud in chunks, keeping the points within a radius of some
query; a grid in windows around each query. laspy (with lazrs), rasterio and plyfile are
the ``surface`` extra, imported when a reader runs.
"""

from colmap_holdout.io.products.cloud import CloudHeader, CloudPoints, cloud_header, read_cloud_near
from colmap_holdout.io.products.crs import product_crs
from colmap_holdout.io.products.extra import import_extra
from colmap_holdout.io.products.find import DELIVERY_PRODUCTS, find_products, product_kind
from colmap_holdout.io.products.geotiff import (
    GridHeader,
    GridWindow,
    GridWindows,
    grid_has_data,
    grid_header,
    read_cells,
    read_grid_near,
)
from colmap_holdout.io.products.las import check_las_header

__all__ = [
    "DELIVERY_PRODUCTS",
    "CloudHeader",
    "CloudPoints",
    "GridHeader",
    "GridWindow",
    "GridWindows",
    "check_las_header",
    "cloud_header",
    "find_products",
    "grid_has_data",
    "grid_header",
    "import_extra",
    "product_crs",
    "product_kind",
    "read_cells",
    "read_cloud_near",
    "read_grid_near",
]
