"""A model's observations and 3D points as flat numpy arrays.

The binary ``images.bin`` and ``points3D.bin`` are decoded directly, which is one to two
orders of magnitude faster than walking pycolmap's per-point objects. Any other model
(text, or binary files that disagree with what pycolmap loaded) is read through pycolmap.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
from numpy.typing import NDArray

INVALID_POINT3D = np.uint64(2**64 - 1)
POINT2D_WORDS = 3  # x f64, y f64, point3D_id u64: read as three little-endian u64 words
IMAGE_ID = struct.Struct("<I")
IMAGE_HEADER_BYTES = 4 + 7 * 8 + 4  # image_id u32, qvec 4 f64, tvec 3 f64, camera_id u32
POINT3D_HEADER_BYTES = 51  # id u64, xyz 3 f64, rgb 3 u8, error f64, track length u64
TRACK_LENGTH = struct.Struct("<Q")
DECODE_ERRORS = (ValueError, struct.error, OSError, IndexError)
XYZ_OFFSETS = np.array([8, 16, 24])  # x, y, z f64 after the u64 id of a points3D.bin record


@dataclass(frozen=True)
class Observations:
    """Observation ``k`` is pixel ``xy[k]`` of image ``image_ids[k]`` seeing point ``point_ids[k]``.

    The rows come image after image (``spans``); ``xy`` may be a strided view of the records
    decoded from ``images.bin`` (read it, do not write it).
    """

    image_ids: NDArray[np.int64]
    point_ids: NDArray[np.int64]
    xy: NDArray[np.float64]
    spans: dict[int, tuple[int, int]]

    def of_image(self, image_id: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Point ids and pixels of one image's observations."""
        start, end = self.spans.get(image_id, (0, 0))
        return self.point_ids[start:end], self.xy[start:end]


@dataclass(frozen=True)
class PointTable:
    """3D point positions, by sorted point id."""

    ids: NDArray[np.int64]
    xyz: NDArray[np.float64]

    def index_of(self, point_ids: NDArray[np.int64]) -> NDArray[np.intp]:
        """Rows of the given points; a missing id is an error."""
        index = rows_of(self.ids, point_ids)
        if len(point_ids) and index.min() < 0:
            raise KeyError("observation of a 3D point that the model does not hold")
        return index


#: Ids are looked up in a table indexed by id while it is at most this many times longer than the ids.
DENSE_IDS = 4


def rows_of(sorted_ids: NDArray[np.int64], queries: NDArray[np.int64]) -> NDArray[np.intp]:
    """The row of each query in the sorted, non-negative ``sorted_ids`` (-1 where it is absent).

    A table indexed by id (one gather) when the ids are dense, as COLMAP's are; else a binary search.
    """
    if not len(queries) or not len(sorted_ids):
        return np.full(len(queries), -1, dtype=np.intp)
    top = max(int(sorted_ids[-1]), int(queries.max()))
    if int(queries.min()) >= 0 and top < DENSE_IDS * len(sorted_ids) + 1024:
        table = np.full(top + 1, -1, dtype=np.intp)
        table[sorted_ids] = np.arange(len(sorted_ids))
        return table[queries]
    index = np.minimum(np.searchsorted(sorted_ids, queries), len(sorted_ids) - 1)
    return np.where(sorted_ids[index] == queries, index, -1)


def sorted_table(ids: NDArray[np.int64], xyz: NDArray[np.float64]) -> PointTable:
    """A :class:`PointTable` from unordered ids and positions."""
    order = np.argsort(ids, kind="stable")
    return PointTable(ids[order], xyz[order])


def unaligned_words(data: bytes, dtype: str) -> NDArray[Any]:
    """A read-only view of ``data`` holding one ``dtype`` value at every byte offset (index it by offset)."""
    size = np.dtype(dtype).itemsize
    return np.ndarray((max(len(data) - size + 1, 0),), dtype=dtype, buffer=data, strides=(1,))


def decode_images_bin(path: Path, registered: set[int]) -> Observations:
    """Decode the observations of the registered images from ``images.bin`` (COLMAP 3.x/4.x layout).

    The records of the registered images are copied into one array once; the pixels are a
    view of it (two of its three 8-byte words per record), the point ids a copy of the third.
    """
    data = path.read_bytes()
    view = memoryview(data)
    (count,) = struct.unpack_from("<Q", data, 0)
    offset = 8
    chunks: list[memoryview] = []
    image_ids: list[int] = []
    sizes: list[int] = []
    for _ in range(count):
        (image_id,) = IMAGE_ID.unpack_from(data, offset)
        offset = data.index(b"\x00", offset + IMAGE_HEADER_BYTES) + 1
        (n_points,) = TRACK_LENGTH.unpack_from(data, offset)
        offset += 8
        end = offset + 8 * POINT2D_WORDS * n_points
        if image_id in registered:
            chunks.append(view[offset:end])
            image_ids.append(image_id)
            sizes.append(n_points)
        offset = end
    if offset != len(data):  # also what catches a record cut short: its slice would end early
        raise ValueError(f"{path}: {len(data) - offset} bytes left after {count} images")
    records = np.frombuffer(bytearray().join(chunks), dtype="<u8").reshape(-1, POINT2D_WORDS)
    observed = records[:, 2] != INVALID_POINT3D
    counts = np.asarray(sizes, dtype=np.int64)
    if not observed.all():
        counts = np.bincount(np.repeat(np.arange(len(chunks)), sizes)[observed], minlength=len(chunks))
        records = records[observed]
    point_ids = np.ascontiguousarray(records[:, 2]).view("<i8")  # contiguous: every caller reads them all
    return grouped(image_ids, counts, point_ids, records.view("<f8")[:, :2])


