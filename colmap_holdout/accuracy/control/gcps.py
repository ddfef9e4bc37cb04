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

from colmap_holdout.accuracy.control.names import ImageNames, match_image_names, unmeasured_reason
from colmap_holdout.accuracy.control.units import survey_to_wgs84
from colmap_holdout.accuracy.gnss.frames import LocalFrame, parse_crs
from colmap_holdout.accuracy.sim3 import ResidualStats, Similarity, vector_fields
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import Delivery
from colmap_holdout.io.workspace import registered_images

if TYPE_CHECKING:
    from pyproj import CRS

CONTROL = "control"
CHECKPOINT = "checkpoint"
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
    """The CRS of the survey and every observation; ``what`` names the option it came from."""

    crs: CRS
    observations: list[GcpObservation]
    what: str = "--gcps"
    path: Path | None = None

    @property
    def label(self) -> str:
        """The option and the file's name: ``--gcps gcp_list.txt``."""
        return f"{self.what} {self.path.name}" if self.path is not None else self.what


@dataclass(frozen=True)
class SurveyPoint:
    """One surveyed point: its name, role, WGS84 position, observations, and its X/Y swapped (for the swap test)."""

    name: str
    role: str
    lat: float
    lon: float
    h: float
    observations: tuple[GcpObservation, ...]
    swapped: tuple[float, float, float] | None = None


def looks_like_data(fields: list[str]) -> bool:
    """A line of at least six fields whose first five are numbers: an observation, not a CRS header."""
    try:
        [float(value) for value in fields[:5]]
    except ValueError:
        return False
    return len(fields) >= 6


def header_crs(line: str, path: Path, what: str = "--gcps") -> CRS:
    """The CRS of an OpenDroneMap header line ("WGS84 UTM 15N" is EPSG:32615)."""
    if looks_like_data(line.split()):
        raise BadInputError(f"{what} {path.name} line 1: no CRS header (the first line must name the CRS of the "
                            "coordinates, e.g. EPSG:32615 or WGS84 UTM 15N)")
    match = UTM_HEADER.match(line.strip())
    if match:
        zone = int(match.group(1))
        if not 1 <= zone <= 60:
            raise BadInputError(f"{what} {path.name} line 1: UTM zone {zone} out of range")
        line = f"EPSG:{(32600 if match.group(2).upper() == 'N' else 32700) + zone}"
    return parse_crs(line, f"{what} {path.name} line 1")


def parse_gcp_list(path: Path, what: str = "--gcps", prefix: str = "gcp") -> GcpList:
    """Read a ``gcp_list.txt``; malformed lines are bad input with their line number.

    Unnamed points are ``{prefix}1``, ``{prefix}2``, ... in the file order of their first line.
    """
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read {what} {path}: {exc}") from exc
    numbered = [(n, line.split("#", 1)[0].strip()) for n, line in enumerate(lines, start=1)]
    numbered = [(n, text) for n, text in numbered if text]
    if not numbered:
        raise BadInputError(f"{what} {path} is empty")
    crs = header_crs(numbered[0][1], path, what)
    observations = []
    unnamed: dict[tuple[float, float, float], str] = {}
    for number, text in numbered[1:]:
        fields = text.split()
        if len(fields) < 6:
            raise BadInputError(f"{what} {path.name} line {number}: expected 'X Y Z px py image_name [gcp_name]'")
        try:
            x, y, z, px, py = (float(v) for v in fields[:5])
        except ValueError:
            raise BadInputError(f"{what} {path.name} line {number}: not a number in {text!r}") from None
        if not all(math.isfinite(v) for v in (x, y, z, px, py)):
            raise BadInputError(f"{what} {path.name} line {number}: non-finite value (coordinates and pixels must "
                                "be finite numbers)")
        if len(fields) >= 7:
            gcp_name = fields[6]
        else:
            gcp_name = unnamed.setdefault((x, y, z), f"{prefix}{len(unnamed) + 1}")
        observations.append(GcpObservation(number, x, y, z, px, py, fields[5], gcp_name))
    if not observations:
        raise BadInputError(f"{what} {path} holds no observation")
    return GcpList(crs, observations, what, path)


def delivered_gcp_list(delivery: Delivery | None) -> GcpList | None:
    """OpenSfM's ``ground_control_points.json`` (WGS84 lon, lat, h) as a :class:`GcpList`; None without one."""
    if delivery is None or not delivery.gcps:
        return None
    observations = [GcpObservation(0, gcp.lon, gcp.lat, gcp.h, x, y, image, gcp.name)
                    for gcp in delivery.gcps for image, x, y in gcp.observations]
    return (GcpList(parse_crs("EPSG:4979", "ground_control_points.json"), observations, "ground_control_points.json")
            if observations else None)


