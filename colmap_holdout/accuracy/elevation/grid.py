"""A grid (GeoTIFF DSM or DTM) as a surface: bilinear heights from the four cell centres around each checkpoint.

SPEC "Surfaces tested", 3. rasterio's transform is used as given, with cell centres at
(col + 0.5, row + 0.5) (GDAL has already applied PixelIsPoint). The reader hands one
window of cells per checkpoint (None outside the grid), nodata as NaN: a NaN among the
four gives no surface. The slope is that of the least-squares plane through the cell
centres within max(1 m, ``max_edge_m``), with the four around the checkpoint always
among them. All arithmetic is relative to the checkpoint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.heights import (
    DEFAULT_MAX_EDGE_M,
    METRES,
    SLOPE_RADIUS_M,
    HeightsBuilder,
    SurfaceHeights,
    SurfaceUnits,
    as_queries,
)
from colmap_holdout.accuracy.elevation.planes import fit_plane

Array = NDArray[np.float64]

#: The height comes from the four cell centres around the checkpoint.
BILINEAR_CELLS = 4


class Window(Protocol):
    """A block of cells (``values``, NaN for nodata) whose top-left cell is (``row0``, ``col0``) of the grid."""

    @property
    def row0(self) -> int: ...

    @property
    def col0(self) -> int: ...

    @property
    def values(self) -> Array: ...


def cell_position(transform: Any, dx: float, dy: float) -> tuple[float, float]:
    """(col, row), continuous, of a point at (dx, dy) from the transform's origin; cell centres at integers."""
    a, b, d, e = float(transform.a), float(transform.b), float(transform.d), float(transform.e)
    det = a * e - b * d
    return (e * dx - b * dy) / det - 0.5, (a * dy - d * dx) / det - 0.5


def centre_offsets(transform: Any, window: Window, query: Array) -> tuple[Array, Array]:
    """The (dx, dy) offsets from the checkpoint of every cell centre of the window, as two (rows, cols) arrays."""
    rows, cols = window.values.shape
    col = np.arange(cols, dtype=np.float64) + window.col0 + 0.5
    row = np.arange(rows, dtype=np.float64)[:, None] + window.row0 + 0.5
    x0, y0 = float(transform.c) - float(query[0]), float(transform.f) - float(query[1])
    return (transform.a * col + transform.b * row + x0, transform.d * col + transform.e * row + y0)


def window_slope(transform: Any, window: Window, query: Array, r: int, c: int, radius: float,
                 units: SurfaceUnits) -> float:
    """The slope of the plane through the finite cell centres within ``radius``, and the four around the checkpoint."""
    dx, dy = centre_offsets(transform, window, query)
    take = (np.hypot(dx, dy) <= radius) & np.isfinite(window.values)
    take[r:r + 2, c:c + 2] = True
    plane = fit_plane(np.column_stack([dx[take], dy[take]]), window.values[take])
    return units.slope(plane) if plane is not None else math.nan


def grid_read_radius(max_edge_m: float, cell_size: float, units: SurfaceUnits = METRES) -> float:
    """The radius (the grid's unit) its windows need around each checkpoint: the slope's disk and one cell more."""
    return units.length(max(SLOPE_RADIUS_M, max_edge_m)) + math.sqrt(2.0) * cell_size


def grid_heights(transform: Any, windows: Sequence[Window | None], queries_xy: Array | Sequence[Sequence[float]],
                 max_edge_m: float = DEFAULT_MAX_EDGE_M, units: SurfaceUnits = METRES) -> SurfaceHeights:
    """The bilinear height at each checkpoint (x, y in the grid's CRS units) from its window (rasterio Affine)."""
    queries = as_queries(queries_xy)
    builder = HeightsBuilder(len(queries))
    radius = units.length(max(SLOPE_RADIUS_M, max_edge_m))
    for index, (query, window) in enumerate(zip(queries, windows, strict=True)):
        if window is None:
            builder.none(index, "outside the grid")
            continue
        col, row = cell_position(transform, float(query[0]) - float(transform.c),
                                 float(query[1]) - float(transform.f))
        c0, r0 = math.floor(col), math.floor(row)
        fx, fy = col - c0, row - r0
        r, c = r0 - window.row0, c0 - window.col0
        rows, cols = window.values.shape
        if r < 0 or c < 0 or r + 1 >= rows or c + 1 >= cols:
            builder.none(index, "outside the grid's cell centres (no four cells around it)")
            continue
        (v00, v01), (v10, v11) = window.values[r:r + 2, c:c + 2].tolist()
        if not all(math.isfinite(v) for v in (v00, v01, v10, v11)):
            builder.none(index, "no data: a nodata cell among the four around it")
            continue
        z = (1 - fy) * ((1 - fx) * v00 + fx * v01) + fy * ((1 - fx) * v10 + fx * v11)
        builder.height(index, z, window_slope(transform, window, query, r, c, radius, units), BILINEAR_CELLS)
    return builder.build()
