"""GeoTIFF grids (ODM's ``odm_dem/dsm.tif`` and ``dtm.tif``), read with rasterio in windows around the queries.

A query's window holds the cells whose centres lie within the radius of it, and the
2 x 2 cells around it that a bilinear height needs (cell centres at +0.5, rasterio's
transform used as given). Nearby windows are read together: the queries are grouped by
the block of :data:`BLOCK` x :data:`BLOCK` cells their window starts in, and each group's
bounding window is read once (nodata and masked cells as NaN); a query's window is a
read-only view into it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.io.products.extra import import_extra
from colmap_holdout.io.products.near import query_array

if TYPE_CHECKING:
    import affine
    import pyproj

Array = NDArray[np.float64]

#: Queries whose windows start in the same block of this many cells a side are read in one window.
BLOCK = 256


@dataclass(frozen=True, slots=True)
class GridWindow:
    """A window of the grid: its first cell in the whole grid, and its heights (nodata and masked as NaN)."""

    row0: int
    col0: int
    values: Array


@dataclass(frozen=True)
class GridHeader:
    """What a GeoTIFF says of itself: CRS, transform, nodata, cell size, bounds and (rows, columns)."""

    path: Path
    crs: pyproj.CRS | None
    transform: affine.Affine
    nodata: float | None
    resolution: tuple[float, float]
    bounds: tuple[float, float, float, float]
    shape: tuple[int, int]
    kind: str = "dem"


@dataclass(frozen=True)
class GridWindows:
    """A grid's windows around the queries: one per query, None where its window lies outside the grid."""

    path: Path
    crs: pyproj.CRS | None
    transform: affine.Affine
    nodata: float | None
    resolution: tuple[float, float]
    bounds: tuple[float, float, float, float]
    windows: list[GridWindow | None]
    kind: str = "dem"
    shape: tuple[int, int] = (0, 0)


def unreadable(path: Path, what: str, exc: BaseException) -> BadInputError:
    return BadInputError(f"{what} {path}: not a readable GeoTIFF ({describe(exc)})")


def header_of(path: Path, source: Any) -> GridHeader:
    """The :class:`GridHeader` of an open rasterio dataset."""
    from pyproj import CRS

    transform = source.transform
    a, b, _, d, e, _ = tuple(transform)[:6]
    bounds = source.bounds
    crs = CRS.from_wkt(source.crs.to_wkt()) if source.crs else None
    return GridHeader(path, crs, transform, None if source.nodata is None else float(source.nodata),
                      (float(np.hypot(a, d)), float(np.hypot(b, e))),
                      (float(bounds.left), float(bounds.bottom), float(bounds.right), float(bounds.top)),
                      (int(source.height), int(source.width)))


def open_grid(path: Path, what: str) -> Any:
    """rasterio's dataset of ``path`` (to be closed by the caller); a missing or unreadable file is bad input."""
    rasterio = import_extra("rasterio", what)
    if not path.is_file():
        raise BadInputError(f"{what} {path}: no such file")
    try:
        source = rasterio.open(path)
    except (rasterio.errors.RasterioError, OSError, ValueError) as exc:
        raise unreadable(path, what, exc) from None
    if source.count < 1:
        source.close()
        raise BadInputError(f"{what} {path}: a GeoTIFF without a band")
    return source


def grid_header(path: Path, *, what: str = "product") -> GridHeader:
    """A GeoTIFF's header, without reading its cells."""
    with open_grid(Path(path), what) as source:
        return header_of(Path(path), source)


def window_spans(header: GridHeader, queries_xy: Array, radius: float) -> tuple[NDArray[np.int64], ...]:
    """Per query, the first and last row and column of its window, clipped to the grid (first > last: none)."""
    queries = query_array(queries_xy)
    ia, ib, ic, id_, ie, if_ = tuple(~header.transform)[:6]
    col = ia * queries[:, 0] + ib * queries[:, 1] + ic - 0.5  # in cell-centre units
    row = id_ * queries[:, 0] + ie * queries[:, 1] + if_ - 0.5
    reach_col, reach_row = radius * float(np.hypot(ia, ib)), radius * float(np.hypot(id_, ie))
    rows, cols = header.shape
    finite = np.isfinite(col) & np.isfinite(row)
    col, row = np.where(finite, col, -1e9), np.where(finite, row, -1e9)  # outside the grid, as integers
    col, row = np.clip(col, -1e9, 1e9), np.clip(row, -1e9, 1e9)
    first_col = np.minimum(np.floor(col), np.ceil(col - reach_col)).astype(np.int64)
    last_col = np.maximum(np.floor(col) + 1, np.floor(col + reach_col)).astype(np.int64)
    first_row = np.minimum(np.floor(row), np.ceil(row - reach_row)).astype(np.int64)
    last_row = np.maximum(np.floor(row) + 1, np.floor(row + reach_row)).astype(np.int64)
    first_row, last_row = np.maximum(first_row, 0), np.minimum(last_row, rows - 1)
    first_col, last_col = np.maximum(first_col, 0), np.minimum(last_col, cols - 1)
    empty = ~finite | (first_row > last_row) | (first_col > last_col)
    last_row[empty], last_col[empty] = first_row[empty] - 1, first_col[empty] - 1
    return first_row, last_row, first_col, last_col


