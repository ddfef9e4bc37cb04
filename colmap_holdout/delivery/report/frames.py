"""The frame each of the report's maps and tables is drawn in: the camera GNSS, the control GCPs, or as delivered.

Every frame is east-north-up metres. The camera GNSS frame is centred on the cameras' GNSS
positions (the model through the camera similarity); the control GCPs frame on the median
control point (the model through the control similarity, where the GCPs fix the frame); as
delivered is the model's own declared frame (``--model-frame``), with no fit.
"""

from __future__ import annotations

from html import escape
from typing import Any

from colmap_holdout.accuracy.control.frame import CAMERA_GNSS, CONTROL_REFERENCE, MODEL_FRAME

AS_DELIVERED = "as delivered"
FRAME_NAMES = {CAMERA_GNSS: "camera GNSS", CONTROL_REFERENCE: "control GCPs", MODEL_FRAME: AS_DELIVERED}
#: Each ``survey_*`` block's frame, where it does not follow the GCPs' or the metric reference.
BLOCK_FRAMES = {"survey_consensus": CAMERA_GNSS, "survey_cv": CAMERA_GNSS, "survey_delivered": MODEL_FRAME,
                "survey_gcp_delivered": MODEL_FRAME}


FRAME_DESCRIPTIONS = {
    CAMERA_GNSS: "east-north-up metres about the cameras' GNSS positions; the model through the camera similarity",
    CONTROL_REFERENCE: "east-north-up metres about the median control point; the model through the control "
                       "similarity",
    MODEL_FRAME: "the delivery's declared frame, in east-north-up metres, with no fit",
}


def frame_note(key: str | None) -> str:
    """The caption line under a map or table that names its frame (HTML, escaped)."""
    description = FRAME_DESCRIPTIONS.get(key or "", "model units: no reference put the model in metres")
    return f'<p class="small frame">Frame: {escape(frame_name(key))} ({escape(description)}).</p>'


def frame_name(key: str | None) -> str:
    """``camera GNSS``, ``control GCPs`` or ``as delivered`` (``no metric frame`` for None)."""
    return FRAME_NAMES.get(key or "", "no metric frame")


def in_frame(key: str | None) -> str:
    """"in the camera GNSS frame", "in the control GCPs frame", "as delivered (no fit)"."""
    name = frame_name(key)
    return f"{name} (no fit)" if name == AS_DELIVERED else f"in the {name} frame"


def plan_label(key: str | None) -> str:
    """The label of a plan view's north arrow: "east-north, camera GNSS frame"."""
    name = frame_name(key)
    return f"east-north, {name}" if name == AS_DELIVERED else f"east-north, {name} frame"


def metric_frame(summary: dict[str, Any]) -> str | None:
    """The frame of the survey data (overlap map, orientation): the reference that put the model in metres."""
    return summary.get("metric_frame")


def gcp_frame(summary: dict[str, Any]) -> str:
    """The frame of the GCP table, the GCP map and the GCP survey statistics (``gcp_reference``)."""
    return str(summary.get("gcp_reference") or CAMERA_GNSS)


def surface_frame(summary: dict[str, Any]) -> str | None:
    """The frame of the dz map: as delivered under ``--model-frame``, else the metric reference's."""
    if str(summary.get("surface_compared_as") or "").startswith(AS_DELIVERED):
        return MODEL_FRAME
    return metric_frame(summary)


def block_frame(key: str, summary: dict[str, Any]) -> str | None:
    """The frame of one ``survey_*`` block of the survey statistics."""
    if key in BLOCK_FRAMES:
        return BLOCK_FRAMES[key]
    if key.startswith("survey_gcp"):  # after a fitted similarity: the control one, or the metric reference's
        return CONTROL_REFERENCE if gcp_frame(summary) == CONTROL_REFERENCE else metric_frame(summary)
    if key == "survey_surface":
        return surface_frame(summary)
    return metric_frame(summary)
