"""Elevation at surveyed points: the delivery's surfaces (3D points, dense clouds, DSMs) against surveyed check heights.

SPEC "Elevation at surveyed points". Pure functions on arrays: the caller reads the
products (:mod:`colmap_holdout.io.products`), transforms the checkpoints into each
surface's frame, and passes both here.

- :mod:`.survey_points`: survey point files, told apart from a gcp_list.txt;
- :mod:`.points3d`, :mod:`.tin`, :mod:`.grid`: the heights of the 3D points (robust
  plane), of a cloud (the local Delaunay triangle) and of a grid (bilinear);
- :mod:`.states`, :mod:`.figures`, :mod:`.elevation_warnings`, :mod:`.verdicts`: each
  checkpoint's state, the NVA/VVA figures, the warnings and the verdicts;
- :mod:`.result`: one surface's test assembled (``summary.elevation``).
"""

from colmap_holdout.accuracy.elevation.elevation_warnings import WARNING_CODES, CoordinatePrecision, float32_step
from colmap_holdout.accuracy.elevation.figures import DzFigures, dz_figures
from colmap_holdout.accuracy.elevation.grid import grid_heights, grid_read_radius
from colmap_holdout.accuracy.elevation.heights import METRES, SurfaceHeights, SurfaceUnits
from colmap_holdout.accuracy.elevation.points3d import plane_heights
from colmap_holdout.accuracy.elevation.result import SurfaceInfo, SurfaceResult, evaluate_surface
from colmap_holdout.accuracy.elevation.states import STATES, ElevationRow, ElevationSettings, SurfaceCheckpoints
from colmap_holdout.accuracy.elevation.survey_points import (
    SurveyPointFile,
    checkpoint_file_kind,
    checkpoint_value_kind,
    read_checkpoint_file,
    read_survey_points,
)
from colmap_holdout.accuracy.elevation.tin import cloud_read_radius_m, tin_heights
from colmap_holdout.accuracy.elevation.verdicts import FAIL, PASS, UNVERIFIED, products_verdict, surface_verdict

__all__ = [
    "FAIL", "METRES", "PASS", "STATES", "UNVERIFIED", "WARNING_CODES", "CoordinatePrecision", "DzFigures",
    "ElevationRow", "ElevationSettings", "SurfaceCheckpoints", "SurfaceHeights", "SurfaceInfo", "SurfaceResult",
    "SurfaceUnits", "SurveyPointFile", "checkpoint_file_kind", "checkpoint_value_kind", "cloud_read_radius_m",
    "dz_figures", "evaluate_surface", "float32_step", "grid_heights", "grid_read_radius", "plane_heights",
    "products_verdict", "read_checkpoint_file", "read_survey_points", "surface_verdict", "tin_heights",
]
