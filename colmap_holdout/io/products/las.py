"""LAS and LAZ clouds, read in chunks (laspy's chunk iterator, lazrs for LAZ) keeping the points near the queries."""

from __future__ import annotations

import struct
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.io.products.cloud import CloudHeader, CloudPoints, stack_classes, stack_points
from colmap_holdout.io.products.extra import import_extra
from colmap_holdout.io.products.near import ChunkBinner, NearQueries, Rounding, near_queries

Array = NDArray[np.float64]

#: A LAS header's fields up to the VLR count (header size at 94, point offset at 96, VLR count at 100).
LAS_HEADER_FIELDS = 104
VLR_HEADER_BYTES = 54
#: Points per chunk: about 34 MB of point records for point format 3, and 24 MB of binning buffers.
CHUNK_POINTS = 1 << 20
STORED_DTYPE = "int32-scaled"


def check_las_header(path: Path, what: str = "--reference-surface") -> None:
    """Bad input when the header's VLR count or point-data offset cannot fit the file.

    laspy reads the VLRs one by one up to the count the header gives, so a corrupt count
    (up to 2^32) makes it spin instead of failing: these two fields are checked first.
    """
    with path.open("rb") as stream:
        head = stream.read(LAS_HEADER_FIELDS)
    if len(head) < LAS_HEADER_FIELDS or head[:4] != b"LASF":
        return  # laspy names what is wrong
    header_size, offset, n_vlrs = struct.unpack_from("<HII", head, 94)
    if offset > path.stat().st_size or n_vlrs * VLR_HEADER_BYTES > max(offset - header_size, 0):
        raise BadInputError(f"{what} {path}: not a readable LAS/LAZ file (corrupt header: {n_vlrs} "
                            f"VLRs and point data at byte {offset} in a {path.stat().st_size}-byte file)")


@contextmanager
def open_las(path: Path, what: str) -> Iterator[Any]:
    """laspy's reader of ``path``; an unreadable file (on opening or while reading) is bad input."""
    laspy = import_extra("laspy", what)
    if not path.is_file():
        raise BadInputError(f"{what} {path}: no such file")
    check_las_header(path, what)
    try:
        with laspy.open(str(path)) as reader:
            yield reader
    except (laspy.errors.LaspyException, OSError, ValueError, EOFError, RuntimeError) as exc:
        raise BadInputError(f"{what} {path}: not a readable LAS/LAZ file ({describe(exc)})") from None


def file_crs(path: Path, header: Any, what: str) -> Any:
    """The CRS of the WKT or GeoTIFF keys VLR (None without one); one that pyproj cannot read is bad input."""
    import laspy
    from pyproj.exceptions import CRSError

    try:
        return header.parse_crs()
    except (CRSError, laspy.errors.LaspyException, ValueError, TypeError, KeyError, UnicodeDecodeError) as exc:
        raise BadInputError(f"{what} {path}: its CRS cannot be read ({describe(exc)})") from None


def header_of(path: Path, header: Any, what: str) -> CloudHeader:
    """The :class:`CloudHeader` of a laspy header (its CRS from the WKT or GeoTIFF keys VLR)."""
    mins, maxs = header.mins, header.maxs
    return CloudHeader(path, file_crs(path, header, what), float(np.max(header.scales)), STORED_DTYPE,
                       int(header.point_count), (float(mins[0]), float(mins[1]), float(maxs[0]), float(maxs[1])))


def las_header(path: Path, *, what: str = "product") -> CloudHeader:
    """A LAS/LAZ file's header, without reading its points."""
    with open_las(path, what) as reader:
        return header_of(path, reader.header, what)


def las_chunks_near(reader: Any, near: NearQueries | None) -> Iterator[tuple[Array, NDArray[np.uint8]]]:
    """Per chunk, the (m, 3) float64 positions and classification of the points near the queries (all: None).

    Nothing is read when no query comes within the radius of the header's extent.
    """
    header = reader.header
    if near is not None and not near.box_is_near(header.mins[0], header.mins[1], header.maxs[0], header.maxs[1]):
        return
    scales, offsets = np.asarray(header.scales, float), np.asarray(header.offsets, float)
    rx, ry = Rounding(float(scales[0]), float(offsets[0])), Rounding(float(scales[1]), float(offsets[1]))
    size = max(1, min(CHUNK_POINTS, int(header.point_count)))
    binner = ChunkBinner(near, size) if near is not None else None
    for chunk in reader.chunk_iterator(size):
        raw_x, raw_y = chunk.X, chunk.Y
        keep = binner.keep(raw_x, raw_y, rx, ry) if binner is not None else slice(None)
        xyz = np.column_stack([raw_x[keep] * scales[0] + offsets[0], raw_y[keep] * scales[1] + offsets[1],
                               chunk.Z[keep] * scales[2] + offsets[2]])
        yield xyz, np.asarray(chunk.classification[keep], dtype=np.uint8)


def read_las_points(path: Path, near: NearQueries | None, what: str) -> tuple[CloudHeader, Array, NDArray[np.uint8]]:
    """A LAS/LAZ file's header, and its points near the queries with their classification."""
    parts, classes = [], []
    with open_las(path, what) as reader:
        header = header_of(path, reader.header, what)
        for xyz, classification in las_chunks_near(reader, near):
            parts.append(xyz)
            classes.append(classification)
    return header, stack_points(parts), stack_classes(classes)


def read_las_near(path: Path, queries_xy: Array | None, radius: float, *, what: str = "product") -> CloudPoints:
    """A LAS/LAZ file's points within ``radius`` of some query (all of them with ``queries_xy`` None)."""
    near = None if queries_xy is None else near_queries(queries_xy, radius)
    header, xyz, classification = read_las_points(path, near, what)
    return CloudPoints.of(header, xyz, classification)
