"""The report's GCP parts (SPEC "Survey control"): the GCP table, and the GCPs on the camera map (or their own).

The table has one row per GCP: name, role, views, the E/N/U error, horizontal, vertical
and whether it is a control outlier. The error is the one the GCP is judged on: as
delivered under ``model_frame``, after the reference similarity otherwise.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from html import escape
from typing import Any

from colmap_holdout.delivery.report.frames import frame_note, gcp_frame, plan_label

GCP_TABLE_COLUMNS = (("gcp", "GCP"), ("role", "role"), ("n_usable", "views"), ("e_m", "E error (m)"),
                     ("n_m", "N error (m)"), ("u_m", "U error (m)"), ("h_m", "horizontal (m)"),
                     ("v_m", "vertical (m)"), ("cv_error_m", "cross-validation (m)"), ("outlier", "outlier"))
GCP_TABLE_NUMERIC = frozenset({"n_usable", "e_m", "n_m", "u_m", "h_m", "v_m", "cv_error_m"})
ROLE_COLOURS = {"control": "#0969da", "checkpoint": "#1a7f37"}
OUTLIER_COLOUR = "#cf222e"


def judged_error_prefix(summary: dict[str, Any]) -> str:
    """``delivered_error`` under ``model_frame``, else ``error``."""
    return "delivered_error" if summary.get("gcp_reference") == "model_frame" else "error"


def gcp_table_rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The GCP rows with their judged error split into E, N, U."""
    prefix = judged_error_prefix(summary)
    rows = []
    for row in summary.get("gcp_points") or []:
        enu = row.get(f"{prefix}_enu_m") or [None, None, None]
        rows.append({**row, "role": row.get("role", "checkpoint"), "e_m": enu[0], "n_m": enu[1], "u_m": enu[2],
                     "h_m": row.get(f"{prefix}_h_m"), "v_m": row.get(f"{prefix}_v_m"),
                     "outlier": bool(row.get("outlier"))})
    return rows


def gcp_caption(summary: dict[str, Any]) -> str:
    """What the GCP table's errors are."""
    reference = summary.get("gcp_reference")
    if reference == "model_frame":
        return "errors as delivered, in the declared frame, with no fit"
    if reference == "control":
        return ("errors after the control similarity: in-sample for the control points, out of sample for the "
                "checkpoints; the cross-validation error puts every GCP out of sample once")
    return "errors after the camera similarity (no GCP is in that fit)"


def gcp_markers(rows: Sequence[dict[str, Any]], to_xy: Callable[[float, float], tuple[float, float]]) -> str:
    """SVG markers at the surveyed positions: squares for control points, diamonds for checkpoints, outliers red."""
    parts = []
    for row in rows:
        if row.get("survey_enu_m") is None:
            continue
        x, y = to_xy(row["survey_enu_m"][0], row["survey_enu_m"][1])
        role = row.get("role", "checkpoint")
        colour = OUTLIER_COLOUR if row.get("outlier") else ROLE_COLOURS.get(role, "#57606a")
        label = escape(f"{row['gcp']}: {role}{', control outlier' if row.get('outlier') else ''}")
        if role == "control":
            shape = f'<rect x="{x - 5:.1f}" y="{y - 5:.1f}" width="10" height="10"'
        else:
            shape = f'<polygon points="{x:.1f},{y - 7:.1f} {x + 7:.1f},{y:.1f} {x:.1f},{y + 7:.1f} {x - 7:.1f},{y:.1f}"'
        parts.append(f'{shape} fill="none" stroke="{colour}" stroke-width="2" class="gcp"><title>{label}</title>'
                     f'{"</rect>" if role == "control" else "</polygon>"}')
    return "".join(parts)


def gcp_map(summary: dict[str, Any]) -> str:
    """The GCPs alone on a plan (east, north of their reference frame), when no camera map carries them."""
    rows = [row for row in summary.get("gcp_points") or [] if row.get("survey_enu_m") is not None]
    if not rows:
        return ""
    size, margin = 420, 30
    east = [row["survey_enu_m"][0] for row in rows]
    north = [row["survey_enu_m"][1] for row in rows]
    extent = max(max(east) - min(east), max(north) - min(north), 1e-9)
    scale = (size - 2 * margin) / extent
    cx, cy = (max(east) + min(east)) / 2, (max(north) + min(north)) / 2

    def to_xy(e: float, n: float) -> tuple[float, float]:
        return size / 2 + (e - cx) * scale, size / 2 - (n - cy) * scale

    x0 = size + 10
    legend = (f'<text x="{x0}" y="40" font-size="11" fill="{ROLE_COLOURS["control"]}">&#9633; control point</text>'
              f'<text x="{x0}" y="60" font-size="11" fill="{ROLE_COLOURS["checkpoint"]}">&#9671; checkpoint</text>'
              f'<text x="{x0}" y="80" font-size="11" fill="{OUTLIER_COLOUR}">red: control outlier</text>')
    arrow = (f'<text x="{margin}" y="16" font-size="11" class="frame">N &#x2191; '
             f'({escape(plan_label(gcp_frame(summary)))})</text>')
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{size + 150}" height="{size}" role="img" '
            f'aria-label="GCP positions">{gcp_markers(rows, to_xy)}{legend}{arrow}</svg>')


def gcps_on_camera_map(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The GCP rows to draw on the camera map: those whose survey is in the cameras' ENU frame."""
    if summary.get("gcp_reference") == "control":
        return []  # the control frame's origin is the median control point, not the cameras'
    return list(summary.get("gcp_points") or [])


def gcp_section(summary: dict[str, Any], table: Callable[[Sequence[dict[str, Any]], Sequence[tuple[str, str]],
                                                           frozenset[str]], str], numeric: frozenset[str]) -> str:
    """The GCP heading, its reference, the table, and the GCP map where the camera map does not carry them."""
    if not summary.get("gcp_points"):
        return ""
    reference = summary.get("gcp_reference") or "camera_gnss"
    parts = [f'<h2 id="gcps">Ground-control points (reference: {escape(reference)})</h2>',
             f'<p class="small">{escape(gcp_caption(summary))}.</p>', frame_note(gcp_frame(summary)),
             table(gcp_table_rows(summary), GCP_TABLE_COLUMNS, numeric | GCP_TABLE_NUMERIC)]
    if not gcps_on_camera_map(summary) or summary.get("rmse_m") is None:
        parts.append(gcp_map(summary))
    return "".join(parts)
