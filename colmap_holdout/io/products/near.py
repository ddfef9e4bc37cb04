"""Which points of a chunk lie within a horizontal radius of some query, vectorised per chunk.

A grid of cells (half the radius wide, coarser when the queries are many or spread far)
records for each cell: no query near, inside a query's disk (every point in it is kept),
near one query, or near several (listed in a table beside the grid). A chunk's points are
binned into the grid with a few array operations and looked up in a one-byte table of the
cells' states (small enough for the cache); a point in a cell near one or several queries
is then tested exactly, ``dx^2 + dy^2 <= radius^2`` in float64, against each of them.
Cells are marked with a margin of :data:`MARGIN` cells, so a float32 binning (a PLY's)
never puts a point in the wrong one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: The grid holds at most about this many cells (int32 each); beyond it the cells grow.
MAX_CELLS = 1 << 22
#: Cells per radius, at most; fewer when the queries are so many that the (query, cell) pairs would pass PAIRS.
CELLS_PER_RADIUS = 2.0
PAIRS = 4_000_000
#: Cells are marked this many cells beyond the radius (and inside cells this much within it).
MARGIN = 0.05
NONE = -1
INSIDE = -2
#: A cell near several queries holds ``SHARED - k``: row k of the table of shared cells.
SHARED = -3
#: A cell's state in the one-byte table: no query near, inside a disk, or near (its points are tested).
FAR, KEEP, TEST = 0, 1, 2


@dataclass(frozen=True)
class Rounding:
    """How a chunk's stored coordinates become positions: ``value * scale + offset`` (LAS), or as stored (PLY)."""

    scale: float = 1.0
    offset: float = 0.0

    @property
    def identity(self) -> bool:
        return self.scale == 1.0 and self.offset == 0.0


AS_STORED = Rounding()


