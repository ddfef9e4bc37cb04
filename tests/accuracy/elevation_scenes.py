"""Exact synthetic surfaces for the elevation test: a sloped plane and a smooth terrain at UTM magnitudes.

Clouds are the surfaces sampled at seeded random positions (50 points per m^2 by
default), grids their values at rasterio-style cell centres, and checkpoints seeded
positions whose surveyed heights are the true height minus a seeded offset, so that on
an exact surface ``dz = surface - checkpoint`` is the offset itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from affine import Affine
from numpy.typing import NDArray

Array = NDArray[np.float64]
Height = Callable[[Array, Array], Array]

#: The south-west corner of the scene (UTM 33N metres) and its side.
E0, N0 = 512_000.0, 4_512_000.0
SIZE = 40.0
#: The plane's gradients: 4% east, -2.5% north.
GRADIENT = (0.04, -0.025)


def plane(gx: float = GRADIENT[0], gy: float = GRADIENT[1]) -> Height:
    """``z = 120 + gx (x - E0) + gy (y - N0)``."""
    def z(x: Array, y: Array) -> Array:
        return np.asarray(120.0 + gx * (x - E0) + gy * (y - N0), dtype=np.float64)
    return z


def terrain(x: Array, y: Array) -> Array:
    """A smooth rolling terrain: slopes up to about 9%."""
    return np.asarray(120.0 + np.sin((x - E0) / 15.0) * np.cos((y - N0) / 20.0) + 0.01 * (x - E0), dtype=np.float64)


def cloud(height: Height, density: float = 50.0, seed: int = 1, size: float = SIZE) -> Array:
    """(n, 3) points at seeded random positions over the scene, on the surface."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, size, size=(int(density * size * size), 2)) + [E0, N0]
    return np.column_stack([xy, height(xy[:, 0], xy[:, 1])])


@dataclass(frozen=True)
class Window:
    """A block of grid cells as the product reader hands it (nodata as NaN)."""

    row0: int
    col0: int
    values: Array


@dataclass(frozen=True)
class Grid:
    """A north-up grid of the surface's values at its cell centres."""

    transform: Affine
    values: Array

    def windows(self, queries: Array, radius: float) -> list[Window | None]:
        """The cells within ``radius`` of each query, or None where the query is off the grid."""
        rows, cols = self.values.shape
        cell = self.transform.a
        found: list[Window | None] = []
        for x, y in queries:
            col, row = ~self.transform @ (x, y)
            if not (0 <= col <= cols and 0 <= row <= rows):
                found.append(None)
                continue
            c0, c1 = max(0, math.floor(col - radius / cell) - 1), min(cols, math.ceil(col + radius / cell) + 1)
            r0, r1 = max(0, math.floor(row - radius / cell) - 1), min(rows, math.ceil(row + radius / cell) + 1)
            found.append(Window(r0, c0, self.values[r0:r1, c0:c1].copy()))
        return found


def grid(height: Height, cell: float = 0.5, size: float = SIZE) -> Grid:
    """The surface on a north-up grid of ``cell`` metres over the scene (top-left corner at (E0, N0 + size))."""
    count = int(round(size / cell))
    transform = Affine(cell, 0.0, E0, 0.0, -cell, N0 + size)
    centres = np.arange(count) + 0.5
    x = E0 + cell * centres[None, :]
    y = N0 + size - cell * centres[:, None]
    return Grid(transform, height(np.broadcast_to(x, (count, count)), np.broadcast_to(y, (count, count))))


def checkpoints(height: Height, count: int = 40, seed: int = 7, margin: float = 3.0,
                size: float = SIZE) -> tuple[Array, Array, Array]:
    """Seeded (m, 2) positions inside the scene, surveyed heights, and the offsets ``true - surveyed``."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(margin, size - margin, size=(count, 2)) + [E0, N0]
    offsets = rng.normal(0.01, 0.03, size=count)
    return xy, height(xy[:, 0], xy[:, 1]) - offsets, offsets
