"""A dense cloud as a surface: the Delaunay triangle that holds each checkpoint, found locally.

SPEC "Surfaces tested", 2. Qhull loses precision at UTM magnitudes, so each checkpoint's
triangle comes from the Delaunay triangulation (scipy) of its nearest points in
coordinates relative to it: the 64 nearest, doubled until the holding triangle's
circumcircle lies within the farthest of them. No other cloud point can then lie in that
circle, so the triangle is the full triangulation's. The height is barycentric in it.

- A triangle with an edge longer than ``max_edge_m`` gives no surface, as does a
  checkpoint outside every triangle. Once the points known around a checkpoint reach
  ``max_edge_m``, a local triangle that is missing or has a long edge is final: a holding
  triangle with short edges has all its corners within ``max_edge_m`` of the checkpoint,
  so it is among them.
- The reader keeps only the points within ``read_radius`` of some checkpoint: a
  circumcircle that leaves that disk is "too sparse".
- Where the cloud is classified and has ground (class 2) points within 3 x ``max_edge_m``
  of a checkpoint, only ground points are used, and the note says so.
- The slope is that of the least-squares plane through the same points within
  max(1 m, ``max_edge_m``) (with the triangle's corners, so that there are at least three).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.heights import (
    DEFAULT_MAX_EDGE_M,
    METRES,
    SLOPE_RADIUS_M,
    HeightsBuilder,
    SurfaceHeights,
    SurfaceUnits,
    as_queries,
)
from colmap_holdout.accuracy.elevation.planes import fit_plane

Array = NDArray[np.float64]

#: The nearest points first triangulated around each checkpoint (doubled as needed).
START_NEIGHBOURS = 64
GROUND_CLASS = 2
#: Ground points count when within this many ``max_edge_m`` of the checkpoint.
GROUND_REACH = 3.0
GROUND_NOTE = "ground (class 2) points only"
#: The origin counts as on a triangle's edge within this share of the squared extent of the points.
EDGE_SLACK = 1e-12


@dataclass(frozen=True)
class TinLimits:
    """The lengths of the search, in the cloud's horizontal unit."""

    max_edge: float
    read_radius: float
    max_edge_m: float


def circumcircle(corners: Array) -> tuple[float, float]:
    """The distance from the origin to a triangle's circumcentre, and its circumradius (inf: degenerate)."""
    (ax, ay), (bx, by), (cx, cy) = corners.tolist()
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if d == 0.0:
        return 0.0, math.inf
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d
    return math.hypot(ux, uy), math.hypot(ux - ax, uy - ay)


def longest_edge(corners: Array) -> float:
    """The longest edge of a triangle."""
    (ax, ay), (bx, by), (cx, cy) = corners.tolist()
    return max(math.hypot(bx - ax, by - ay), math.hypot(cx - bx, cy - by), math.hypot(ax - cx, ay - cy))


def barycentric_height(corners: Array, z: Array) -> float:
    """The height at the origin of the plane through three corners (x, y) with heights ``z``."""
    (ax, ay), (bx, by), (cx, cy) = corners.tolist()
    za, zb, zc = z.tolist()
    det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
    wb = ((-ax) * (cy - ay) - (cx - ax) * (-ay)) / det
    wc = ((bx - ax) * (-ay) - (-ax) * (by - ay)) / det
    return za + wb * (zb - za) + wc * (zc - za)


def triangle_at_origin(offsets: Array, reach: float) -> NDArray[np.int64] | None:
    """The corners (indices into ``offsets``) of the Delaunay triangle holding the origin, or None.

    ``reach`` is the largest distance of the offsets from the origin (it scales the
    tolerance of an origin on an edge). The origin is tested against every triangle's
    edges here rather than with ``Delaunay.find_simplex``, whose barycentric transforms
    wake BLAS threads (a hundred times slower than the triangulation on a busy machine).
    """
    from scipy.spatial import Delaunay, QhullError

    try:
        simplices = Delaunay(offsets).simplices
    except (QhullError, ValueError):  # fewer than 3 points, or all on a line: no triangle
        return None
    x, y = offsets[:, 0][simplices], offsets[:, 1][simplices]
    x0, x1, x2, y0, y1, y2 = x[:, 0], x[:, 1], x[:, 2], y[:, 0], y[:, 1], y[:, 2]
    # twice the signed area of (corner, next corner, origin), for each edge
    s0, s1, s2 = x0 * y1 - y0 * x1, x1 * y2 - y1 * x2, x2 * y0 - y2 * x0
    slack = EDGE_SLACK * reach * reach
    holding = np.flatnonzero((np.minimum(np.minimum(s0, s1), s2) >= -slack)
                             | (np.maximum(np.maximum(s0, s1), s2) <= slack))
    return np.asarray(simplices[holding[0]], dtype=np.int64) if len(holding) else None


