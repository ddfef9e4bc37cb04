"""A cloud product's points near the queries: the record the readers return, and the reader for each format."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import pyproj

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CloudHeader:
    """What a cloud product says of itself before its points are read (PLY: after one pass over them)."""

    path: Path
    crs: pyproj.CRS | None
    resolution: float | None
    stored_dtype: str
    n_total: int
    bounds: tuple[float, float, float, float]
    kind: str = "cloud"


@dataclass(frozen=True)
class CloudPoints:
    """Points of a cloud product near the queries, in the product's own coordinates (its CRS units).

    ``classification`` is the LAS classification of each point, as stored (None when the
    format has none: a PLY without a ``classification`` property). ``crs`` is the
    LAS/LAZ WKT or GeoTIFF keys, the EPT's ``srs``, None for a PLY. ``resolution`` is
    the largest LAS/EPT scale factor, or a PLY's float step at its largest |coordinate|.
    ``stored_dtype`` is "float32", "float64" or "int32-scaled". ``n_total`` counts the
    points of the whole product (every tile of an EPT), ``bounds`` its (xmin, ymin,
    xmax, ymax) from the header or metadata.
    """

    path: Path
    xyz: Array
    classification: NDArray[np.uint8] | None
    crs: pyproj.CRS | None
    resolution: float | None
    stored_dtype: str
    n_total: int
    bounds: tuple[float, float, float, float]
    kind: str = "cloud"

    @classmethod
    def of(cls, header: CloudHeader, xyz: Array, classification: NDArray[np.uint8] | None) -> CloudPoints:
        return cls(header.path, xyz, classification, header.crs, header.resolution, header.stored_dtype,
                   header.n_total, header.bounds, header.kind)


def stack_points(parts: list[Array]) -> Array:
    """The (n, 3) float64 points from per-chunk pieces."""
    return np.concatenate(parts) if parts else np.empty((0, 3), dtype=np.float64)


def stack_classes(classes: list[NDArray[np.uint8]]) -> NDArray[np.uint8]:
    """The classification of the points from per-chunk pieces."""
    return np.concatenate(classes) if classes else np.empty(0, dtype=np.uint8)


def read_cloud_near(path: Path, queries_xy: Array | None, radius: float, *, what: str = "product") -> CloudPoints:
    """PLY (.ply), LAS/LAZ (.las/.laz) or Entwine Point Tiles (a folder with ept.json, or the ept.json itself).

    Keeps only the points within ``radius`` (horizontal, in the product's units) of some
    query; ``queries_xy`` None keeps all. Anything unreadable is bad input naming the file
    (``what`` says which option or product it is).
    """
    from colmap_holdout.io.products.ept import read_ept_near
    from colmap_holdout.io.products.find import cloud_format
    from colmap_holdout.io.products.las import read_las_near
    from colmap_holdout.io.products.ply import read_ply_near

    readers = {"las": read_las_near, "ply": read_ply_near, "ept": read_ept_near}
    return readers[cloud_format(path, what)](Path(path), queries_xy, radius, what=what)


def cloud_header(path: Path, *, what: str = "product") -> CloudHeader:
    """The header of a cloud product (its CRS, extent, resolution and count) without keeping any point."""
    from colmap_holdout.io.products.ept import ept_header
    from colmap_holdout.io.products.find import cloud_format
    from colmap_holdout.io.products.las import las_header
    from colmap_holdout.io.products.ply import ply_header

    readers = {"las": las_header, "ply": ply_header, "ept": ept_header}
    return readers[cloud_format(path, what)](Path(path), what=what)
