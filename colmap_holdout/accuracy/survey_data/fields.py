"""align's survey data: the summary fields and per-image rows of GSD, tie points, overlap and orientation.

Metres after the reference similarity (the camera GNSS fit), model units without one
(labelled ``survey_data_units``); without one there is no overlap grid and no orientation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.accuracy.gnss.capture_time import CaptureTimes
from colmap_holdout.accuracy.gnss.gimbal import SOURCE_GIMBAL, read_gimbal
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.accuracy.survey_data.arrays import ModelArrays, model_arrays
from colmap_holdout.accuracy.survey_data.gsd import Gsd, gsd_from_median_depths
from colmap_holdout.accuracy.survey_data.orientation import (
    DEFAULT_THRESHOLD_DEG,
    MIN_RECORDS,
    model_rotations,
    orientation_against_record,
    recorded_rotations,
)
from colmap_holdout.accuracy.survey_data.overlap import LOW_OVERLAP, OverlapGrid, overlap_grid
from colmap_holdout.accuracy.survey_data.per_image import per_image_medians
from colmap_holdout.accuracy.survey_data.tie_points import TiePoints, tie_points_from_medians
from colmap_holdout.io.observations import Observations, PointTable, load_tables

METRES = "m"
MODEL_UNITS = "model units"
NO_GRID = "no reference similarity (no up axis): no overlap grid"
NO_NED = "no reference similarity: no north or down to compare the gimbal record with"


@dataclass(frozen=True)
class SurveyDataRequest:
    """Where the gimbal record is, the orientation threshold, and the capture times (for runs)."""

    image_path: Path | None = None
    threshold_deg: float = DEFAULT_THRESHOLD_DEG
    times: CaptureTimes = field(default_factory=CaptureTimes.none)


def empty_fields(reason: str) -> dict[str, Any]:
    """The summary of a model without 3D points: no figure, and why."""
    return {"survey_data_reason": reason, "gsd_median_m": None, "overlap_ge5_share": None, "n_weakly_tied": None,
            "n_orientation_outliers": None, "overlap_reason": reason, "orientation_reason": reason}


def grid_fields(arrays: ModelArrays, similarity: Similarity, gsd: Gsd,
                gcp_points: Sequence[dict[str, Any]] | None) -> tuple[dict[str, Any], OverlapGrid | None]:
    """The overlap summary, its map, and the GCP rows flagged ``low_overlap``."""
    if gsd.median is None:
        return {"overlap_reason": "no GSD (no image observes a point): no overlap grid"}, None
    cam_from_enu = arrays.rotations @ similarity.rotation.T
    grid = overlap_grid(similarity.apply(arrays.points), arrays.cameras, arrays.camera_of, cam_from_enu,
                        similarity.apply(arrays.centres), gsd.median)
    fields: dict[str, Any] = {**grid.summary(), "overlap_reason": None, "overlap_map": grid.map()}
    if gcp_points is not None:
        rows = []
        for row in gcp_points:
            if row.get("survey_enu_m") is None:
                rows.append({**row, "overlap": None, "low_overlap": None})
                continue
            overlap = int(grid.overlap_at(np.asarray(row["survey_enu_m"])[:2])[0])
            rows.append({**row, "overlap": overlap, "low_overlap": overlap < LOW_OVERLAP})
        fields["gcp_points"] = rows
        fields["gcps_low_overlap"] = [row["gcp"] for row in rows if row["low_overlap"]]
        fields["n_gcps_low_overlap"] = len(fields["gcps_low_overlap"])
    return fields, grid


def orientation_fields(arrays: ModelArrays, similarity: Similarity,
                       request: SurveyDataRequest) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The orientation summary and rows of the images with a DJI gimbal record."""
    base: dict[str, Any] = {"orientation_source": SOURCE_GIMBAL, "orientation_threshold_deg": request.threshold_deg,
                            "n_orientation_outliers": None}
    if request.image_path is None or not request.image_path.is_dir():
        return {**base, "orientation_reason": "no images folder: no DJI gimbal record"}, {}
    record = read_gimbal(request.image_path, arrays.names)
    if len(record) < MIN_RECORDS:
        return {**base, "n_orientation": len(record), "orientation_reason":
                f"{len(record)} images carry a DJI gimbal record: the bias needs {MIN_RECORDS}"}, {}
    index = [i for i, name in enumerate(arrays.names) if name in record]
    names = [arrays.names[i] for i in index]
    angles = np.array([record[name] for name in names], dtype=np.float64)
    result = orientation_against_record(names, model_rotations(arrays.rotations[index], similarity.rotation),
                                        recorded_rotations(angles), request.threshold_deg, request.times.of(names))
    rows = result.rows()
    for name, (yaw, pitch, roll) in zip(names, angles.tolist(), strict=True):
        rows[name].update(gimbal_yaw_deg=yaw, gimbal_pitch_deg=pitch, gimbal_roll_deg=roll)
    return {**base, **result.summary(), "orientation_reason": None}, rows


