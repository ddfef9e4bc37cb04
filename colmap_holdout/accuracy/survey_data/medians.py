"""Per-group medians of a flat array in a few sorts of short rows (no per-group Python loop).

The groups are laid out as padded rows of a buffer: groups of similar size share a row
width (widths grow by at most :data:`WIDTH_RATIO`), the padding is ``+inf``, and one
in-place ``sort(axis=1)`` per width orders every group of that width at once. The median
is then read at each row's middle, exactly as ``np.median`` computes it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.int64]

#: Groups share a row width while their sizes are within this ratio (the padding wasted is below it).
WIDTH_RATIO = 1.25


def padded_rows(counts: Index) -> tuple[Index, list[tuple[int, int, int]], int]:
    """Each non-empty group's row start in a padded buffer, the (start, rows, width) of each width's block, its size."""
    size_class = np.floor(np.log(np.maximum(counts, 1)) / np.log(WIDTH_RATIO)).astype(np.int64)
    order = np.argsort(size_class)
    _, first, members = np.unique(size_class[order], return_index=True, return_counts=True)
    offsets = np.zeros(len(counts), dtype=np.int64)
    blocks, start = [], 0
    for begin, rows in zip(first.tolist(), members.tolist(), strict=True):
        groups = order[begin:begin + rows]
        width = int(counts[groups].max())
        offsets[groups] = start + width * np.arange(rows)
        blocks.append((start, rows, width))
        start += rows * width
    return offsets, blocks, start


def group_medians(groups: Index, values: Array, n_groups: int) -> Array:
    """The median of the finite ``values`` within each group ``0 .. n_groups - 1`` (NaN for an empty group)."""
    finite = np.isfinite(values)
    if not finite.all():
        groups, values = groups[finite], values[finite]
    result = np.full(n_groups, np.nan)
    if not values.size:
        return result
    if np.any(groups[1:] < groups[:-1]):
        order = np.argsort(groups)
        groups, values = groups[order], values[order]
    counts = np.bincount(groups, minlength=n_groups).astype(np.int64)
    filled = np.flatnonzero(counts)
    offsets, blocks, size = padded_rows(counts[filled])
    row_start = np.zeros(n_groups, dtype=np.int64)
    row_start[filled] = offsets
    buffer = np.full(size, np.inf)
    # Groups are contiguous: value k of a group starting at s goes to its row start + (k - s).
    group_start = np.cumsum(counts) - counts
    buffer[np.repeat(row_start - group_start, counts) + np.arange(len(values))] = values
    for start, rows, width in blocks:
        buffer[start:start + rows * width].reshape(rows, width).sort(axis=1)
    base, n = offsets, counts[filled]
    result[filled] = 0.5 * (buffer[base + (n - 1) // 2] + buffer[base + n // 2])
    return result