@dataclass(frozen=True)
class NearQueries:
    """The queries (n, 2), the radius, and the cell grid of what each cell holds (NONE, INSIDE, a query, SHARED - k)."""

    queries: Array
    radius: float
    origin: tuple[float, float]
    cell: float
    shape: tuple[int, int]  # rows (y), columns (x)
    code: NDArray[np.int32] = field(repr=False)
    #: ``code`` as FAR, KEEP or TEST, one byte a cell.
    state: NDArray[np.uint8] = field(repr=False)
    #: The shared cells' queries: row k's are ``members[first[k]:first[k] + count[k]]``.
    first: NDArray[np.int64] = field(repr=False)
    count: NDArray[np.int64] = field(repr=False)
    members: NDArray[np.int64] = field(repr=False)
    #: The queries' x and y, each contiguous (gathered per candidate point).
    columns: tuple[Array, Array] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", (np.ascontiguousarray(self.queries[:, 0]),
                                             np.ascontiguousarray(self.queries[:, 1])))

    @property
    def empty(self) -> bool:
        return not len(self.queries)

    def box_is_near(self, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
        """Whether some query lies within the radius of the rectangle (an EPT tile's bounds)."""
        if self.empty:
            return False
        dx = np.maximum(np.maximum(xmin - self.queries[:, 0], self.queries[:, 0] - xmax), 0.0)
        dy = np.maximum(np.maximum(ymin - self.queries[:, 1], self.queries[:, 1] - ymax), 0.0)
        return bool((dx * dx + dy * dy <= self.radius * self.radius).any())

    def inside(self, x: Array, y: Array, query: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Whether each float64 position lies within the radius of its query."""
        dx, dy = x - self.queries_x[query], y - self.queries_y[query]
        return dx * dx + dy * dy <= self.radius * self.radius

    @property
    def queries_x(self) -> Array:
        return self.columns[0]

    @property
    def queries_y(self) -> Array:
        return self.columns[1]

    def within(self, x: Array, y: Array, codes: NDArray[np.int32]) -> NDArray[np.bool_]:
        """The exact test of positions whose cells are near one query (its index) or several (SHARED - k)."""
        single = codes >= 0
        if single.all():
            return self.inside(x, y, codes.astype(np.int64))
        shared = np.flatnonzero(~single)
        row = SHARED - codes[shared].astype(np.int64)
        first = codes.astype(np.int64)
        first[shared] = self.members[self.first[row]]  # a shared cell's first query, then the others below
        ok = self.inside(x, y, first)
        count = self.count[row] - 1
        point = np.repeat(shared, count)
        ends = np.cumsum(count)
        rank = np.arange(ends[-1]) - np.repeat(ends - count, count) + 1
        hits = self.inside(x[point], y[point], self.members[np.repeat(self.first[row], count) + rank])
        ok[shared] |= np.logical_or.reduceat(hits, ends - count)
        return ok


def cell_size(queries: Array, radius: float) -> float:
    """A quarter of the radius, coarser for many queries (PAIRS) or a wide spread (MAX_CELLS), never zero."""
    low, high = queries.min(axis=0), queries.max(axis=0)
    width, height = float(high[0] - low[0]) + 2 * radius, float(high[1] - low[1]) + 2 * radius
    per_radius = min(CELLS_PER_RADIUS, max(0.5, (math.sqrt(PAIRS / len(queries)) - 2) / 2))
    magnitude = float(np.abs(queries).max())
    return max(radius / per_radius, math.sqrt(width * height / MAX_CELLS), max(width, height) / 65536,
               1e-9 * (1.0 + magnitude))


def float32_below(value: float) -> float:
    """The largest float32 number at most ``value``: float32 coordinates minus it round only once, in the result."""
    rounded = np.float32(value)
    if float(rounded) > value:
        rounded = np.nextafter(rounded, np.float32(-np.inf))
    return float(rounded)


def query_array(queries_xy: Array) -> Array:
    """The queries as an (n, 2) float64 array of x, y (further columns, such as a height, are ignored)."""
    queries = np.asarray(queries_xy, dtype=np.float64)
    if queries.ndim == 1 and queries.size in (0, 2):
        queries = queries.reshape(-1, 2)
    if queries.ndim != 2 or queries.shape[1] < 2:
        raise ValueError(f"queries must be an (n, 2) array of x, y, not of shape {queries.shape}")
    return queries[:, :2]


def near_queries(queries_xy: Array, radius: float) -> NearQueries:
    """The cell grid of ``queries_xy`` (non-finite rows are dropped) for ``radius``."""
    queries = query_array(queries_xy)
    queries = queries[np.isfinite(queries).all(axis=1)]
    radius = float(radius)
    if not math.isfinite(radius) or radius < 0:
        raise ValueError(f"radius must be a finite number >= 0, not {radius}")
    nothing = np.empty(0, dtype=np.int64)
    if not len(queries):
        return NearQueries(queries, radius, (0.0, 0.0), 1.0, (1, 1), np.full(1, NONE, dtype=np.int32),
                           np.full(1, FAR, dtype=np.uint8), nothing, nothing, nothing)
    cell = cell_size(queries, radius)
    margin = MARGIN * cell
    low, high = queries.min(axis=0), queries.max(axis=0)
    origin = (float32_below(low[0] - radius - 2 * cell), float32_below(low[1] - radius - 2 * cell))
    columns = int((high[0] + radius - origin[0]) / cell) + 4
    rows = int((high[1] + radius - origin[1]) / cell) + 4
    reach = radius + margin
    first_x = np.floor((queries[:, 0] - reach - origin[0]) / cell).astype(np.int64)
    first_y = np.floor((queries[:, 1] - reach - origin[1]) / cell).astype(np.int64)
    last_x = np.floor((queries[:, 0] + reach - origin[0]) / cell).astype(np.int64)
    last_y = np.floor((queries[:, 1] + reach - origin[1]) / cell).astype(np.int64)
    span = int(max((last_x - first_x).max(), (last_y - first_y).max())) + 1
    cells, owners, insides = [], [], []
    index = np.arange(len(queries), dtype=np.int64)
    for di in range(span):
        for dj in range(span):
            cx, cy = first_x + di, first_y + dj
            left, bottom = origin[0] + cx * cell, origin[1] + cy * cell
            dx = np.maximum(np.maximum(left - queries[:, 0], queries[:, 0] - (left + cell)), 0.0)
            dy = np.maximum(np.maximum(bottom - queries[:, 1], queries[:, 1] - (bottom + cell)), 0.0)
            touched = (cx <= last_x) & (cy <= last_y) & (dx * dx + dy * dy <= reach * reach)
            # the farthest point of the cell grown by the margin lies within the radius: no test needed
            fx = np.maximum(np.abs(queries[:, 0] - (left - margin)), np.abs(queries[:, 0] - (left + cell + margin)))
            fy = np.maximum(np.abs(queries[:, 1] - (bottom - margin)),
                            np.abs(queries[:, 1] - (bottom + cell + margin)))
            cells.append((cy * columns + cx)[touched])
            owners.append(index[touched])
            insides.append((fx * fx + fy * fy <= radius * radius * (1 - 1e-9))[touched])
    flat, who, inside = np.concatenate(cells), np.concatenate(owners), np.concatenate(insides)
    order = np.lexsort((who, flat))
    flat, who, inside = flat[order], who[order], inside[order]
    starts = np.flatnonzero(np.r_[True, flat[1:] != flat[:-1]])
    count = np.diff(np.r_[starts, len(flat)])
    contained = np.logical_or.reduceat(inside, starts)
    shared = (count > 1) & ~contained
    code = who[starts].copy()
    code[shared] = SHARED - np.arange(int(shared.sum()))
    code[contained] = INSIDE
    grid = np.full(rows * columns, NONE, dtype=np.int32)
    grid[flat[starts]] = code
    state = np.where(grid == NONE, FAR, np.where(grid == INSIDE, KEEP, TEST)).astype(np.uint8)
    return NearQueries(queries, radius, origin, cell, (rows, columns), grid, state, starts[shared], count[shared],
                       who)


class ChunkBinner:
    """Reusable buffers that bin a chunk's points into a :class:`NearQueries` grid and keep those within the radius."""

    def __init__(self, near: NearQueries, size: int, dtype: type[np.floating[Any]] = np.float64) -> None:
        self.near = near
        self.dtype = np.dtype(dtype)
        self.scaled = np.empty(size, self.dtype)
        self.ix, self.iy = np.empty(size, np.int32), np.empty(size, np.int32)
        self.states = np.empty(size, np.uint8)
        self.marked = np.empty(size, bool)

    def _bin(self, values: NDArray[Any], rounding: Rounding, axis: int, cells: NDArray[np.int32]) -> None:
        """Each value's cell along ``axis``, clipped to the grid (a NaN becomes an arbitrary cell, caught later)."""
        origin, inverse = self.near.origin[axis], 1.0 / self.near.cell
        target = self.scaled[:len(values)]
        if rounding.identity:
            np.subtract(values, self.dtype.type(origin), out=target)
            np.multiply(target, self.dtype.type(inverse), out=target)
        else:
            np.multiply(values, rounding.scale * inverse, out=target)
            np.add(target, (rounding.offset - origin) * inverse, out=target)
        np.clip(target, 0, self.near.shape[1 - axis] - 1, out=target)
        with np.errstate(invalid="ignore"):
            cells[:] = target

    def candidates(self, x: NDArray[Any], y: NDArray[Any], rx: Rounding = AS_STORED,
                   ry: Rounding = AS_STORED) -> tuple[Index, NDArray[np.uint8], NDArray[np.int32]]:
        """The points of the chunk in a marked cell, their cells' states (KEEP or TEST) and flat cell numbers."""
        n = len(x)
        ix, iy, states, marked = self.ix[:n], self.iy[:n], self.states[:n], self.marked[:n]
        self._bin(x, rx, 0, ix)
        self._bin(y, ry, 1, iy)
        iy *= self.near.shape[1]
        iy += ix
        self.near.state.take(iy, out=states, mode="clip")
        np.not_equal(states, FAR, out=marked)
        index = np.flatnonzero(marked)
        return index, states[index], iy[index]

    def keep(self, x: NDArray[Any], y: NDArray[Any], rx: Rounding = AS_STORED,
             ry: Rounding = AS_STORED) -> Index:
        """The indices of the chunk's points within the radius of some query (exact, on float64 positions)."""
        if self.near.empty:
            return np.empty(0, dtype=np.intp)
        index, states, cells = self.candidates(x, y, rx, ry)
        if not len(index):
            return index
        ok = states == KEEP
        test = np.flatnonzero(~ok)
        if len(test):
            chosen = index[test]
            cx = np.asarray(x[chosen], dtype=np.float64) * rx.scale + rx.offset
            cy = np.asarray(y[chosen], dtype=np.float64) * ry.scale + ry.offset
            ok[test] = self.near.within(cx, cy, self.near.code.take(cells[test], mode="clip"))
        kept = index[ok]
        if x.dtype.kind == "f":  # a NaN coordinate may have been binned into an inside cell
            kept = kept[np.isfinite(x[kept]) & np.isfinite(y[kept])]
        return kept