def image_rows(arrays: ModelArrays, gsd: Gsd, ties: TiePoints, grid: OverlapGrid | None,
               similarity: Similarity | None) -> dict[str, dict[str, Any]]:
    """Per image: ``gsd_m``, ``tie_points``, ``reproj_median_px``, ``weakly_tied``, the overlap below it, its centre."""
    centres = similarity.apply(arrays.centres) if similarity is not None else None
    below = grid.overlap_at(centres[:, :2]) if grid is not None and centres is not None else None
    rows = {}
    for i, name in enumerate(arrays.names):
        g, r = float(gsd.per_image[i]), float(ties.reproj_median_px[i])
        rows[name] = {"gsd_m": g if np.isfinite(g) else None, "tie_points": int(ties.counts[i]),
                      "reproj_median_px": r if np.isfinite(r) else None, "weakly_tied": bool(ties.weakly_tied[i]),
                      "overlap_below": int(below[i]) if below is not None else None,
                      "low_overlap": bool(below[i] < LOW_OVERLAP) if below is not None else None,
                      "centre_enu_m": centres[i].tolist() if centres is not None else None}
    return rows


def image_figures(arrays: ModelArrays, scale: float = 1.0) -> tuple[Gsd, TiePoints]:
    """GSD and tie points, from the per-image medians of the observations' depths and reprojection errors."""
    median_depths, median_errors = per_image_medians(arrays)
    return gsd_from_median_depths(arrays, median_depths, scale), tie_points_from_medians(arrays, median_errors)


def survey_data_fields(reconstruction: pycolmap.Reconstruction, model_path: Path | None,
                       similarity: Similarity | None, request: SurveyDataRequest,
                       gcp_points: Sequence[dict[str, Any]] | None = None,
                       tables: tuple[Observations, PointTable] | None = None,
                       ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Every survey-data summary field and the per-image rows (by name).

    ``tables``: an OpenSfM/ODM delivery's observation and point tables, whose model holds no
    pycolmap points; otherwise the model's own are read.
    """
    if tables is None:
        tables = load_tables(reconstruction, model_path) if reconstruction.num_points3D() else None
    if tables is None or not len(tables[1].ids):
        return empty_fields("the model holds no 3D points: no GSD, tie points or overlap"), {}
    arrays = model_arrays(reconstruction, *tables)
    gsd, ties = image_figures(arrays, similarity.scale if similarity is not None else 1.0)
    summary: dict[str, Any] = {"survey_data_units": METRES if similarity is not None else MODEL_UNITS,
                               "survey_data_reason": None, **gsd.summary(), **ties.summary(arrays.names)}
    grid = None
    if similarity is None:
        summary.update({"overlap_reason": NO_GRID, "overlap_ge5_share": None, "orientation_reason": NO_NED,
                        "n_orientation_outliers": None})
        orientation_rows: dict[str, dict[str, Any]] = {}
    else:
        fields, grid = grid_fields(arrays, similarity, gsd, gcp_points)
        summary.update(fields)
        orientation, orientation_rows = orientation_fields(arrays, similarity, request)
        summary.update(orientation)
    rows = image_rows(arrays, gsd, ties, grid, similarity)
    for name, row in orientation_rows.items():
        rows[name].update(row)
    return summary, rows
