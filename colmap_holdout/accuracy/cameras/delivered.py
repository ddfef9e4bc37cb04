"""As delivered (``--model-frame``): a georeferenced model checked in its own frame, with no fit.

COLMAP's ``model_aligner`` writes a model in ECEF (its default) or in a local ENU frame
whose origin it does not store (``enu:LAT,LON,H`` names it); a model may also be in a
projected or geocentric CRS (``EPSG:CODE``, x y z in metres, z taken as the ellipsoidal
height for a 2D CRS). The model's camera centres (and triangulated GCPs) are converted
with pyproj from that frame to WGS84 and then into the local ENU frame that ``align`` uses
for the GNSS positions; the residual is the model's position minus the reference position,
with no similarity in between. A fitted similarity absorbs exactly the georeferencing
error (a shift, a rotation, a scale) that these figures show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.gnss.frames import ECEF, LocalFrame, parse_crs, to_wgs84
from colmap_holdout.accuracy.sim3 import ResidualStats, fit_similarity, vector_fields
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]

#: A declared frame whose median camera is farther than this from its GNSS position does not fit.
MAX_MEDIAN_OFFSET_M = 10_000.0
#: ... nor one whose spread differs from the GNSS spread by more than this fraction.
MAX_SCALE_ERROR = 0.10
FORMS = "ecef, enu:LAT,LON,H or EPSG:CODE"
DELIVERED_NOTE = ("--model-frame: the delivered_* figures take the model as delivered, in its declared frame, with "
                  "no fit; every other GNSS and GCP figure is the shape after a fitted similarity, which absorbs any "
                  "georeferencing error (shift, rotation, scale)")


@dataclass(frozen=True)
class ModelFrame:
    """A declared model frame: ``ecef``, ``enu`` (with its origin) or a CRS (``EPSG:CODE``)."""

    kind: str
    label: str
    origin: tuple[float, float, float] | None = None
    crs_code: str | None = None


def parse_enu(text: str, body: str) -> ModelFrame:
    """``enu:LAT,LON,H``: the origin of a local east-north-up frame (WGS84, ellipsoidal height)."""
    try:
        lat, lon, h = (float(part) for part in body.split(","))
    except ValueError:
        raise BadInputError(f"--model-frame {text!r}: expected enu:LAT,LON,H (degrees, degrees, metres)") from None
    if not all(math.isfinite(v) for v in (lat, lon, h)) or not (-90 <= lat <= 90 and -180 <= lon <= 360):
        raise BadInputError(f"--model-frame {text!r}: the ENU origin is not a WGS84 position")
    return ModelFrame("enu", f"enu:{lat!r},{lon!r},{h!r}", origin=(lat, lon, h))


def parse_epsg(text: str) -> ModelFrame:
    """``EPSG:CODE``: a projected or geocentric CRS in metres."""
    crs = parse_crs(text, "--model-frame")
    if not (crs.is_projected or crs.is_geocentric):
        raise BadInputError(f"--model-frame {text}: {crs.name} is not projected or geocentric; a model frame "
                            "needs x y z in metres")
    units = {axis.unit_name for axis in crs.axis_info[:2]}
    if not units <= {"metre", "meter"}:
        raise BadInputError(f"--model-frame {text}: {crs.name} is in {', '.join(sorted(units))}, not metres")
    code = crs.to_epsg()
    return ModelFrame("crs", f"EPSG:{code}" if code is not None else text, crs_code=text)


def parse_model_frame(text: str) -> ModelFrame:
    """The frame a ``--model-frame`` value declares; anything else is bad input (one line)."""
    stripped = text.strip()
    lowered = stripped.lower()
    if lowered == "ecef":
        return ModelFrame("ecef", "ecef")
    if lowered.startswith("enu:"):
        return parse_enu(stripped, stripped[4:])
    if lowered.startswith("epsg:") and stripped[5:].strip().isdigit():
        return parse_epsg(stripped)
    raise BadInputError(f"--model-frame {text!r}: expected {FORMS}")


def frame_crs(frame: ModelFrame) -> CRS:
    """The pyproj CRS of an ``ecef`` or ``EPSG:CODE`` frame."""
    return parse_crs(ECEF if frame.kind == "ecef" else str(frame.crs_code), "--model-frame")


def model_to_local(frame: ModelFrame, points: Array, local: LocalFrame) -> Array:
    """(n, 3) model coordinates in the declared frame to (n, 3) ENU metres of ``local``."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if frame.kind == "enu":
        assert frame.origin is not None
        lat, lon, h = LocalFrame(*frame.origin).geodetic(points)
    else:
        try:
            lat, lon, h = to_wgs84(frame_crs(frame), points[:, 0], points[:, 1], points[:, 2])
        except BadInputError as exc:
            raise BadInputError(f"--model-frame {frame.label} does not fit the data: {exc}") from None
    enu = local.enu(lat, lon, h)
    if not np.all(np.isfinite(enu)):
        raise BadInputError(f"--model-frame {frame.label} does not fit the data: the model's coordinates are not "
                            "positions in that frame")
    return enu


