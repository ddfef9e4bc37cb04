"""PLY clouds (COLMAP's ``dense/fused.ply``), memory-mapped with plyfile and scanned in chunks.

A PLY names no CRS and stores float coordinates; the float step at its largest
|coordinate| is its resolution (0.5 m for float32 at a UTM northing of 5,188,176). Its
bounds and that step need one pass over the points, made together with the selection.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.io.products.cloud import CloudHeader, CloudPoints, stack_classes, stack_points
from colmap_holdout.io.products.extra import import_extra
from colmap_holdout.io.products.near import ChunkBinner, NearQueries, near_queries

Array = NDArray[np.float64]

#: Points per chunk (measured: 2^17 is faster than 2^15 or 2^19, and lets two threads overlap).
CHUNK_POINTS = 1 << 17
#: Threads that scan a file of at least THREADED_POINTS points (each over its share of the chunks).
THREADS = max(1, min(2, os.cpu_count() or 1))
THREADED_POINTS = 1 << 21
AXES = ("x", "y", "z")


def open_vertices(path: Path, what: str) -> NDArray[Any]:
    """The vertex element's records, memory-mapped read-only where plyfile can (binary, no list property)."""
    plyfile = import_extra("plyfile", what)
    if not path.is_file():
        raise BadInputError(f"{what} {path}: no such file")
    try:
        data = plyfile.PlyData.read(str(path), mmap="r")
        vertices = data["vertex"].data
    except KeyError:
        raise BadInputError(f"{what} {path}: a PLY without a vertex element") from None
    except (plyfile.PlyParseError, ValueError, OSError, EOFError, TypeError, IndexError) as exc:
        raise BadInputError(f"{what} {path}: not a readable PLY file ({describe(exc)})") from None
    names = vertices.dtype.names or ()
    missing = [axis for axis in AXES if axis not in names]
    if missing:
        raise BadInputError(f"{what} {path}: a PLY whose vertices have no {', '.join(missing)} property")
    kinds = {vertices.dtype[axis].kind for axis in AXES}
    if not kinds <= {"f", "i", "u"}:
        raise BadInputError(f"{what} {path}: a PLY with non-numeric vertex coordinates")
    return vertices


def coordinate_step(dtype: np.dtype[Any], largest: float) -> float:
    """The spacing of ``dtype`` at ``largest`` (1 for an integer type)."""
    if dtype.kind != "f":
        return 1.0
    return float(np.spacing(dtype.type(largest)))


def stored_dtype(vertices: NDArray[Any]) -> str:
    """The coarsest coordinate type: "float32" when any axis is float32, else "float64" or the integer type."""
    dtypes = [vertices.dtype[axis] for axis in AXES]
    floats = [d for d in dtypes if d.kind == "f"]
    coarsest = min(floats, key=lambda d: d.itemsize) if floats else dtypes[0]
    return np.dtype(coarsest.newbyteorder("=")).name


class Extent:
    """The running min and max of each axis over the chunks (NaN ignored)."""

    def __init__(self) -> None:
        self.low = np.full(3, np.inf)
        self.high = np.full(3, -np.inf)

    def add(self, axis: int, values: NDArray[Any]) -> None:
        if not len(values):
            return
        low, high = values.min(), values.max()
        if np.isnan(low) or np.isnan(high):
            finite = values[np.isfinite(values)]
            if not len(finite):
                return
            low, high = finite.min(), finite.max()
        self.low[axis] = min(self.low[axis], float(low))
        self.high[axis] = max(self.high[axis], float(high))

    def header(self, path: Path, vertices: NDArray[Any]) -> CloudHeader:
        seen = bool(np.isfinite(self.low).all())
        steps = [coordinate_step(vertices.dtype[axis], max(abs(self.low[i]), abs(self.high[i])))
                 for i, axis in enumerate(AXES)] if seen else []
        bounds = (float(self.low[0]), float(self.low[1]), float(self.high[0]), float(self.high[1])) if seen \
            else (np.nan, np.nan, np.nan, np.nan)
        return CloudHeader(path, None, max(steps) if steps else None, stored_dtype(vertices), len(vertices), bounds)


def scan_range(vertices: NDArray[Any], start: int, stop: int, near: NearQueries | None, keep: bool
               ) -> tuple[Extent, list[Array], list[NDArray[np.uint8]]]:
    """Vertices ``start:stop`` chunk by chunk: their extent, and the points kept with their classification."""
    classified = "classification" in (vertices.dtype.names or ())
    size = max(1, min(CHUNK_POINTS, stop - start))
    buffers = [np.empty(size, vertices.dtype[axis].newbyteorder("=")) for axis in AXES]
    binner = ChunkBinner(near, size, np.float32 if buffers[0].dtype == np.float32 else np.float64) \
        if near is not None and keep else None
    extent, parts, classes = Extent(), [], []
    for first in range(start, stop, size):
        chunk = vertices[first:min(first + size, stop)]
        columns = [buffer[:len(chunk)] for buffer in buffers]
        for axis, (name, column) in enumerate(zip(AXES, columns, strict=True)):
            column[:] = chunk[name]
            extent.add(axis, column)
        if not keep:
            continue
        index = binner.keep(columns[0], columns[1]) if binner is not None else slice(None)
        parts.append(np.column_stack([column[index].astype(np.float64) for column in columns]))
        if classified:
            classes.append(np.asarray(chunk["classification"][index], dtype=np.uint8))
    return extent, parts, classes


def scan_ply(path: Path, near: NearQueries | None, keep: bool, what: str
             ) -> tuple[CloudHeader, Array, NDArray[np.uint8] | None]:
    """One pass over the vertices: the header (bounds, resolution) and the points kept (near, all, or none).

    A large file is scanned by :data:`THREADS` threads, each over its share of the chunks
    (numpy releases the GIL in each array operation); the pieces join in file order.
    """
    vertices = open_vertices(path, what)
    n = len(vertices)
    threads = THREADS if n >= THREADED_POINTS else 1
    edges = [n * k // threads // CHUNK_POINTS * CHUNK_POINTS for k in range(threads)] + [n]
    if threads == 1:
        scans = [scan_range(vertices, 0, n, near, keep)]
    else:
        with ThreadPoolExecutor(threads) as pool:
            scans = list(pool.map(lambda k: scan_range(vertices, edges[k], edges[k + 1], near, keep), range(threads)))
    extent = Extent()
    for part, _, _ in scans:
        extent.low, extent.high = np.minimum(extent.low, part.low), np.maximum(extent.high, part.high)
    classified = "classification" in (vertices.dtype.names or ())
    xyz = stack_points([piece for _, parts, _ in scans for piece in parts])
    classes = stack_classes([piece for _, _, pieces in scans for piece in pieces]) if classified else None
    return extent.header(path, vertices), xyz, classes


def ply_header(path: Path, *, what: str = "product") -> CloudHeader:
    """A PLY's header: its bounds and resolution come from one pass over its points."""
    return scan_ply(path, None, False, what)[0]


def read_ply_near(path: Path, queries_xy: Array | None, radius: float, *, what: str = "product") -> CloudPoints:
    """A PLY's points within ``radius`` of some query (all of them with ``queries_xy`` None)."""
    near = None if queries_xy is None else near_queries(queries_xy, radius)
    header, xyz, classification = scan_ply(path, near, True, what)
    return CloudPoints.of(header, xyz, classification)
