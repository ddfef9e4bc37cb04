"""Ground-control points (``align --gcps``): OpenDroneMap ``gcp_list.txt``, triangulated through the model.

File format (OpenDroneMap): the first line names the CRS of the surveyed coordinates, as
``EPSG:XXXX``, a PROJ string, or ``WGS84 UTM <zone><N|S>``. Each further line is
``X Y Z px py image_name [gcp_name] [...]``: X/Y in the CRS's easting-northing (or lon-lat)
order, pixel coordinates in the original image, with (0, 0) the top-left corner of the
image (COLMAP's convention too). Lines without a GCP name are grouped by identical X Y Z.

Each GCP is triangulated from its observations in registered images with
``pycolmap.estimate_triangulation`` (LO-RANSAC on angular error, then refinement, with
the model's intrinsics and distortion), mapped by the camera-based similarity into the
local ENU frame, and compared with its survey. GCPs never enter the similarity fit.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pycolmap

from colmap_holdout.accuracy.gnss.frames import LocalFrame, parse_crs, to_wgs84
from colmap_holdout.accuracy.sim3 import ResidualStats, Similarity, vector_fields
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import Delivery
from colmap_holdout.io.workspace import registered_images

if TYPE_CHECKING:
    from pyproj import CRS

UTM_HEADER = re.compile(r"^WGS84\s+UTM\s+(\d{1,2})\s*([NS])$", re.IGNORECASE)


@dataclass(frozen=True)
class GcpObservation:
    """One pixel observation of a surveyed point."""

    line: int
    x: float
    y: float
    z: float
    px: float
    py: float
    image_name: str
    gcp_name: str


@dataclass(frozen=True)
class GcpList:
    """The CRS of the survey and every observation."""

    crs: CRS
    observations: list[GcpObservation]


def header_crs(line: str, path: Path) -> CRS:
    """The CRS of an OpenDroneMap header line."""
    from pyproj import CRS

    match = UTM_HEADER.match(line.strip())
    if match:
        zone = int(match.group(1))
        if not 1 <= zone <= 60:
            raise BadInputError(f"--gcps {path.name} line 1: UTM zone {zone} out of range")
        return CRS.from_epsg((32600 if match.group(2).upper() == "N" else 32700) + zone)
    return parse_crs(line, f"--gcps {path.name} line 1")


def parse_gcp_list(path: Path) -> GcpList:
    """Read a ``gcp_list.txt``; malformed lines are bad input with their line number."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read --gcps {path}: {exc}") from exc
    numbered = [(n, line.split("#", 1)[0].strip()) for n, line in enumerate(lines, start=1)]
    numbered = [(n, text) for n, text in numbered if text]
    if not numbered:
        raise BadInputError(f"--gcps {path} is empty")
    crs = header_crs(numbered[0][1], path)
    observations = []
    unnamed: dict[tuple[float, float, float], str] = {}
    for number, text in numbered[1:]:
        fields = text.split()
        if len(fields) < 6:
            raise BadInputError(f"--gcps {path.name} line {number}: expected 'X Y Z px py image_name [gcp_name]'")
        try:
            x, y, z, px, py = (float(v) for v in fields[:5])
        except ValueError:
            raise BadInputError(f"--gcps {path.name} line {number}: not a number in {text!r}") from None
        if not all(math.isfinite(v) for v in (x, y, z, px, py)):
            raise BadInputError(f"--gcps {path.name} line {number}: non-finite value")
        if len(fields) >= 7:
            gcp_name = fields[6]
        else:
            gcp_name = unnamed.setdefault((x, y, z), f"gcp{len(unnamed) + 1}")
        observations.append(GcpObservation(number, x, y, z, px, py, fields[5], gcp_name))
    if not observations:
        raise BadInputError(f"--gcps {path} holds no observation")
    return GcpList(crs, observations)


def delivered_gcp_list(delivery: Delivery | None) -> GcpList | None:
    """OpenSfM's ``ground_control_points.json`` (WGS84 lon, lat, h) as a :class:`GcpList`; None without one."""
    if delivery is None or not delivery.gcps:
        return None
    observations = [GcpObservation(0, gcp.lon, gcp.lat, gcp.h, x, y, image, gcp.name)
                    for gcp in delivery.gcps for image, x, y in gcp.observations]
    return GcpList(parse_crs("EPSG:4979", "ground_control_points.json"), observations) if observations else None