def robust_spread(points: Array) -> float:
    """Median distance of the points to their coordinate-wise median (one stray point does not move it)."""
    return float(np.median(np.linalg.norm(points - np.median(points, axis=0), axis=1)))


def check_fit(frame: ModelFrame, delivered: Array, reference: Array) -> None:
    """Bad input when the declared frame plainly is not the model's: too far off, or the wrong scale."""
    offset = float(np.median(np.linalg.norm(delivered - reference, axis=1)))
    if offset > MAX_MEDIAN_OFFSET_M:
        raise BadInputError(f"--model-frame {frame.label} does not fit the data: the median camera is "
                            f"{offset / 1000:.4g} km from its GNSS position (more than {MAX_MEDIAN_OFFSET_M / 1000:g} "
                            "km; is the model georeferenced in that frame?)")
    spread = robust_spread(reference)
    if spread > 0:
        ratio = robust_spread(delivered) / spread
        if abs(ratio - 1) > MAX_SCALE_ERROR:
            raise BadInputError(f"--model-frame {frame.label} does not fit the data: the cameras spread "
                                f"{ratio:.4g} times as far as their GNSS positions (more than "
                                f"{MAX_SCALE_ERROR:.0%} off; is the model in metres, in that frame?)")


def delivered_fields(prefix: str, vectors: Array) -> dict[str, Any]:
    """``{prefix}rmse_m`` and ``_h_m``, ``_v_m``, ``_median_m``, ``_p90_m``, ``_max_m``, ``_bias_enu_m``."""
    stats = ResidualStats.of(vectors)
    return {f"{prefix}rmse_m": stats.rmse, f"{prefix}rmse_h_m": stats.rmse_h, f"{prefix}rmse_v_m": stats.rmse_v,
            f"{prefix}median_m": stats.median, f"{prefix}p90_m": stats.p90, f"{prefix}max_m": stats.max,
            f"{prefix}bias_enu_m": vectors.mean(axis=0).tolist() if len(vectors) else None}


@dataclass
class Delivered:
    """The as-delivered summary fields, per-image row fields and GCP rows."""

    summary: dict[str, Any]
    rows: dict[str, dict[str, Any]]
    gcp_points: list[dict[str, Any]] | None


def delivered_cameras(frame: ModelFrame, names: list[str], centres: Array, reference: Array,
                      local: LocalFrame, declared: bool = True) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Camera centres as delivered against their GNSS positions (ENU metres of ``local``).

    A frame the user declared (``--model-frame``) that plainly does not fit is bad input; a
    frame the delivery itself declares (an OpenSfM reference) is judged as it is.
    """
    delivered = model_to_local(frame, centres, local)
    if declared:
        check_fit(frame, delivered, reference)
    vectors = delivered - reference
    summary = {"delivered_frame": frame.label, "n_delivered": len(names), **delivered_fields("delivered_", vectors),
               "delivered_scale": fit_similarity(delivered, reference, "as-delivered similarity").scale,
               "survey_delivered": survey_statistics(vectors, None, "cameras as delivered").to_dict()}
    rows = {name: vector_fields("delivered_residual", vector) for name, vector in zip(names, vectors, strict=True)}
    return summary, rows


def delivered_gcps(frame: ModelFrame, gcp_points: list[dict[str, Any]], local: LocalFrame,
                   checkpoint_accuracy: tuple[float, float] | None) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Triangulated GCPs as delivered against their survey: ``gcp_delivered_*`` and ``survey_gcp_delivered``."""
    placed = [row for row in gcp_points if row.get("model_xyz") is not None]
    vectors = np.empty((0, 3))
    if placed:
        points = np.array([row["model_xyz"] for row in placed], dtype=np.float64)
        surveys = np.array([row["survey_enu_m"] for row in placed], dtype=np.float64)
        vectors = model_to_local(frame, points, local) - surveys
    errors = {row["gcp"]: vector_fields("delivered_error", vector) for row, vector in zip(placed, vectors, strict=True)}
    rows = [{**row, **errors.get(row["gcp"], {"delivered_error_m": None})} for row in gcp_points]
    summary = {**delivered_fields("gcp_delivered_", vectors),
               "survey_gcp_delivered": survey_statistics(vectors, checkpoint_accuracy,
                                                         "GCP checkpoints as delivered").to_dict()}
    return summary, rows


def deliver(frame_text: str, names: list[str], centres: Array, reference: Array, local: LocalFrame,
            gcp_points: list[dict[str, Any]] | None,
            checkpoint_accuracy: tuple[float, float] | None, declared: bool = True) -> Delivered:
    """Everything ``--model-frame`` adds to ``align``: cameras, and GCPs when there are some.

    ``declared`` is False for the frame an OpenSfM delivery names (its reference), not the user.
    """
    frame = parse_model_frame(frame_text)
    summary, rows = delivered_cameras(frame, names, centres, reference, local, declared)
    summary["delivered_frame_from"] = "--model-frame" if declared else "the delivery's reference_lla"
    if gcp_points is not None:
        gcp_summary, gcp_points = delivered_gcps(frame, gcp_points, local, checkpoint_accuracy)
        summary.update(gcp_summary)
    return Delivered(summary, rows, gcp_points)