def gcp_list_for(path: Path | None, delivery: Delivery | None) -> GcpList | None:
    """``--gcps FILE`` when given, else the delivery's ``ground_control_points.json``, else None."""
    return parse_gcp_list(path) if path is not None else delivered_gcp_list(delivery)


def grouped(gcp_list: GcpList) -> dict[str, list[GcpObservation]]:
    """The observations by GCP name; one name with two positions is bad input."""
    groups: dict[str, list[GcpObservation]] = {}
    for observation in gcp_list.observations:
        groups.setdefault(observation.gcp_name, []).append(observation)
    for name, observations in groups.items():
        first = observations[0]
        if any((o.x, o.y, o.z) != (first.x, first.y, first.z) for o in observations):
            raise BadInputError(f"{gcp_list.what} line {observations[-1].line}: GCP {name!r} has differing "
                                "coordinates")
    return groups


def swapped_positions(gcp_list: GcpList, firsts: list[GcpObservation],
                      height_unit: str | None) -> list[tuple[float, float, float]] | None:
    """The WGS84 positions with X and Y swapped, or None when those are no positions at all."""
    try:
        lat, lon, h, _ = survey_to_wgs84(gcp_list.crs, np.array([o.y for o in firsts]),
                                         np.array([o.x for o in firsts]), np.array([o.z for o in firsts]),
                                         height_unit, gcp_list.what)
    except BadInputError:
        return None
    return list(zip(lat.tolist(), lon.tolist(), h.tolist(), strict=True))


def survey_points(gcp_lists: list[GcpList], checkpoints: set[str] | None, height_unit: str | None,
                  with_swapped: bool = True) -> tuple[list[SurveyPoint], str]:
    """Every surveyed point, in WGS84, with its role; the height unit used (of the first list).

    ``checkpoints`` names the checkpoints (None: no names given); the points of a list
    read from ``--checkpoints FILE`` are all checkpoints. Names are unique across lists.
    ``with_swapped`` also converts X and Y swapped (for the control similarity's swap test).
    """
    points: list[SurveyPoint] = []
    units: list[str] = []
    for gcp_list in gcp_lists:
        groups = grouped(gcp_list)
        names = sorted(groups)
        clash = [name for name in names if any(p.name == name for p in points)]
        if clash:
            raise BadInputError(f"{gcp_list.what}: the GCP name {clash[0]!r} is used twice across the GCP files "
                                "(names must be unique)")
        firsts = [groups[name][0] for name in names]
        lat, lon, h, unit = survey_to_wgs84(gcp_list.crs, np.array([o.x for o in firsts]),
                                            np.array([o.y for o in firsts]), np.array([o.z for o in firsts]),
                                            height_unit, gcp_list.what)
        units.append(unit)
        swapped = swapped_positions(gcp_list, firsts, height_unit) if with_swapped else None
        for k, name in enumerate(names):
            is_checkpoint = gcp_list.what == "--checkpoints" or (checkpoints is not None and name in checkpoints)
            points.append(SurveyPoint(name, CHECKPOINT if is_checkpoint else CONTROL, float(lat[k]), float(lon[k]),
                                      float(h[k]), tuple(groups[name]), swapped[k] if swapped else None))
    if checkpoints is not None:
        unknown = sorted(checkpoints - {p.name for p in points})
        if unknown:
            known = ", ".join(sorted(p.name for p in points)[:8])
            raise BadInputError(f"--checkpoints: {unknown[0]!r} is not a GCP of the file (its GCPs: {known}"
                                f"{', ...' if len(points) > 8 else ''})")
    return points, ",".join(dict.fromkeys(units))


def triangulate(reconstruction: pycolmap.Reconstruction, observations: list[GcpObservation], seed: int,
                images: ImageNames | None = None) -> tuple[np.ndarray | None, int, int]:
    """The model-frame point of one GCP, its usable observation count and inlier count.

    ``images`` resolves the observations' image names (exact, or by case); without it they are matched exactly.
    """
    by_name = registered_images(reconstruction)
    named = [(o, images.image_of(o.image_name) if images is not None else o.image_name) for o in observations]
    usable = [(o, by_name[name]) for o, name in named if name in by_name]
    if len(usable) < 2:
        return None, len(usable), 0
    options = pycolmap.EstimateTriangulationOptions()
    options.ransac.random_seed = seed
    try:
        result = pycolmap.estimate_triangulation(
            np.array([[o.px, o.py] for o, _ in usable], dtype=np.float64),
            [image.cam_from_world() for _, image in usable],
            [reconstruction.camera(image.camera_id) for _, image in usable],
            options,
        )
    except (ValueError, RuntimeError):  # degenerate views: the GCP is reported as not triangulated
        return None, len(usable), 0
    if result is None:
        return None, len(usable), 0
    return np.asarray(result["xyz"], dtype=np.float64).reshape(3), len(usable), int(np.sum(result["inliers"]))