def grouped(image_ids: list[int], counts: NDArray[np.int64], point_ids: NDArray[np.int64],
            xy: NDArray[np.float64]) -> Observations:
    """Observations stored image after image, ``counts[k]`` of them for ``image_ids[k]``."""
    ends = np.cumsum(counts, dtype=np.int64)
    spans = {image_id: (end - n, end) for image_id, n, end in zip(image_ids, counts.tolist(), ends.tolist(),
                                                                   strict=True)}
    owner = np.repeat(np.asarray(image_ids, dtype=np.int64), counts)
    return Observations(owner, point_ids, np.asarray(xy, dtype=np.float64).reshape(-1, 2), spans)


def id_counts(ids: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The distinct ids, ascending, and how often each occurs (``np.unique``; a count by id when they are dense)."""
    if len(ids) and int(ids.min()) >= 0 and int(ids.max()) < DENSE_IDS * len(ids) + 1024:
        counts = np.bincount(ids)
        present = np.flatnonzero(counts)
        return present.astype(np.int64), counts[present].astype(np.int64)
    distinct, counts = np.unique(ids, return_counts=True)
    return distinct, counts.astype(np.int64)


def record_starts_in_id_order(data: bytes, observations: Observations) -> tuple[NDArray[np.int64],
                                                                               NDArray[np.int64]] | None:
    """Record offsets and ids of ``points3D.bin`` if it stores the points by ascending id (as COLMAP
    writes them), with track lengths equal to the observation counts; None if not."""
    ids, lengths = id_counts(observations.point_ids)
    sizes = POINT3D_HEADER_BYTES + 8 * lengths
    if len(ids) == 0 or 8 + int(sizes.sum()) != len(data):
        return None
    starts = np.empty(len(ids), dtype=np.int64)
    starts[0] = 8
    np.cumsum(sizes[:-1], out=starts[1:])
    starts[1:] += 8
    words = unaligned_words(data, "<i8")
    if not (np.array_equal(words[starts], ids) and np.array_equal(words[starts + 43], lengths)):
        return None
    return starts, ids


def record_starts_by_scan(data: bytes) -> NDArray[np.int64]:
    """Record offsets of ``points3D.bin`` found by walking every record header."""
    (count,) = struct.unpack_from("<Q", data, 0)
    starts = []
    offset = 8
    for _ in range(count):
        starts.append(offset)
        offset += POINT3D_HEADER_BYTES + 8 * TRACK_LENGTH.unpack_from(data, offset + 43)[0]
    if offset != len(data):
        raise ValueError(f"points3D.bin: {len(data) - offset} bytes left after {count} points")
    return np.asarray(starts, dtype=np.int64)


def decode_points3D_bin(path: Path, observations: Observations | None = None) -> PointTable:
    """Decode point ids and positions from ``points3D.bin``, skipping the tracks.

    With the model's observations the record offsets follow from the track lengths
    (verified against the file); otherwise every header is walked.
    """
    data = path.read_bytes()
    xyz_at = unaligned_words(data, "<f8")
    found = record_starts_in_id_order(data, observations) if observations is not None else None
    if found is not None:
        starts, ids = found
        return PointTable(ids, xyz_at[starts[:, None] + XYZ_OFFSETS])
    starts = record_starts_by_scan(data)
    return sorted_table(unaligned_words(data, "<i8")[starts], xyz_at[starts[:, None] + XYZ_OFFSETS])


def observations_from_objects(reconstruction: pycolmap.Reconstruction) -> Observations:
    """The observation table built through pycolmap's objects (any model format)."""
    image_ids = sorted(reconstruction.reg_image_ids())
    per_image = [reconstruction.image(i).get_observation_points2D() for i in image_ids]
    point_ids = np.array([p.point3D_id for points in per_image for p in points], dtype=np.int64)
    xy = np.array([p.xy for points in per_image for p in points], dtype=np.float64)
    return grouped(image_ids, np.array([len(p) for p in per_image], dtype=np.int64), point_ids, xy)


def points_from_objects(reconstruction: pycolmap.Reconstruction) -> PointTable:
    """The point table built through pycolmap's objects."""
    ids = np.fromiter(reconstruction.points3D.keys(), dtype=np.int64, count=reconstruction.num_points3D())
    xyz = np.array([reconstruction.point3D(int(i)).xyz for i in ids], dtype=np.float64).reshape(-1, 3)
    return sorted_table(ids, xyz)


def load_tables(reconstruction: pycolmap.Reconstruction,
                model_path: Path | None) -> tuple[Observations, PointTable]:
    """Fast binary decoding where it agrees with pycolmap's model, otherwise pycolmap's objects."""
    if model_path is not None and (model_path / "images.bin").is_file() and (model_path / "points3D.bin").is_file():
        try:
            observations = decode_images_bin(model_path / "images.bin", set(reconstruction.reg_image_ids()))
            points = decode_points3D_bin(model_path / "points3D.bin", observations)
        except DECODE_ERRORS:
            pass
        else:
            if (len(observations.point_ids) == reconstruction.compute_num_observations()
                    and len(points.ids) == reconstruction.num_points3D()):
                return observations, points
    return observations_from_objects(reconstruction), points_from_objects(reconstruction)