def read_window(source: Any, row0: int, row1: int, col0: int, col1: int) -> Array:
    """Rows ``row0..row1`` and columns ``col0..col1`` (inclusive) of band 1, nodata and masked as NaN, read-only."""
    from rasterio.windows import Window

    band = source.read(1, window=Window(col0, row0, col1 - col0 + 1, row1 - row0 + 1), masked=True)
    values = np.ma.filled(band.astype(np.float64), np.nan)
    values.flags.writeable = False
    return values


def grouped_reads(source: Any, shape: tuple[int, int], first_row: NDArray[np.int64], last_row: NDArray[np.int64],
                  first_col: NDArray[np.int64], last_col: NDArray[np.int64]
                  ) -> Iterator[tuple[NDArray[np.intp], Array, int, int]]:
    """Per group of spans starting in the same block: their indices, the group's window read once, and its corner."""
    used = np.flatnonzero(first_row <= last_row)
    if not len(used):
        return
    keys = (first_row[used] // BLOCK) * (shape[1] // BLOCK + 1) + first_col[used] // BLOCK
    order = np.argsort(keys, kind="stable")
    for group in np.split(used[order], np.flatnonzero(np.diff(keys[order])) + 1):
        r0, c0 = int(first_row[group].min()), int(first_col[group].min())
        yield group, read_window(source, r0, int(last_row[group].max()), c0, int(last_col[group].max())), r0, c0


def read_grid_near(path: Path, queries_xy: Array, radius: float, *, what: str = "product") -> GridWindows:
    """GeoTIFF (.tif/.tiff) band 1 read in windows around each query: the cells within ``radius`` plus the 2x2."""
    path = Path(path)
    radius = float(radius)
    if not np.isfinite(radius) or radius < 0:
        raise ValueError(f"radius must be a finite number >= 0, not {radius}")
    rasterio = import_extra("rasterio", what)
    source = open_grid(path, what)
    try:
        with source:
            header = header_of(path, source)
            first_row, last_row, first_col, last_col = window_spans(header, queries_xy, radius)
            windows: list[GridWindow | None] = [None] * len(first_row)
            for group, block, r0, c0 in grouped_reads(source, header.shape, first_row, last_row, first_col, last_col):
                for i in group.tolist():
                    windows[i] = GridWindow(int(first_row[i]), int(first_col[i]),
                                            block[first_row[i] - r0:last_row[i] - r0 + 1,
                                                  first_col[i] - c0:last_col[i] - c0 + 1])
    except (rasterio.errors.RasterioError, OSError) as exc:
        raise unreadable(path, what, exc) from None
    return GridWindows(path, header.crs, header.transform, header.nodata, header.resolution, header.bounds,
                       windows, header.kind, header.shape)


def read_cells(path: Path, rows: NDArray[np.integer], cols: NDArray[np.integer], *, what: str = "product") -> Array:
    """Band 1 at the cells (``rows[i]``, ``cols[i]``): NaN for nodata, masked, or outside the grid.

    For many positions at once (a reference surface's 3D points): the cells are read in
    groups as the windows are, and gathered without a window object per cell.
    """
    rasterio = import_extra("rasterio", what)
    rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
    values = np.full(len(rows), np.nan)
    source = open_grid(Path(path), what)
    try:
        with source:
            height, width = int(source.height), int(source.width)
            inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
            first_row, first_col = np.where(inside, rows, 0), np.where(inside, cols, 0)
            last_row, last_col = np.where(inside, rows, -1), np.where(inside, cols, -1)
            for group, block, r0, c0 in grouped_reads(source, (height, width), first_row, last_row, first_col,
                                                      last_col):
                values[group] = block[rows[group] - r0, cols[group] - c0]
    except (rasterio.errors.RasterioError, OSError) as exc:
        raise unreadable(Path(path), what, exc) from None
    return values


def grid_has_data(path: Path, *, what: str = "product") -> bool:
    """Whether any cell of band 1 holds data (read block by block, stopping at the first)."""
    rasterio = import_extra("rasterio", what)
    try:
        with open_grid(Path(path), what) as source:
            for _, window in source.block_windows(1):
                band = source.read(1, window=window, masked=True)
                if np.isfinite(np.ma.filled(band.astype(np.float64), np.nan)).any():
                    return True
    except (rasterio.errors.RasterioError, OSError) as exc:
        raise unreadable(Path(path), what, exc) from None
    return False
