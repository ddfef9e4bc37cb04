"""Decoding COLMAP's BLOB columns to numpy arrays, and encoding them back.

Keypoints are float32 ``rows x cols`` (cols 2, 4 or 6); descriptors are uint8 (SIFT) or
float32 (learned features) ``rows x cols``; matches and two-view inliers are uint32
``rows x 2`` pairs of keypoint indices; F, E, H are row-major float64 3x3.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError

MatchArray = NDArray[np.uint32]


def _decode(data: bytes | None, rows: int, cols: int, dtype: type[np.generic], what: str) -> NDArray[np.generic]:
    if rows == 0 or data is None:
        return np.zeros((0, cols), dtype=dtype)
    array = np.frombuffer(data, dtype=dtype)
    if array.size != rows * cols:
        raise BadInputError(f"corrupt {what} blob: {array.size} values for {rows} x {cols}")
    return array.reshape(rows, cols)


def decode_keypoints(rows: int, cols: int, data: bytes | None) -> NDArray[np.float32]:
    """A keypoints blob as an ``(rows, cols)`` float32 array (x, y first)."""
    return _decode(data, rows, cols, np.float32, "keypoints")  # type: ignore[return-value]


def decode_descriptors(rows: int, cols: int, data: bytes | None) -> NDArray[np.generic]:
    """A descriptors blob: uint8 when one byte per value (SIFT), float32 when four."""
    if data is not None and rows * cols and len(data) == 4 * rows * cols:
        return _decode(data, rows, cols, np.float32, "descriptors")
    return _decode(data, rows, cols, np.uint8, "descriptors")


def decode_matches(rows: int, cols: int, data: bytes | None) -> MatchArray:
    """A matches or two-view inliers blob as an ``(rows, 2)`` uint32 array."""
    if rows and cols != 2:
        raise BadInputError(f"corrupt matches blob: {cols} columns (expected 2)")
    return _decode(data, rows, 2, np.uint32, "matches")  # type: ignore[return-value]


def encode_matches(matches: MatchArray) -> bytes:
    """The blob of an ``(n, 2)`` array of keypoint-index pairs."""
    return np.ascontiguousarray(matches, dtype=np.uint32).tobytes()


def decode_matrix(data: bytes | None, shape: tuple[int, ...]) -> NDArray[np.float64] | None:
    """A float64 blob (F, E, H, qvec, tvec) of the given shape, or None when absent."""
    if data is None:
        return None
    array = np.frombuffer(data, dtype=np.float64)
    if array.size != int(np.prod(shape)):
        raise BadInputError(f"corrupt matrix blob: {array.size} values for shape {shape}")
    return array.reshape(shape)
