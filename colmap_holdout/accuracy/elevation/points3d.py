"""The model's own 3D points as a surface: a robust least-squares plane through those near each checkpoint.

SPEC "Surfaces tested", 1: the plane through the points within ``--point-radius``
(default 3 m) horizontally, refit once without residuals beyond 3 x NMAD of their
median (:func:`colmap_holdout.accuracy.elevation.planes.robust_plane`); its height at
the checkpoint, the slope of the final plane and the points it used.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.heights import METRES, HeightsBuilder, SurfaceHeights, SurfaceUnits, as_queries
from colmap_holdout.accuracy.elevation.planes import MIN_PLANE_POINTS, robust_plane

Array = NDArray[np.float64]

DEFAULT_POINT_RADIUS_M = 3.0


def plane_heights(xyz: Array, queries_xy: Array | Sequence[Sequence[float]],
                  point_radius_m: float = DEFAULT_POINT_RADIUS_M, units: SurfaceUnits = METRES) -> SurfaceHeights:
    """The robust plane's height at each checkpoint from the points ``xyz`` (n, 3) within the radius."""
    from scipy.spatial import cKDTree

    queries = as_queries(queries_xy)
    points = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    builder = HeightsBuilder(len(queries))
    radius = units.length(point_radius_m)
    if not len(points):
        for index in range(len(queries)):
            builder.none(index, "no 3D points")
        return builder.build()
    neighbours = cKDTree(points[:, :2]).query_ball_point(queries, radius)
    for index, (query, near) in enumerate(zip(queries, neighbours, strict=True)):
        chosen = points[np.asarray(near, dtype=np.int64)]
        plane = robust_plane(chosen[:, :2] - query, chosen[:, 2])
        if plane is None:
            builder.none(index, f"too few points: {len(chosen)} within {point_radius_m:g} m"
                         + (f" ({MIN_PLANE_POINTS} needed)" if len(chosen) < MIN_PLANE_POINTS else ", on a line"))
        else:
            builder.height(index, plane.c, units.slope(plane), plane.n_used)
    return builder.build()
