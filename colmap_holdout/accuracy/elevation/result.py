"""One surface's elevation test, assembled: rows, NVA/VVA figures, warnings and verdict (``summary.elevation``).

:func:`evaluate_surface` takes the surface's heights at the checkpoints (from
:mod:`~colmap_holdout.accuracy.elevation.points3d`, :mod:`~colmap_holdout.accuracy.elevation.tin` or
:mod:`~colmap_holdout.accuracy.elevation.grid`) and returns a :class:`SurfaceResult`, whose
``to_dict`` is one ``summary.elevation`` entry and ``point_rows`` its
``summary.elevation_points`` rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from colmap_holdout.accuracy.elevation.elevation_warnings import (
    LOW_MEASURED_SHARE,
    CoordinatePrecision,
    surface_warnings,
)
from colmap_holdout.accuracy.elevation.figures import DzFigures, dz_figures
from colmap_holdout.accuracy.elevation.heights import METRES, SurfaceHeights, SurfaceUnits
from colmap_holdout.accuracy.elevation.states import (
    CONTROL,
    EXCLUDED,
    MEASURED,
    NO_SURFACE,
    STEEP,
    ElevationRow,
    ElevationSettings,
    SurfaceCheckpoints,
    elevation_rows,
)
from colmap_holdout.accuracy.elevation.verdicts import surface_verdict
from colmap_holdout.accuracy.sim3 import rms

POINTS3D = "points3D"
CLOUD = "cloud"
DEM = "dem"
KINDS = (POINTS3D, CLOUD, DEM)
LAND_COVER_NOTE = ("land cover: points coded VVA (or listed in --vegetated-codes) are vegetated; all others are "
                   "non-vegetated")


@dataclass(frozen=True)
class SurfaceInfo:
    """What is known of a surface besides its heights.

    ``surface`` is its short name (``points3D`` or the file name), ``kind`` one of
    :data:`KINDS`, ``frame`` says which frame its checkpoints were compared in, and
    ``extent`` is (xmin, ymin, xmax, ymax) in its units. ``row_note`` goes on every row
    (e.g. "heights compared as given: the product's CRS has no vertical datum").
    """

    surface: str
    kind: str
    path: Path | None
    frame: str
    extent: tuple[float, float, float, float] | None = None
    units: SurfaceUnits = METRES
    precision: CoordinatePrecision | None = None
    row_note: str | None = None


@dataclass(frozen=True)
class SurfaceResult:
    """One surface's elevation test: SPEC's ``summary.elevation`` entry, and its rows."""

    surface: str
    kind: str
    path: str | None
    frame: str
    verdict: str
    verdict_reason: str
    warnings: tuple[str, ...]
    warning_codes: tuple[str, ...]
    n_measured: int
    n_no_surface: int
    n_steep: int
    n_excluded: int
    n_control: int
    coordinate_resolution_m: float | None
    rmse_all_m: float | None
    nva: DzFigures
    vva: DzFigures
    notes: tuple[str, ...]
    rows: tuple[ElevationRow, ...]

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.elevation`` entry (with ``verdict_reason`` and ``notes`` beside SPEC's keys)."""
        return {"surface": self.surface, "kind": self.kind, "path": self.path, "frame": self.frame,
                "verdict": self.verdict, "verdict_reason": self.verdict_reason, "warnings": list(self.warnings),
                "warning_codes": list(self.warning_codes), "n_measured": self.n_measured,
                "n_no_surface": self.n_no_surface, "n_steep": self.n_steep, "n_excluded": self.n_excluded,
                "n_control": self.n_control, "coordinate_resolution_m": self.coordinate_resolution_m,
                "rmse_all_m": self.rmse_all_m, "nva": self.nva.to_dict(), "vva": self.vva.to_dict(),
                "notes": list(self.notes)}

    def point_rows(self) -> list[dict[str, Any]]:
        """The ``summary.elevation_points`` rows of this surface."""
        return [row.to_dict(self.surface) for row in self.rows]


def measured_dz(rows: Sequence[ElevationRow], vegetated: bool) -> np.ndarray:
    """The dz (metres) of the measured rows of one land cover."""
    return np.array([row.dz_m for row in rows if row.state == MEASURED and row.vegetated == vegetated
                     and row.dz_m is not None], dtype=np.float64)


def count(rows: Sequence[ElevationRow], state: str) -> int:
    return sum(row.state == state for row in rows)


def evaluate_surface(info: SurfaceInfo, checkpoints: SurfaceCheckpoints, heights: SurfaceHeights,
                     settings: ElevationSettings) -> SurfaceResult:
    """The rows, figures, warnings and verdict of one surface at the checkpoints."""
    rows = elevation_rows(checkpoints, heights, settings, info.extent, info.units, info.row_note)
    nva = dz_figures(measured_dz(rows, False), settings.checkpoint_vertical_m, legacy_95=True)
    vva = dz_figures(measured_dz(rows, True), settings.checkpoint_vertical_m, legacy_95=False)
    warnings = surface_warnings(nva, rows, settings, info.precision)
    codes = [code for code, _ in warnings]
    n_testing = sum(row.tests for row in rows)
    verdict, reason = surface_verdict(nva, settings.vertical_tolerance_m, n_testing, LOW_MEASURED_SHARE in codes)
    covered = [row.dz_m for row in rows if row.state in (MEASURED, STEEP) and row.dz_m is not None]
    resolution = info.precision.resolution_m if info.precision is not None else None
    return SurfaceResult(
        surface=info.surface, kind=info.kind, path=str(info.path) if info.path is not None else None,
        frame=info.frame, verdict=verdict, verdict_reason=reason, warnings=tuple(text for _, text in warnings),
        warning_codes=tuple(codes), n_measured=count(rows, MEASURED), n_no_surface=count(rows, NO_SURFACE),
        n_steep=count(rows, STEEP), n_excluded=count(rows, EXCLUDED), n_control=count(rows, CONTROL),
        coordinate_resolution_m=resolution if resolution is None or math.isfinite(resolution) else None,
        rmse_all_m=rms(np.array(covered, dtype=np.float64)), nva=nva, vva=vva, notes=(LAND_COVER_NOTE,), rows=rows)