def gcp_list_for(path: Path | None, delivery: Delivery | None) -> GcpList | None:
    """``--gcps FILE`` when given, else the delivery's ``ground_control_points.json``, else None."""
    return parse_gcp_list(path) if path is not None else delivered_gcp_list(delivery)


def triangulate(reconstruction: pycolmap.Reconstruction, observations: list[GcpObservation],
                seed: int) -> tuple[np.ndarray | None, int, int]:
    """The model-frame point of one GCP, its usable observation count and inlier count."""
    by_name = registered_images(reconstruction)
    usable = [o for o in observations if o.image_name in by_name]
    if len(usable) < 2:
        return None, len(usable), 0
    images = [by_name[o.image_name] for o in usable]
    options = pycolmap.EstimateTriangulationOptions()
    options.ransac.random_seed = seed
    try:
        result = pycolmap.estimate_triangulation(
            np.array([[o.px, o.py] for o in usable], dtype=np.float64),
            [image.cam_from_world() for image in images],
            [reconstruction.camera(image.camera_id) for image in images],
            options,
        )
    except (ValueError, RuntimeError):  # degenerate views: the GCP is reported as not triangulated
        return None, len(usable), 0
    if result is None:
        return None, len(usable), 0
    return np.asarray(result["xyz"], dtype=np.float64).reshape(3), len(usable), int(np.sum(result["inliers"]))


def evaluate_gcps(reconstruction: pycolmap.Reconstruction, gcp_list: GcpList, similarity: Similarity,
                  frame: LocalFrame, seed: int, checkpoint_accuracy: tuple[float, float] | None = None,
                  ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Summary (``gcp_rmse_m`` etc., ``survey_gcp``) and per-GCP rows: triangulated, mapped, compared in ENU metres.

    ``checkpoint_accuracy`` (H, V) is the survey RMSE of the GCPs themselves (the ASPRS
    product accuracy in ``survey_gcp``). Each row keeps the model-frame point
    (``model_xyz``) and the survey in ENU metres (``survey_enu_m``) for the as-delivered check.
    """
    groups: dict[str, list[GcpObservation]] = {}
    for observation in gcp_list.observations:
        groups.setdefault(observation.gcp_name, []).append(observation)
    rows: list[dict[str, Any]] = []
    errors = []
    for name, observations in sorted(groups.items()):
        first = observations[0]
        if any((o.x, o.y, o.z) != (first.x, first.y, first.z) for o in observations):
            raise BadInputError(f"--gcps line {observations[-1].line}: GCP {name!r} has differing coordinates")
        point, n_usable, n_inliers = triangulate(reconstruction, observations, seed)
        row: dict[str, Any] = {"gcp": name, "n_observations": len(observations), "n_usable": n_usable,
                               "n_inliers": n_inliers, "error_m": None, "error_h_m": None, "error_v_m": None,
                               "triangulated": point is not None}
        if point is not None:
            lat, lon, h = to_wgs84(gcp_list.crs, np.array([first.x]), np.array([first.y]), np.array([first.z]))
            survey = frame.enu(lat, lon, h)[0]
            error = similarity.apply(point.reshape(1, 3))[0] - survey
            errors.append(error)
            row.update({**vector_fields("error", error), "model_xyz": point.tolist(), "survey_enu_m": survey.tolist()})
        rows.append(row)
    vectors = np.array(errors, dtype=np.float64).reshape(-1, 3)
    stats = ResidualStats.of(vectors)
    summary = {
        "n_gcps": len(groups),
        "n_gcps_triangulated": len(errors),
        "gcp_rmse_m": stats.rmse,
        "gcp_rmse_h_m": stats.rmse_h,
        "gcp_rmse_v_m": stats.rmse_v,
        "gcp_median_m": stats.median,
        "gcp_max_m": stats.max,
        "survey_gcp": survey_statistics(vectors, checkpoint_accuracy, "GCP checkpoints after the fitted similarity"
                                        ).to_dict(),
    }
    return summary, rows
