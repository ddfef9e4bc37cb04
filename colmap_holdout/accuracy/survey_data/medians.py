"""Per-group medians of a flat array in a few sorts of short rows (no per-group Python loop).

The groups are laid out as padded rows of a buffer: groups of similar size share a row
width (widths grow by at most :data:`WIDTH_RATIO`), the padding is ``+inf``, and one
in-place ``sort(axis=1)`` per width orders every group of that width at once. The median
is then read at each row's middle, exactly as ``np.median`` computes it. A
:class:`GroupLayout` is computed once per grouping and serves every array grouped alike.
"""

from __future__ import annotations

from dataclasses import dataclass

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


def group_counts(groups: Index, n_groups: int) -> tuple[Index | None, Index]:
    """The stable order that makes ``groups`` contiguous (None when they already are) and each group's size."""
    if np.any(groups[1:] < groups[:-1]):
        order = np.argsort(groups, kind="stable")
        return order, np.bincount(groups, minlength=n_groups).astype(np.int64)
    bounds = np.searchsorted(groups, np.arange(n_groups + 1))
    return None, np.diff(bounds).astype(np.int64)


@dataclass(frozen=True)
class GroupLayout:
    """Where each value of a grouping goes in the padded buffer, and where each group's row starts."""

    n_groups: int
    order: Index | None
    counts: Index
    row_start: Index
    destination: Index
    blocks: list[tuple[int, int, int]]
    size: int

    @classmethod
    def of(cls, groups: Index, n_groups: int) -> GroupLayout:
        """The layout of ``groups`` (values ``0 .. n_groups - 1``, in any order)."""
        return cls.arranged(*group_counts(groups, n_groups))

    @classmethod
    def arranged(cls, order: Index | None, counts: Index) -> GroupLayout:
        """The layout of groups of these sizes, contiguous once in ``order`` (None: already contiguous)."""
        filled = np.flatnonzero(counts)
        offsets, blocks, size = padded_rows(counts[filled])
        row_start = np.zeros(len(counts), dtype=np.int64)
        row_start[filled] = offsets
        # Groups are contiguous once ordered: value k of a group starting at s goes to its row start + (k - s).
        group_start = np.cumsum(counts) - counts
        destination = np.repeat(row_start - group_start, counts) + np.arange(int(counts.sum()))
        return cls(len(counts), order, counts, row_start, destination, blocks, size)

    def medians(self, values: Array) -> Array:
        """The median of the finite ``values`` (laid out as the groups were) within each group; NaN for none."""
        finite = np.isfinite(values)
        if not finite.all():
            groups = np.repeat(np.arange(self.n_groups), self.counts)
            ordered = values if self.order is None else values[self.order]
            keep = finite if self.order is None else finite[self.order]
            return GroupLayout.of(groups[keep], self.n_groups).medians(ordered[keep])
        result = np.full(self.n_groups, np.nan)
        filled = np.flatnonzero(self.counts)
        if not filled.size:
            return result
        buffer = np.full(self.size, np.inf)
        buffer[self.destination] = values if self.order is None else values[self.order]
        for start, rows, width in self.blocks:
            buffer[start:start + rows * width].reshape(rows, width).sort(axis=1)
        base, n = self.row_start[filled], self.counts[filled]
        result[filled] = 0.5 * (buffer[base + (n - 1) // 2] + buffer[base + n // 2])
        return result


def group_medians(groups: Index, values: Array, n_groups: int) -> Array:
    """The median of the finite ``values`` within each group ``0 .. n_groups - 1`` (NaN for an empty group)."""
    return GroupLayout.of(groups, n_groups).medians(values)
