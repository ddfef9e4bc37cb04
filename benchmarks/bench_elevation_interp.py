#!/usr/bin/env python3
"""What the elevation test's interpolation costs once the points are read: the local-Delaunay TIN against its floor.

    python benchmarks/bench_elevation_interp.py [--checkpoints 1000] [--density 50] [--radius 3] [--repeats 3]

SPEC "Speed and memory": 1000 checkpoints on a cloud of 50 points per m^2, once the
points are read, at most 1.5x the floor of one k-d tree query and one Delaunay of the 64
nearest points per checkpoint, measured in the same run.

The cloud is what the product reader hands over: the points within ``--radius`` metres of
each checkpoint (a disk at ``--density`` per m^2 around each), the checkpoints on a
jittered 10 m grid at UTM magnitudes (E 500,000+, N 4,500,000+), the ground a gentle
terrain. Timed, best of ``--repeats``:

- ``floor``: building the cKDTree of those points (a query needs its tree), one batched k=64 query for all
  checkpoints, and scipy's Delaunay of each checkpoint's 64 nearest (relative to it);
- ``tin``: :func:`tin_heights` (the same, plus its circumcircle test, barycentric
  height and slope plane), unclassified and classified (ground and vegetation);
- for reference, :func:`grid_heights` on a 0.5 m grid and :func:`plane_heights` on the cloud.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from affine import Affine
from scipy.spatial import Delaunay, cKDTree

from colmap_holdout.accuracy.elevation import grid_heights, plane_heights, tin_heights

E0, N0 = 500_000.0, 4_500_000.0
SPACING = 10.0
TARGET = 1.5


def best(function: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def terrain(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.asarray(100.0 + 2.0 * np.sin((x - E0) / 40.0) * np.cos((y - N0) / 55.0) + 0.02 * (x - E0))


def scene(count: int, density: float, radius: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Checkpoints (m, 2), the points within ``radius`` of them (n, 3), and a classification of those points."""
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(count))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), axis=-1).reshape(-1, 2)[:count] * SPACING
    queries = grid + rng.uniform(-2.0, 2.0, size=(count, 2)) + [E0 + SPACING, N0 + SPACING]
    per_disk = rng.poisson(density * math.pi * radius ** 2, count)
    centres = np.repeat(queries, per_disk, axis=0)
    angle = rng.uniform(0.0, 2.0 * math.pi, len(centres))
    distance = radius * np.sqrt(rng.uniform(0.0, 1.0, len(centres)))
    xy = centres + np.column_stack([distance * np.cos(angle), distance * np.sin(angle)])
    z = terrain(xy[:, 0], xy[:, 1])
    classes = np.where(rng.uniform(size=len(z)) < 0.7, 2, rng.integers(3, 6, len(z))).astype(np.uint8)
    z = np.where(classes == 2, z, z + rng.uniform(0.2, 6.0, len(z)))
    return queries, np.column_stack([xy, z]), classes


def floor(points: np.ndarray, queries: np.ndarray) -> None:
    """One k-d tree (built and queried once for all checkpoints) and one 64-point Delaunay per checkpoint."""
    tree = cKDTree(points[:, :2])
    _, indices = tree.query(queries, k=64)
    for query, nearest in zip(queries, indices, strict=True):
        Delaunay(points[nearest, :2] - query)


def floor_after_build(tree: Any, points: np.ndarray, queries: np.ndarray) -> None:
    """The floor without building the tree: the query and the Delaunays alone."""
    _, indices = tree.query(queries, k=64)
    for query, nearest in zip(queries, indices, strict=True):
        Delaunay(points[nearest, :2] - query)


def bench_interpolation(checkpoints: int = 1000, density: float = 50.0, radius: float = 3.0,
                        repeats: int = 3) -> bool:
    """The TIN, grid and plane heights against the floor, printed; whether the TIN is within its target."""
    args = argparse.Namespace(checkpoints=checkpoints, density=density, radius=radius, repeats=repeats)
    queries, points, classes = scene(args.checkpoints, args.density, args.radius)
    print(f"cloud: {len(points):,} points within {args.radius:g} m of {len(queries)} checkpoints at "
          f"{args.density:g} points/m^2 (E {queries[:, 0].min():,.0f}.., N {queries[:, 1].min():,.0f}..)")
    tree_build = best(lambda: cKDTree(points[:, :2]), args.repeats)
    base = best(lambda: floor(points, queries), args.repeats)
    built = cKDTree(points[:, :2])
    without_build = best(lambda: floor_after_build(built, points, queries), args.repeats)
    tin = best(lambda: tin_heights(points, queries, read_radius=args.radius), args.repeats)
    classified = best(lambda: tin_heights(points, queries, classification=classes, read_radius=args.radius),
                      args.repeats)
    heights = tin_heights(points, queries, read_radius=args.radius)
    measured = sum(reason is None for reason in heights.reasons)
    print(f"{'':>28} {'s':>7} {'x floor':>8}")
    print(f"{'floor':>28} {base:7.3f} {1.0:8.2f}   (tree build {tree_build:.3f} s, then query and 64-point "
          f"Delaunays {without_build:.3f} s)")
    print(f"{'tin_heights':>28} {tin:7.3f} {tin / base:8.2f}   ({measured} of {len(queries)} with a surface)")
    print(f"{'tin_heights, classified':>28} {classified:7.3f} {classified / base:8.2f}")
    cell = 0.5
    side = int((math.ceil(math.sqrt(len(queries))) + 2) * SPACING / cell)
    transform = Affine(cell, 0.0, E0, 0.0, -cell, N0 + side * cell)
    centres = np.arange(side) * cell + cell / 2
    values = terrain(E0 + centres[None, :], N0 + side * cell - centres[:, None])

    def windows() -> list[Any]:
        from dataclasses import dataclass

        @dataclass(frozen=True)
        class Window:
            row0: int
            col0: int
            values: np.ndarray

        found = []
        for x, y in queries:
            col, row = ~transform @ (x, y)
            c0, r0 = int(col) - 4, int(row) - 4
            found.append(Window(r0, c0, values[r0:r0 + 9, c0:c0 + 9]))
        return found

    blocks = windows()
    grid = best(lambda: grid_heights(transform, blocks, queries), args.repeats)
    plane = best(lambda: plane_heights(points[::10], queries), args.repeats)
    print(f"{'grid_heights (0.5 m grid)':>28} {grid:7.3f}")
    print(f"{'plane_heights (1/10 points)':>28} {plane:7.3f}")
    verdict = "within" if tin / base <= TARGET else "BEYOND"
    print(f"target: tin_heights at most {TARGET}x the floor: {tin / base:.2f}x, {verdict}")
    return tin / base <= TARGET


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoints", type=int, default=1000)
    parser.add_argument("--density", type=float, default=50.0, help="points per m^2")
    parser.add_argument("--radius", type=float, default=3.0, help="metres kept around each checkpoint")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    return 0 if bench_interpolation(args.checkpoints, args.density, args.radius, args.repeats) else 1


if __name__ == "__main__":
    sys.exit(main())
