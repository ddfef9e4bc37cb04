"""Reading the cameras table (model id and image size of each camera; stored parameters and focal priors)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colmap_holdout.db.images import query_rows
from colmap_holdout.errors import BadInputError


@dataclass(frozen=True)
class CameraRow:
    """One camera of a database: COLMAP's model id and the image size in pixels."""

    camera_id: int
    model_id: int
    width: int
    height: int


def read_cameras(database_path: Path) -> list[CameraRow]:
    """Every camera of a COLMAP database, by camera id."""
    rows = query_rows(database_path, "SELECT camera_id, model, width, height FROM cameras ORDER BY camera_id",
                      "cameras")
    return [CameraRow(int(r[0]), int(r[1]), int(r[2]), int(r[3])) for r in rows]


@dataclass(frozen=True)
class CameraPrior:
    """A database camera's stored parameters and whether its focal length is a prior (``prior_focal_length``).

    COLMAP sets the flag when feature extraction took the focal length from the image's
    EXIF focal length and its camera sensor table; otherwise ``params`` hold a guess.
    """

    camera_id: int
    model_id: int
    params: tuple[float, ...]
    prior_focal_length: bool


def read_camera_priors(database_path: Path) -> dict[int, CameraPrior]:
    """The stored parameters and focal-prior flag of every database camera, by camera id."""
    rows = query_rows(database_path, "SELECT camera_id, model, params, prior_focal_length FROM cameras", "cameras")
    priors = {}
    for camera_id, model_id, blob, flag in rows:
        if blob is not None and len(blob) % 8:
            raise BadInputError(f"corrupt params blob of camera {camera_id} in {database_path}: {len(blob)} bytes")
        params = tuple(float(v) for v in np.frombuffer(blob, dtype="<f8")) if blob else ()
        priors[int(camera_id)] = CameraPrior(int(camera_id), int(model_id), params, bool(flag))
    return priors
