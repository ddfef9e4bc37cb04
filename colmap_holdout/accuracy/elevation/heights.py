"""A surface's heights at the checkpoints: one entry per checkpoint, with the reason where there is none.

Every surface (the 3D points' plane, a cloud's triangle, a grid's four cells) answers
with :class:`SurfaceHeights`. Lengths given in metres are converted to the surface's
units with :class:`SurfaceUnits` (a CRS in feet); slopes are fractions (rise over run,
both in metres).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.planes import Plane

Array = NDArray[np.float64]

DEFAULT_MAX_EDGE_M = 1.0
#: A cloud's or a grid's slope comes from the points within max(this, ``--max-edge``) metres.
SLOPE_RADIUS_M = 1.0


@dataclass(frozen=True)
class SurfaceUnits:
    """Metres per unit of the surface's horizontal coordinates and of its heights (0.3048 for feet)."""

    horizontal_m: float = 1.0
    vertical_m: float = 1.0

    def length(self, metres: float) -> float:
        """A horizontal length in metres, in the surface's horizontal unit."""
        return metres / self.horizontal_m

    def slope(self, plane: Plane) -> float:
        """The plane's slope as a fraction of metres over metres."""
        return plane.gradient * self.vertical_m / self.horizontal_m


METRES = SurfaceUnits()


@dataclass(frozen=True)
class SurfaceHeights:
    """Per checkpoint: the surface height (its vertical unit; NaN: none), the slope, the points used, why not.

    ``reasons[i]`` says why checkpoint i has no surface (None where it has one);
    ``notes[i]`` says how its height was taken where that needs saying (ground points only).
    """

    z: Array
    slope: Array
    n_used: NDArray[np.int64]
    reasons: tuple[str | None, ...]
    notes: tuple[str | None, ...]

    def __len__(self) -> int:
        return len(self.z)


@dataclass
class HeightsBuilder:
    """Collects one answer per checkpoint, then freezes them as :class:`SurfaceHeights`."""

    count: int

    def __post_init__(self) -> None:
        self.z = np.full(self.count, np.nan)
        self.slope = np.full(self.count, np.nan)
        self.n_used = np.zeros(self.count, dtype=np.int64)
        self.reasons: list[str | None] = [None] * self.count
        self.notes: list[str | None] = [None] * self.count

    def height(self, index: int, z: float, slope: float, n_used: int, note: str | None = None) -> None:
        """Checkpoint ``index`` has a surface height."""
        self.z[index], self.slope[index], self.n_used[index], self.notes[index] = z, slope, n_used, note

    def none(self, index: int, reason: str, note: str | None = None) -> None:
        """Checkpoint ``index`` has no surface, for ``reason``."""
        self.reasons[index], self.notes[index] = reason, note

    def build(self) -> SurfaceHeights:
        return SurfaceHeights(self.z, self.slope, self.n_used, tuple(self.reasons), tuple(self.notes))


def as_queries(queries_xy: Array | Sequence[Sequence[float]]) -> Array:
    """The checkpoints as a float64 (m, 2) array."""
    return np.asarray(queries_xy, dtype=np.float64).reshape(-1, 2)