@dataclass(frozen=True)
class PlacedGcp:
    """A surveyed point and its triangulation through the model (``xyz`` None when it has fewer than 2 views)."""

    point: SurveyPoint
    xyz: np.ndarray | None
    n_usable: int
    n_inliers: int
    not_measured: str | None = None  # why there is no xyz

    def base_row(self) -> dict[str, Any]:
        """The row fields every GCP has, before any error."""
        return {"gcp": self.point.name, "role": self.point.role, "n_observations": len(self.point.observations),
                "n_usable": self.n_usable, "n_inliers": self.n_inliers, "error_m": None, "error_h_m": None,
                "error_v_m": None, "triangulated": self.xyz is not None, "not_measured": self.not_measured}


def place_gcps(reconstruction: pycolmap.Reconstruction, points: list[SurveyPoint], seed: int,
               images: ImageNames | None = None) -> list[PlacedGcp]:
    """Each surveyed point triangulated from its observations in the registered images, or why it is not.

    ``images`` resolves the image names (:func:`match_image_names`); without it, against the registered names.
    """
    registered = set(registered_images(reconstruction))
    if images is None:
        images = match_image_names((o.image_name for p in points for o in p.observations), registered)
    placed = []
    for point in points:
        xyz, n_usable, n_inliers = triangulate(reconstruction, list(point.observations), seed, images)
        reason = None if xyz is not None else unmeasured_reason([o.image_name for o in point.observations], images,
                                                                 registered, n_usable)
        placed.append(PlacedGcp(point, xyz, n_usable, n_inliers, reason))
    return placed


def survey_enu(points: list[SurveyPoint], frame: LocalFrame) -> np.ndarray:
    """(n, 3) ENU metres of the surveyed positions in ``frame``."""
    if not points:
        return np.empty((0, 3))
    return frame.enu(np.array([p.lat for p in points]), np.array([p.lon for p in points]),
                     np.array([p.h for p in points]))


def error_rows(placed: list[PlacedGcp], similarity: Similarity, frame: LocalFrame
               ) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """Per-GCP rows with their errors ``S(model) - survey`` (ENU metres), and the error vectors by name."""
    rows: list[dict[str, Any]] = []
    errors: dict[str, np.ndarray] = {}
    for gcp in placed:
        row = gcp.base_row()
        if gcp.xyz is not None:
            survey = survey_enu([gcp.point], frame)[0]
            error = similarity.apply(gcp.xyz.reshape(1, 3))[0] - survey
            errors[gcp.point.name] = error
            row.update({**vector_fields("error", error), "model_xyz": gcp.xyz.tolist(),
                        "survey_enu_m": survey.tolist()})
        rows.append(row)
    return rows, errors


def error_summary(n_gcps: int, errors: list[np.ndarray], checkpoint_accuracy: tuple[float, float] | None,
                  what: str) -> dict[str, Any]:
    """``gcp_rmse_m``, ``_h_m``, ``_v_m``, ``_median_m``, ``_max_m`` and ``survey_gcp`` of some GCP errors."""
    vectors = np.array(errors, dtype=np.float64).reshape(-1, 3)
    stats = ResidualStats.of(vectors)
    return {"n_gcps": n_gcps, "n_gcps_triangulated": None, "gcp_rmse_m": stats.rmse, "gcp_rmse_h_m": stats.rmse_h,
            "gcp_rmse_v_m": stats.rmse_v, "gcp_median_m": stats.median, "gcp_max_m": stats.max,
            "survey_gcp": survey_statistics(vectors, checkpoint_accuracy, what).to_dict()}


def evaluate_gcps(placed: list[PlacedGcp], similarity: Similarity, frame: LocalFrame,
                  checkpoint_accuracy: tuple[float, float] | None = None,
                  ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Under the camera similarity: summary (``gcp_rmse_m`` etc., ``survey_gcp``) and per-GCP rows, ENU metres.

    ``checkpoint_accuracy`` (H, V) is the survey RMSE of the GCPs themselves (the ASPRS
    product accuracy in ``survey_gcp``). Each row keeps the model-frame point
    (``model_xyz``) and the survey in ENU metres (``survey_enu_m``) for the as-delivered check.
    """
    rows, errors = error_rows(placed, similarity, frame)
    summary = error_summary(len(placed), list(errors.values()), checkpoint_accuracy,
                            "GCP checkpoints after the fitted similarity")
    summary["n_gcps_triangulated"] = len(errors)
    return summary, rows
