"""The warnings of one surface, each with its code (SPEC "Figures per surface", "Frames and datums").

Codes: ``few_points``, ``systematic_bias``, ``constant_offset``, ``blunder`` (one per
point), ``steep_share``, ``low_measured_share``, ``float32_resolution`` and
``checkpoint_accuracy``. Each is a (code, text) pair; the text is one line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from colmap_holdout.accuracy.elevation.figures import DzFigures
from colmap_holdout.accuracy.elevation.states import MEASURED, STEEP, ElevationRow, ElevationSettings
from colmap_holdout.accuracy.survey import ASPRS_MIN_POINTS

#: ``systematic_bias``: |mean| beyond this share of the vertical tolerance.
BIAS_SHARE = 0.25
#: ``blunder``: |dz| beyond this many vertical tolerances.
BLUNDER_TOLERANCES = 3.0
#: ``constant_offset``: |mean| beyond the tolerance with a std under |mean| / this.
OFFSET_STD_RATIO = 5.0
#: ``steep_share``: more than this share of the covered checkpoints steep.
STEEP_SHARE = 0.10
#: ``low_measured_share``: fewer than this share of the checkpoints inside the extent measured.
MEASURED_SHARE = 0.5
#: ``float32_resolution``: a coordinate step above this share of the vertical tolerance.
RESOLUTION_SHARE = 0.1
#: ``checkpoint_accuracy``: V above this share of the vertical tolerance.
CHECKPOINT_ACCURACY_SHARE = 0.5

FEW_POINTS = "few_points"
SYSTEMATIC_BIAS = "systematic_bias"
CONSTANT_OFFSET = "constant_offset"
BLUNDER = "blunder"
STEEP_SHARE_CODE = "steep_share"
LOW_MEASURED_SHARE = "low_measured_share"
FLOAT32_RESOLUTION = "float32_resolution"
CHECKPOINT_ACCURACY = "checkpoint_accuracy"
WARNING_CODES = (FEW_POINTS, SYSTEMATIC_BIAS, CONSTANT_OFFSET, BLUNDER, STEEP_SHARE_CODE, LOW_MEASURED_SHARE,
                 FLOAT32_RESOLUTION, CHECKPOINT_ACCURACY)

Warning = tuple[str, str]


@dataclass(frozen=True)
class CoordinatePrecision:
    """How finely a product stores its coordinates: the step in metres at its largest coordinate.

    ``stored_dtype`` is ``float32`` or ``float64`` for a PLY; anything else (a LAS/LAZ
    scaled integer) makes ``resolution_m`` its scale factor.
    """

    file_name: str
    resolution_m: float
    max_coordinate: float
    stored_dtype: str

    @property
    def is_float(self) -> bool:
        return self.stored_dtype.startswith("float")


def float32_step(max_coordinate: float) -> float:
    """The float32 spacing at a coordinate's magnitude (0.5 at 5,188,176)."""
    return float(np.spacing(np.float32(abs(max_coordinate))))


def magnitude(value: float) -> str:
    """A length for a warning: three significant figures, or whole units with thousands separators."""
    return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def share_warnings(rows: Sequence[ElevationRow]) -> list[Warning]:
    """``steep_share`` and ``low_measured_share`` over the points that test the surface."""
    testing = [row for row in rows if row.tests]
    measured = sum(row.state == MEASURED for row in testing)
    steep = sum(row.state == STEEP for row in testing)
    warnings: list[Warning] = []
    covered = measured + steep
    if covered and steep > STEEP_SHARE * covered:
        warnings.append((STEEP_SHARE_CODE, f"{steep} of {covered} covered checkpoints are steep "
                         f"({100 * steep / covered:.0f}%, more than {100 * STEEP_SHARE:.0f}%): their dz counts only "
                         "in rmse_all_m"))
    inside = sum(row.inside_extent for row in testing)
    measured_inside = sum(row.state == MEASURED and row.inside_extent for row in testing)
    if inside and measured_inside < MEASURED_SHARE * inside:
        warnings.append((LOW_MEASURED_SHARE, f"only {measured_inside} of the {inside} checkpoints inside the "
                         f"product's extent are measured (fewer than half)"))
    return warnings