def holding_triangle(tree: Any, xy: Array, query: Array, distances: Array, indices: NDArray[np.int64],
                     limits: TinLimits) -> tuple[NDArray[np.int64] | None, str | None]:
    """The full triangulation's triangle holding ``query`` (point indices), or None with the reason.

    ``distances`` and ``indices`` are the query's nearest points to start from (ascending).
    """
    total = len(xy)
    while True:
        count = len(indices)
        offsets = xy[indices] - query
        known = limits.read_radius if count >= total else min(float(distances[-1]), limits.read_radius)
        local = triangle_at_origin(offsets, float(distances[-1]))
        long_edge = False
        if local is not None:
            corners = offsets[local]
            centre, radius = circumcircle(corners)
            if centre + radius <= known:
                return indices[local], None
            long_edge = longest_edge(corners) > limits.max_edge
        if known >= limits.max_edge and (local is None or long_edge):
            return None, (f"no triangle with edges within --max-edge {limits.max_edge_m:g} m holds it"
                          if long_edge else "outside every triangle of the cloud")
        if count >= total or float(distances[-1]) >= limits.read_radius:
            return None, ("too sparse: the points read around it do not settle the triangle that holds it (its "
                          "circumcircle reaches beyond them)")
        distances, indices = tree.query(query, k=min(2 * count, total))


def slope_points(offsets_near: Array, z_near: Array, corners: Array, z_corners: Array) -> tuple[Array, Array]:
    """The points for the slope's plane: those near the checkpoint, with the triangle's corners if too few."""
    if len(z_near) >= 3:
        return offsets_near, z_near
    return np.vstack([offsets_near, corners]), np.concatenate([z_near, z_corners])


def heights_on(points: Array, tree: Any, queries: Array, chosen: NDArray[np.int64], limits: TinLimits,
               slope_radius: float, units: SurfaceUnits, note: str | None, builder: HeightsBuilder) -> None:
    """The heights at the checkpoints ``chosen`` (indices into ``queries``) on the cloud ``points``."""
    if not len(chosen):
        return
    if len(points) < 3:
        for index in chosen.tolist():
            builder.none(index, f"too few points: {len(points)} in the cloud near it", note)
        return
    xy, z = points[:, :2], points[:, 2]
    k = min(START_NEIGHBOURS, len(points))
    distances, indices = tree.query(queries[chosen], k=k)
    near_lists = tree.query_ball_point(queries[chosen], slope_radius)
    for row, index in enumerate(chosen.tolist()):
        query = queries[index]
        triangle, reason = holding_triangle(tree, xy, query, distances[row], indices[row], limits)
        if triangle is None:
            builder.none(index, reason or "no triangle", note)
            continue
        corners = xy[triangle] - query
        edge = longest_edge(corners)
        if edge > limits.max_edge:
            builder.none(index, f"the triangle holding it has an edge of {edge * units.horizontal_m:.2f} m, longer "
                         f"than --max-edge {limits.max_edge_m:g} m", note)
            continue
        near = np.asarray(near_lists[row], dtype=np.int64)
        plane = fit_plane(*slope_points(xy[near] - query, z[near], corners, z[triangle]))
        builder.height(index, barycentric_height(corners, z[triangle]),
                       units.slope(plane) if plane is not None else math.nan, 3, note)


def ground_split(points: Array, classification: NDArray[np.uint8] | None, queries: Array, reach: float
                 ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], Any]:
    """The ground points, the checkpoints with ground within ``reach``, and the ground points' k-d tree."""
    from scipy.spatial import cKDTree

    none = np.zeros(len(queries), dtype=bool)
    if classification is None:
        return np.zeros(len(points), dtype=bool), none, None
    ground = np.asarray(classification) == GROUND_CLASS
    if not ground.any():
        return ground, none, None
    tree = cKDTree(points[ground, :2])
    return ground, tree.query_ball_point(queries, reach, return_length=True) > 0, tree


def cloud_read_radius_m(max_edge_m: float = DEFAULT_MAX_EDGE_M) -> float:
    """The radius (metres) to read a cloud within around each checkpoint: the ground search and the slope's disk."""
    return max(GROUND_REACH * max_edge_m, SLOPE_RADIUS_M)


def tin_heights(xyz: Array, queries_xy: Array | Sequence[Sequence[float]], max_edge_m: float = DEFAULT_MAX_EDGE_M,
                classification: NDArray[np.uint8] | None = None, read_radius: float | None = None,
                units: SurfaceUnits = METRES) -> SurfaceHeights:
    """The cloud's TIN height at each checkpoint (x, y in the cloud's CRS units, as ``xyz``).

    ``read_radius`` is the radius, in the cloud's horizontal unit, within which the reader
    kept the points around each checkpoint (None: ``xyz`` is the whole cloud); read with
    at least :func:`cloud_read_radius_m` (converted to the cloud's unit).
    """
    from scipy.spatial import cKDTree

    queries = as_queries(queries_xy)
    points = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    builder = HeightsBuilder(len(queries))
    limits = TinLimits(units.length(max_edge_m), math.inf if read_radius is None else float(read_radius),
                       max_edge_m)
    slope_radius = units.length(max(SLOPE_RADIUS_M, max_edge_m))
    ground, on_ground, ground_tree = ground_split(points, classification, queries, GROUND_REACH * limits.max_edge)
    if on_ground.any():
        heights_on(points[ground], ground_tree, queries, np.flatnonzero(on_ground), limits, slope_radius, units,
                   GROUND_NOTE, builder)
    rest = np.flatnonzero(~on_ground)
    if len(rest):
        tree = cKDTree(points[:, :2]) if len(points) else None
        if tree is None:
            for index in rest.tolist():
                builder.none(index, "no cloud points near it")
        else:
            heights_on(points, tree, queries, rest, limits, slope_radius, units, None, builder)
    return builder.build()