def dz_warnings(nva: DzFigures, rows: Sequence[ElevationRow], tolerance_m: float) -> list[Warning]:
    """``few_points``, ``systematic_bias``, ``constant_offset`` and each ``blunder``."""
    warnings: list[Warning] = []
    if 0 < nva.n < ASPRS_MIN_POINTS:
        warnings.append((FEW_POINTS, f"{nva.n} NVA points, below ASPRS Edition 2's minimum of {ASPRS_MIN_POINTS}"))
    mean = nva.mean_m
    if mean is not None and abs(mean) > BIAS_SHARE * tolerance_m:
        warnings.append((SYSTEMATIC_BIAS, f"the NVA mean dz is {mean:+.3g} m, a systematic bias beyond "
                         f"{100 * BIAS_SHARE:.0f}% of the vertical tolerance {tolerance_m:g} m"))
    if mean is not None and nva.std_m is not None and abs(mean) > tolerance_m \
            and nva.std_m < abs(mean) / OFFSET_STD_RATIO:
        warnings.append((CONSTANT_OFFSET, f"every point sits {magnitude(abs(mean))} m "
                         f"{'below' if mean < 0 else 'above'}: a constant offset, as from ellipsoidal against geoid "
                         "heights, a wrong vertical datum, or the depth trade of 3D points"))
    for row in rows:
        if row.state == MEASURED and row.dz_m is not None and abs(row.dz_m) > BLUNDER_TOLERANCES * tolerance_m:
            warnings.append((BLUNDER, f"{row.name}: dz {row.dz_m:+.3g} m, beyond {BLUNDER_TOLERANCES:g} x the "
                             f"vertical tolerance ({BLUNDER_TOLERANCES * tolerance_m:g} m): a blunder? It stays in "
                             "the figures unless --exclude'd"))
    return warnings


def precision_warnings(precision: CoordinatePrecision | None, settings: ElevationSettings) -> list[Warning]:
    """``float32_resolution`` (a coordinate step above a tenth of the tolerance, in SPEC's words) and
    ``checkpoint_accuracy``."""
    warnings: list[Warning] = []
    tolerance = settings.vertical_tolerance_m
    if precision is not None and precision.resolution_m > RESOLUTION_SHARE * tolerance:
        if precision.is_float:
            text = (f"{precision.file_name} stores {precision.stored_dtype} coordinates up to "
                    f"{precision.max_coordinate:,.0f}: steps of {precision.resolution_m:g} m")
        else:
            text = f"{precision.file_name} stores its coordinates in steps of {precision.resolution_m:g} m"
        warnings.append((FLOAT32_RESOLUTION, text))
    vertical = settings.checkpoint_vertical_m
    if vertical is not None and vertical > CHECKPOINT_ACCURACY_SHARE * tolerance:
        warnings.append((CHECKPOINT_ACCURACY, f"the checkpoints' vertical accuracy {vertical:g} m is more than half "
                         f"the vertical tolerance {tolerance:g} m (ASPRS Edition 2 asks for checkpoints twice as "
                         "accurate as the product)"))
    return warnings


def surface_warnings(nva: DzFigures, rows: Sequence[ElevationRow], settings: ElevationSettings,
                     precision: CoordinatePrecision | None = None) -> list[Warning]:
    """Every warning of one surface, as (code, text), in the order of :data:`WARNING_CODES`."""
    found = (dz_warnings(nva, rows, settings.vertical_tolerance_m) + share_warnings(rows)
             + precision_warnings(precision, settings))
    return sorted(found, key=lambda warning: WARNING_CODES.index(warning[0]))
