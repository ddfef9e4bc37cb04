"""``report``: a check as one self-contained HTML page (inline CSS and SVG, no scripts, no network).

The page shows the overall verdict beside the caveat (once per page), the four findings
with their evidence, the per-view hold-out errors (log scale, with the mAA thresholds),
the camera positions in plan view coloured by GNSS residual (in-sample circles,
out-of-sample triangles, consensus outliers as red crosses), the camera residuals as
east-north arrows coloured by up, the depth profile (focal factor against the
reprojection RMS rise and the depth, the focal prior marked), the focal drift and the
barometric heights, the outliers listed first, the significant shapes of the camera
residuals (:mod:`colmap_holdout.delivery.report.shape_plots`), the dz map against a reference
surface (:mod:`colmap_holdout.delivery.report.surface_map`), the elevation at surveyed points
(:mod:`colmap_holdout.delivery.report.elevation_section`), the per-view and per-image tables, and the
survey statistics of every ``survey_*`` block of the alignment (per-axis bias, sigma and
RMS; RMSE_H/V/3D, NSSDA 95%, CE90/LE90), as a surveyor's quality report lays them out.
Every string from the data is escaped with
:func:`html.escape`; a Content-Security-Policy forbids anything but inline styles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from html import escape
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.cameras.consensus import OUTLIER_MEANING
from colmap_holdout.accuracy.control.frame import CAMERA_GNSS
from colmap_holdout.accuracy.survey import survey_axis_rows, survey_blocks, survey_figure_rows
from colmap_holdout.delivery.findings.depth_rules import has_camera_gnss
from colmap_holdout.delivery.findings.points import evidence_of_points
from colmap_holdout.delivery.report.badges import VERDICT_COLOURS, badge
from colmap_holdout.delivery.report.elevation_section import elevation_section
from colmap_holdout.delivery.report.frames import block_frame, frame_note, plan_label
from colmap_holdout.delivery.report.gcp_tables import gcp_markers, gcp_section, gcps_on_camera_map
from colmap_holdout.delivery.report.shape_plots import shape_section
from colmap_holdout.delivery.report.surface_map import surface_section
from colmap_holdout.delivery.report.survey_plots import survey_data_section
from colmap_holdout.delivery.report.svg import colour_bar, ramp_colour, scale_bar
from colmap_holdout.io.formatting import fmt
from colmap_holdout.meta import CAVEAT
from colmap_holdout.sample import sample_workspace

OUTPUT_NAME = "holdout_report.html"
CSP = "default-src 'none'; style-src 'unsafe-inline'; img-src data:; base-uri 'none'; form-action 'none'"
CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:24px auto;max-width:1100px;
color:#1f2328;padding:0 16px}
h1{font-size:1.5em;margin:0 0 4px} h2{font-size:1.2em;margin:28px 0 8px;border-bottom:1px solid #d0d7de}
.verdict{font-size:2em;font-weight:700;padding:12px 18px;border-radius:8px;color:#fff;display:inline-block}
.caveat{font-style:italic;background:#f6f8fa;border-left:4px solid #9a6700;padding:8px 12px;margin:10px 0}
.findings{display:flex;gap:12px;flex-wrap:wrap}
.finding{flex:1 1 300px;border:1px solid #d0d7de;border-radius:8px;padding:10px 14px}
.finding h3{margin:0 0 6px;font-size:1.05em} .badge{color:#fff;border-radius:4px;padding:1px 6px;font-weight:700}
.finding ul{margin:6px 0;padding-left:18px} .small{font-size:.85em;color:#57606a}
table{border-collapse:collapse;font-size:.85em;margin:6px 0} th,td{border:1px solid #d0d7de;padding:3px 7px}
th{background:#f6f8fa} td.num{text-align:right;font-variant-numeric:tabular-nums} .fail{color:#cf222e}
svg{background:#fff;border:1px solid #d0d7de;border-radius:6px} .meta td:first-child{font-weight:600}
"""


def cell(value: Any, digits: int = 4) -> str:
    """A table cell as escaped text (the terminal tables' formatting)."""
    return escape(fmt(value, digits))


def table(rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str]], numeric: frozenset[str],
          digits: int = 4) -> str:
    """An HTML table of rows: ``columns`` pairs each row key with its header."""
    head = "".join(f"<th>{escape(header)}</th>" for _, header in columns)
    body = []
    for row in rows:
        cells = []
        for key, _ in columns:
            css = ' class="num"' if key in numeric else ""
            cells.append(f"<td{css}>{cell(row.get(key), digits)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def finding_card(finding: dict[str, Any]) -> str:
    """One finding: its verdict, headline, evidence lines and warnings."""
    items = "".join(f"<li>{escape(line)}</li>" for line in finding["lines"])
    warnings = "".join(f"<li>{escape(w)}</li>" for w in finding["warnings"])
    return (f'<div class="finding"><h3>{escape(finding["title"])} {badge(finding["verdict"])}</h3>'
            f'<div>{escape(finding["headline"])}</div><ul>{items}</ul>'
            + (f'<div class="small">warnings:</div><ul class="small">{warnings}</ul>' if warnings else "")
            + "</div>")


def error_plot(views: Sequence[dict[str, Any]], thresholds: Sequence[float]) -> str:
    """Per-view hold-out error (degrees, log scale) with the mAA thresholds; failed views in red."""
    width, height, left, right, top, bottom = 760, 300, 60, 20, 20, 90
    errors = [v["err_deg"] for v in views if v.get("err_deg") is not None]
    low = 10 ** math.floor(math.log10(max(min(errors), 1e-6))) if errors else 1e-3
    low = min(low, 1e-3)
    high = 10 ** math.ceil(math.log10(max([*errors, *thresholds, 10.0])))
    span = math.log10(high) - math.log10(low)

    def y(value: float) -> float:
        return top + (height - top - bottom) * (1 - (math.log10(max(value, low)) - math.log10(low)) / span)

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" role="img" '
             'aria-label="hold-out error per held-out view">']
    decade = low
    while decade <= high * 1.0001:
        parts.append(f'<line x1="{left}" x2="{width - right}" y1="{y(decade):.1f}" y2="{y(decade):.1f}" '
                     'stroke="#eaeef2"/>')
        parts.append(f'<text x="{left - 6}" y="{y(decade) + 4:.1f}" font-size="11" text-anchor="end">'
                     f'{escape(f"{decade:g}")}</text>')
        decade *= 10
    for number, threshold in enumerate(thresholds):
        parts.append(f'<line x1="{left}" x2="{width - right}" y1="{y(threshold):.1f}" y2="{y(threshold):.1f}" '
                     'stroke="#9a6700" stroke-dasharray="5,4"/>')
        parts.append(f'<text x="{width - right - 2 - 48 * number}" y="{y(threshold) - 3:.1f}" font-size="10" '
                     f'text-anchor="end" fill="#9a6700">{escape(f"{threshold:g}")} deg</text>')
    n = max(len(views), 1)
    step = (width - left - right) / n
    bar = max(1.0, min(40.0, step * 0.7))
    base = y(low)
    for index, view in enumerate(views):
        x = left + step * (index + 0.5)
        name = escape(str(view["name"]))
        if view.get("localized") and view.get("err_deg") is not None:
            error = float(view["err_deg"])
            top_y = y(error)
            parts.append(f'<rect x="{x - bar / 2:.1f}" y="{top_y:.1f}" width="{bar:.1f}" '
                         f'height="{max(base - top_y, 0.5):.1f}" fill="#21918c"><title>{name}: '
                         f'{error:.4g} deg</title></rect>')
        else:
            parts.append(f'<text x="{x:.1f}" y="{top + 14}" font-size="14" text-anchor="middle" fill="#cf222e">'
                         f'&#x2716;<title>{name}: not re-localised</title></text>')
        if len(views) <= 40:
            parts.append(f'<text x="{x:.1f}" y="{height - bottom + 12}" font-size="10" text-anchor="end" '
                         f'transform="rotate(-45 {x:.1f} {height - bottom + 12})">{name}</text>')
    parts.append(f'<text x="14" y="{(height - bottom + top) / 2:.0f}" font-size="11" '
                 f'transform="rotate(-90 14 {(height - bottom + top) / 2:.0f})" text-anchor="middle">'
                 'err_deg = max(rot, dir) (deg, log)</text></svg>')
    return "".join(parts)


def outlier_marker(x: float, y: float, row: dict[str, Any], inside: bool) -> str:
    """A consensus outlier: a red cross at its GNSS position (at the map's edge when that is off the map)."""
    residual = row.get("consensus_residual_m")
    where = "" if inside else ", GNSS position off the map"
    shown = f"{residual:.2f}" if isinstance(residual, float) else "?"
    label = (f'{escape(str(row["name"]))}: outlier, {shown} m from its GNSS position under the '
             f'consensus fit{where}; the camera or its GNSS tag is wrong')
    return (f'<text x="{x:.1f}" y="{y + 6:.1f}" font-size="18" font-weight="700" text-anchor="middle" '
            f'fill="#cf222e" class="outlier">&#x2716;<title>{label}</title></text>')


def plan_plot(images: Sequence[dict[str, Any]], consensus: bool = False,
              gcps: Sequence[dict[str, Any]] = ()) -> str:
    """Camera positions (east, north; GNSS metres) coloured by residual; held-out images as triangles.

    Consensus outliers are red crosses; the map's extent and colour range come from the
    other images, so that one camera kilometres off does not flatten the rest. With
    ``consensus`` the colours are the consensus fit's residuals (every other image is in
    that fit: all circles) instead of the split fit's, which an outlier drags. ``gcps`` are
    drawn at their surveyed positions (squares control, diamonds checkpoints).
    """
    key = "consensus_residual_m" if consensus else "residual_m"
    placed = [row for row in images if row.get("enu_m") is not None and row.get(key) is not None]
    if not placed:
        return '<p class="small">No GNSS positions: no plan view.</p>'
    outliers = [row for row in placed if row.get("outlier")]
    placed = [row for row in placed if not row.get("outlier")] or outliers
    outliers = [row for row in outliers if row not in placed]
    size, margin, bar_w = 520, 40, 190
    east = [row["enu_m"][0] for row in placed]
    north = [row["enu_m"][1] for row in placed]
    residuals = [row[key] for row in placed]
    extent = max(max(east) - min(east), max(north) - min(north), 1e-9)
    scale = (size - 2 * margin) / extent
    cx, cy = (max(east) + min(east)) / 2, (max(north) + min(north)) / 2
    r_low, r_high = min(residuals), max(residuals)
    r_span = r_high - r_low if r_high > r_low else 1.0
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size + bar_w}" height="{size}" role="img" '
             'aria-label="camera positions coloured by GNSS residual">']
    for row, e, n, r in zip(placed, east, north, residuals, strict=True):
        x = size / 2 + (e - cx) * scale
        yy = size / 2 - (n - cy) * scale
        colour = ramp_colour((r - r_low) / r_span)
        in_fit = consensus or row.get("in_sample")
        label = (f'{escape(str(row["name"]))}: {escape(f"{r:.3g}")} m '
                 f'({"in-sample" if in_fit else "out-of-sample"})')
        if in_fit:
            parts.append(f'<circle cx="{x:.1f}" cy="{yy:.1f}" r="6" fill="{colour}" stroke="#fff">'
                         f'<title>{label}</title></circle>')
        else:
            points = f"{x:.1f},{yy - 9:.1f} {x - 8:.1f},{yy + 6:.1f} {x + 8:.1f},{yy + 6:.1f}"
            parts.append(f'<polygon points="{points}" fill="{colour}" stroke="#000" stroke-width="1.5">'
                         f'<title>{label}</title></polygon>')
    low, high = margin / 2, size - margin / 2
    for row in outliers:
        x = size / 2 + (row["enu_m"][0] - cx) * scale
        yy = size / 2 - (row["enu_m"][1] - cy) * scale
        inside = low <= x <= high and low <= yy <= high
        parts.append(outlier_marker(min(max(x, low), high), min(max(yy, low), high), row, inside))
    parts.append(gcp_markers(gcps, lambda e, n: (size / 2 + (e - cx) * scale, size / 2 - (n - cy) * scale)))
    parts.append(scale_bar(extent, scale, size, margin, plan_label(CAMERA_GNSS)))
    x0 = size + 20
    parts.append(colour_bar(x0))
    if consensus:
        shapes = f'<text x="{x0 + 20}" y="404" font-size="11">inlier (in the consensus fit)</text>'
    else:
        shapes = (f'<text x="{x0 + 20}" y="404" font-size="11">in-sample (in the fit)</text>'
                  f'<polygon points="{x0 + 8},{411} {x0},{426} {x0 + 16},{426}" fill="#888" stroke="#000"/>'
                  f'<text x="{x0 + 20}" y="424" font-size="11">out-of-sample</text>')
    parts.append(f'<text x="{x0 + 24}" y="68" font-size="11">{escape(f"{r_high:.3g}")} m</text>'
                 f'<text x="{x0 + 24}" y="358" font-size="11">{escape(f"{r_low:.3g}")} m</text>'
                 f'<text x="{x0}" y="48" font-size="11">{"consensus" if consensus else "GNSS"} residual</text>'
                 f'<circle cx="{x0 + 8}" cy="400" r="6" fill="#888"/>{shapes}'
                 f'<text x="{x0 + 8}" y="450" font-size="18" font-weight="700" text-anchor="middle" '
                 f'fill="#cf222e">&#x2716;</text>'
                 f'<text x="{x0 + 20}" y="448" font-size="11">consensus outlier</text></svg>')
    return "".join(parts)


def depth_points(summary: dict[str, Any]) -> list[tuple[float, float, float, str]]:
    """(focal factor, RMS rise, depth, kind) of the delivered model, each factor run and the run at the prior."""
    points = [(1.0, 0.0, float(summary["depth_m"]), "delivered")]
    for run in summary.get("depth_runs", []):
        if run.get("rms_rise") is not None and run.get("depth_m") is not None:
            points.append((float(run["factor"]), float(run["rms_rise"]), float(run["depth_m"]), "factor"))
    prior = summary.get("depth_prior_run")
    if prior and prior.get("rms_rise") is not None and prior.get("depth_m") is not None:
        points.append((float(prior["factor"]), float(prior["rms_rise"]), float(prior["depth_m"]), "prior"))
    return sorted(points)


def profile_panel(points: Sequence[tuple[float, float, float, str]], value: int, label: str, x0: float) -> str:
    """One panel of the depth profile: focal factor against one figure (1: RMS rise in %, 2: depth)."""
    width, height, left, bottom, top = 340, 240, 56, 36, 16
    xs = [p[0] for p in points]
    ys = [float(p[value]) * (100 if value == 1 else 1) for p in points]
    x_low, x_high = min(xs) - 0.02, max(xs) + 0.02
    y_low, y_high = min(ys), max(ys)
    pad = (y_high - y_low) * 0.1 or max(abs(y_high) * 0.1, 0.1)
    y_low, y_high = y_low - pad, y_high + pad

    def sx(v: float) -> float:
        return x0 + left + (width - left - 10) * (v - x_low) / (x_high - x_low)

    def sy(v: float) -> float:
        return top + (height - top - bottom) * (1 - (v - y_low) / (y_high - y_low))

    parts = [f'<line x1="{x0 + left}" x2="{x0 + width - 10}" y1="{height - bottom}" y2="{height - bottom}" '
             'stroke="#57606a"/>',
             f'<line x1="{x0 + left}" x2="{x0 + left}" y1="{top}" y2="{height - bottom}" stroke="#57606a"/>',
             '<polyline fill="none" stroke="#21918c" stroke-width="2" points="'
             + " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in zip(xs, ys, strict=True)) + '"/>']
    for (x, _, _, kind), y in zip(points, ys, strict=True):
        colour = {"delivered": "#1f2328", "factor": "#21918c", "prior": "#cf222e"}[kind]
        parts.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="5" fill="{colour}"><title>'
                     f'{escape(kind)}: focal factor {x:.3f}, {escape(label)} {y:.4g}</title></circle>')
        if kind == "prior":
            parts.append(f'<text x="{sx(x) + 7:.1f}" y="{sy(y) - 6:.1f}" font-size="11" fill="#cf222e">prior</text>')
    for v in (y_low + pad, y_high - pad):
        parts.append(f'<text x="{x0 + left - 4}" y="{sy(v) + 4:.1f}" font-size="10" text-anchor="end">'
                     f'{escape(f"{v:.3g}")}</text>')
    for v in sorted(set(xs)):
        parts.append(f'<text x="{sx(v):.1f}" y="{height - bottom + 14}" font-size="10" text-anchor="middle">'
                     f'{escape(f"{v:.2f}")}</text>')
    parts.append(f'<text x="{x0 + left + (width - left) / 2:.0f}" y="{height - 4}" font-size="11" '
                 f'text-anchor="middle">focal factor k</text><text x="{x0 + 12}" y="{top + (height - bottom) / 2:.0f}" '
                 f'font-size="11" text-anchor="middle" transform="rotate(-90 {x0 + 12} '
                 f'{top + (height - bottom) / 2:.0f})">{escape(label)}</text>')
    return "".join(parts)


def depth_plot(summary: dict[str, Any]) -> str:
    """The depth profile: focal factor against the reprojection RMS rise and against the depth; prior in red."""
    points = depth_points(summary)
    units = summary.get("depth_units", "m")
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="700" height="240" role="img" '
            f'aria-label="depth profile">{profile_panel(points, 1, "reprojection RMS rise (%)", 0)}'
            f'{profile_panel(points, 2, f"depth below the cameras ({units})", 350)}</svg>')


def points_section(align: dict[str, Any]) -> str:
    """The 3D points: the depth profile plot, the focal drift and the barometric line."""
    s = align.get("summary", {})
    out = ['<h2 id="points">3D points: the depth scale</h2>']
    if s.get("depth_profile_status") == "ok" and s.get("depth_m") is not None:
        gnss = (f'the camera GNSS {cell(s.get("focal_tolerance_gnss"))} (sigma {cell(s.get("depth_gnss_sigma_m"))} m; '
                f'optimum k {cell(s.get("focal_gnss_optimum"))}; a dash: no constraint)' if has_camera_gnss(s)
                else "no camera GNSS")
        out.append(f'<p class="small">Each focal length fixed at k times its value (k = 1 included), bundle '
                   f'adjustment re-run on a copy (pycolmap). depth_stiffness {cell(s.get("depth_stiffness"))}, '
                   f'depth_per_focal {cell(s.get("depth_per_focal"))}, focal tolerance '
                   f'{cell(s.get("focal_tolerance"))}: the images {cell(s.get("focal_tolerance_images"))} (epsilon '
                   f'{cell(s.get("depth_epsilon"))}, a candidate constant), {gnss}. The depth is fixed only '
                   f'to +-{cell(s.get("depth_uncertainty_m"))} {escape(str(s.get("depth_units")))}. Black: the '
                   'delivered model; red: the run at the focal prior.</p>')
        out.append(depth_plot(s))
    else:
        out.append(f'<p class="small">Depth profile: {escape(str(s.get("depth_profile_status")))} (not '
                   'assessed).</p>')
    evidence = evidence_of_points(s)
    if s.get("focal_drift") is None:
        evidence.append(f"focal drift: {s.get('focal_prior_reason')}")
    if s.get("baro_ratio") is None:
        evidence.append(f"barometer: {s.get('baro_reason')}")
    out.append('<ul id="points-evidence">' + "".join(f"<li>{escape(line)}</li>" for line in evidence) + "</ul>")
    out.append('<p class="small">Focal drift bands (Pix4D): green below 5%, amber 5-20%, red above 20%. '
               f'{escape(str(s.get("baro_assumption") or ""))}</p>')
    return "".join(out)


#: An arrow's head is this share of its length (so a short arrow keeps its shaft visible).
HEAD_SHARE = 0.3


def arrow(x: float, y: float, dx: float, dy: float, colour: str, label: str) -> str:
    """A shaft from (x, y) by (dx, dy) pixels and a head scaled with it (``HEAD_SHARE`` of the length)."""
    length = math.hypot(dx, dy)
    if length <= 0:
        return ""
    ux, uy = dx / length, dy / length
    head = HEAD_SHARE * length
    bx, by = x + dx - head * ux, y + dy - head * uy
    half = 0.5 * head
    return (f'<line x1="{x:.1f}" y1="{y:.1f}" x2="{bx:.1f}" y2="{by:.1f}" stroke="{colour}" '
            f'stroke-width="{min(2.5, max(1.0, 0.15 * length)):.1f}"><title>{label}</title></line>'
            f'<polygon class="arrow-head" points="{x + dx:.1f},{y + dy:.1f} {bx - half * uy:.1f},{by + half * ux:.1f} '
            f'{bx + half * uy:.1f},{by - half * ux:.1f}" fill="{colour}"><title>{label}</title></polygon>')


def residual_arrows(images: Sequence[dict[str, Any]]) -> str:
    """Camera GNSS residuals as arrows (east, north) at each camera, coloured by the up component."""
    placed = [row for row in images if row.get("enu_m") is not None and row.get("residual_enu_m") is not None
              and not row.get("outlier")]
    if not placed:
        return '<p class="small">No GNSS residuals: no arrows.</p>'
    size, margin, bar_w = 520, 50, 190
    east = [row["enu_m"][0] for row in placed]
    north = [row["enu_m"][1] for row in placed]
    extent = max(max(east) - min(east), max(north) - min(north), 1e-9)
    scale = (size - 2 * margin) / extent
    cx, cy = (max(east) + min(east)) / 2, (max(north) + min(north)) / 2
    longest = max(math.hypot(row["residual_enu_m"][0], row["residual_enu_m"][1]) for row in placed) or 1.0
    stretch = 0.12 * (size - 2 * margin) / longest  # pixels per metre of residual
    ups = [row["residual_enu_m"][2] for row in placed]
    bound = max(abs(min(ups)), abs(max(ups)), 1e-9)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size + bar_w}" height="{size}" role="img" '
             'aria-label="camera residual arrows">']
    for row in placed:
        e, n, u = row["residual_enu_m"]
        x = size / 2 + (row["enu_m"][0] - cx) * scale
        y = size / 2 - (row["enu_m"][1] - cy) * scale
        colour = ramp_colour((u + bound) / (2 * bound))
        label = f'{escape(str(row["name"]))}: E {e:+.3f} m, N {n:+.3f} m, U {u:+.3f} m'
        parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="5" fill="{colour}" stroke="#fff"><title>{label}</title>'
                     f'</circle>' + arrow(x, y, e * stretch, -n * stretch, colour, label))
    parts.append(f'<text x="{margin}" y="16" font-size="11" class="frame">N &#x2191; '
                 f'({escape(plan_label(CAMERA_GNSS))}); an arrow of {escape(f"{longest:.3g}")} m '
                 f'is {0.12 * (size - 2 * margin):.0f} px long (camera spacing to scale: '
                 f'{escape(f"{extent:.3g}")} m across)</text>')
    x0 = size + 20
    for step in range(50):
        parts.append(f'<rect x="{x0}" y="{60 + (49 - step) * 6}" width="18" height="6" '
                     f'fill="{ramp_colour(step / 49)}"/>')
    parts.append(f'<text x="{x0 + 24}" y="68" font-size="11">U {escape(f"{bound:+.3g}")} m</text>'
                 f'<text x="{x0 + 24}" y="358" font-size="11">U {escape(f"{-bound:+.3g}")} m</text>'
                 f'<text x="{x0}" y="48" font-size="11">up residual</text></svg>')
    return "".join(parts)


VIEW_COLUMNS = (("name", "view"), ("n_trusted", "trusted"), ("n_inliers", "inliers"), ("localized", "localised"),
                ("rot_err_deg", "rot (deg)"), ("dir_err_deg", "dir (deg)"), ("err_deg", "err (deg)"),
                ("centre_offset", "centre offset"), ("reason", "reason"))
IMAGE_COLUMNS = (("name", "image"), ("sample", "sample"), ("residual_m", "residual (m)"),
                 ("residual_h_m", "horizontal (m)"), ("residual_v_m", "vertical (m)"),
                 ("outlier", "outlier"), ("consensus_residual_m", "consensus (m, in-sample)"),
                 ("cv_residual_m", "CV (m, out-of-sample)"), ("source", "source"), ("rtk_flag", "RTK flag"))
OUTLIER_COLUMNS = (("name", "image"), ("consensus_residual_m", "consensus residual (m)"),
                   ("consensus_residual_h_m", "horizontal (m)"), ("consensus_residual_v_m", "vertical (m)"),
                   ("cv_residual_m", "CV residual (m)"), ("source", "source"))
NUMERIC = frozenset({"n_trusted", "n_inliers", "rot_err_deg", "dir_err_deg", "err_deg", "centre_offset",
                     "residual_m", "residual_h_m", "residual_v_m", "rtk_flag", "n_registered",
                     "consensus_residual_m", "consensus_residual_h_m", "consensus_residual_v_m", "cv_residual_m"})


def outlier_section(align: dict[str, Any]) -> str:
    """The consensus outliers, worst first, with what they mean; empty when there are none."""
    s = align.get("summary", {})
    if not s.get("outliers"):
        return ""
    by_name = {row["name"]: row for row in align.get("images", [])}
    rows = [by_name[name] for name in s["outliers"] if name in by_name]
    return (f'<h2 id="outliers" class="fail">Outliers: {len(rows)} image(s) disagree with their GNSS position</h2>'
            f'<p>Each is more than {escape(fmt(s.get("inlier_threshold_m")))} m from its GNSS position under the '
            f'consensus fit (LO-RANSAC and least-squares refit on the inliers, in-sample); its CV residual is '
            f'out-of-sample. For each, {escape(OUTLIER_MEANING)}.</p>' + frame_note(CAMERA_GNSS)
            + table(rows, OUTLIER_COLUMNS, NUMERIC, digits=7))


def outliers_first(images: Sequence[dict[str, Any]], outliers: Sequence[str]) -> list[dict[str, Any]]:
    """The image rows with the outliers first, worst first, then the rest in their order."""
    rank = {name: index for index, name in enumerate(outliers)}
    return sorted(images, key=lambda row: rank.get(row["name"], len(rank)))


DELIVERED_COLUMNS = (("delivered_residual_m", "as delivered (m)"), ("delivered_residual_h_m", "delivered horiz. (m)"),
                     ("delivered_residual_v_m", "delivered vert. (m)"))
GCP_NUMERIC = frozenset({"n_usable", "error_m", "error_h_m", "error_v_m", "delivered_error_m", "delivered_error_h_m",
                         "delivered_error_v_m", "delivered_residual_m", "delivered_residual_h_m",
                         "delivered_residual_v_m"})


def survey_section(summary: dict[str, Any]) -> str:
    """Every ``survey_*`` block: per-axis error (mean, sigma, RMS), the combined figures, the warnings."""
    blocks = survey_blocks(summary)
    if not blocks:
        return ""
    out = ['<h2 id="survey">Survey statistics (external accuracy)</h2>',
           '<p class="small">Each error is the model position minus the reference position, in east-north-up '
           'metres. RMSE_H, RMSE_V and RMSE_3D as ASPRS Edition 2 (2023) reports them; NSSDA 95% per '
           'FGDC-STD-007.3-1998; CE90 and LE90 parametric (from the RMSE) and empirical (90th percentile, or the '
           'maximum below 10 points).</p>']
    for key, title, block in blocks:
        head = "<tr><th>axis</th><th>mean (bias) m</th><th>sigma m</th><th>RMS m</th></tr>"
        axes = "".join(f"<tr><td>{escape(label)}</td><td class=\"num\">{escape(mean)}</td>"
                       f"<td class=\"num\">{escape(sigma)}</td><td class=\"num\">{escape(rms)}</td></tr>"
                       for label, mean, sigma, rms in survey_axis_rows(block))
        figures = "".join(f"<tr><td>{escape(label)}</td><td class=\"num\">{cell(value)}</td></tr>"
                          for label, value in survey_figure_rows(block, key))
        warnings = "".join(f"<li>{escape(w)}</li>" for w in block.get("warnings", []))
        out.append(f'<h3 id="{escape(key)}">{escape(title)}</h3>{frame_note(block_frame(key, summary))}'
                   f'<table><thead>{head}</thead><tbody>{axes}</tbody>'
                   f'</table><table class="meta"><tbody>{figures}</tbody></table>'
                   + (f'<ul class="small">{warnings}</ul>' if warnings else ""))
    return "".join(out)


def workspace_title(workspace: object) -> str:
    """The workspace as the page's title names it: the bundled sample by its name, not its site-packages path."""
    sample = sample_workspace()
    if workspace is not None and Path(str(workspace)).resolve() == sample.resolve():
        return f"bundled sample ({sample.name})"
    return str(workspace)


def render_report(document: dict[str, Any]) -> str:
    """The whole page for one check document."""
    s = document["summary"]
    verdict = s["verdict"]
    score = document.get("score") or {}
    align = document.get("align")
    views = score.get("views", [])
    thresholds = score.get("parameters", {}).get("thresholds", [1.0, 3.0, 5.0])
    workspace = document["inputs"].get("workspace") or document["inputs"].get("model")
    name = workspace_title(workspace)
    colour = VERDICT_COLOURS.get(verdict, "#57606a")
    tolerance = s.get("tolerance_label") or f'{float(s["tolerance_m"]):g} m'
    out = [
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">",
        f'<meta http-equiv="Content-Security-Policy" content="{escape(CSP)}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>colmap-holdout check: {escape(verdict)} - {escape(name)}</title>",
        f"<style>{CSS}</style></head><body>",
        f"<h1>Delivery check: {escape(name)}</h1>",
        f'<div id="verdict" class="verdict" style="background:{colour}">{escape(verdict)}</div>',
        f'<p id="headline"><strong>{escape(s["headline"])}</strong> &middot; tolerance '
        f'{escape(tolerance)} &middot; minimum registration {float(s["min_registration"]):g}</p>',
        f'<div class="caveat" id="caveat">{escape(document.get("caveat", CAVEAT))}</div>',
        "<h2>Findings</h2><div class=\"findings\">",
        *[finding_card(finding) for finding in document["findings"]],
        "</div>",
    ]
    if align is not None:  # each warning is in its finding's card (not listed again)
        out.append(outlier_section(align))
        out.append(survey_data_section(align))
    out.append("<h2>Hold-out errors per held-out view (internal consistency)</h2>")
    out.append('<p class="small">Each held-out view is re-localised against the 3D points only retained images '
               'triangulate; the dashed lines are the mAA thresholds. A red cross is a view that could not be '
               're-localised: it counts as a failure at every threshold.</p>')
    out.append(error_plot(views, thresholds))
    camera_gnss = align is not None and align.get("summary", {}).get("rmse_m") is not None
    out.append("<h2>Camera positions, coloured by GNSS residual (external accuracy)</h2>")
    if camera_gnss:
        out.append(frame_note(CAMERA_GNSS))
    if align is not None and align.get("summary", {}).get("outliers"):
        out.append('<p class="small">Residuals of the consensus fit (in-sample: every image but the outliers is '
                   'in it); the split fit of the paper is dragged by the outliers, so it does not colour this map. '
                   'A red cross is a consensus outlier, drawn at the map\'s edge when its GNSS position is off '
                   'the map; the map and its colours are scaled to the other images.</p>')
        out.append(plan_plot(align.get("images", []), consensus=True,
                             gcps=gcps_on_camera_map(align.get("summary", {}))))
    elif align is not None:
        out.append('<p class="small">Residuals of the similarity fitted on the retained (in-sample) images; the '
                   'held-out images (triangles) never entered that fit, so their residuals are out-of-sample.</p>')
        out.append(plan_plot(align.get("images", []), gcps=gcps_on_camera_map(align.get("summary", {}))))
    else:
        out.append('<p class="small">No GNSS alignment: external accuracy is unverified.</p>')
    if align is not None and align.get("summary", {}).get("rmse_m") is not None:
        out.append("<h2>Camera residuals: east-north arrows, coloured by up</h2>")
        out.append('<p class="small">Residuals of the similarity fitted on the retained images (model minus GNSS); '
                   'consensus outliers are left out. A coherent pattern (all arrows outward, one colour) is a '
                   'distortion the fit could not absorb.</p>' + frame_note(CAMERA_GNSS))
        out.append(residual_arrows(align.get("images", [])))
    if align is not None:
        out.append(points_section(align))
    out.append("<h2>Held-out views</h2>" + table(views, VIEW_COLUMNS, NUMERIC))
    if align is not None:
        a = align.get("summary", {})
        delivered = a.get("delivered_rmse_m") is not None
        images = [{**row, "sample": "in-sample" if row.get("in_sample") else "out-of-sample"}
                  for row in outliers_first(align.get("images", []), a.get("outliers", []))]
        out.append(shape_section(align))
        out.append("<h2>Images: GNSS residuals</h2>" + (frame_note(CAMERA_GNSS) if camera_gnss else "") + table(
            images, IMAGE_COLUMNS + (DELIVERED_COLUMNS if delivered else ()), NUMERIC | GCP_NUMERIC))
        if delivered:
            out.append(f'<p class="small">residual (m): after the similarity fitted on the retained images (shape); '
                       f'as delivered (m): the model in its declared frame ({escape(str(a["delivered_frame"]))}) '
                       'minus GNSS, with no fit.</p>')
        out.append(gcp_section(a, table, NUMERIC | GCP_NUMERIC))
        out.append(surface_section(a))
        out.append(survey_section(a))
    out.append(elevation_section(s))  # the check's own summary: also without a frame (products with a CRS)
    models = score.get("summary", {}).get("models", [])
    out.append("<h2>Models in the delivery</h2>" + table(
        models, (("index", "sparse/N"), ("n_registered", "registered images"), ("n_points3D", "3D points")),
        NUMERIC | {"index", "n_points3D"}))
    notes = document.get("notes", []) + (align or {}).get("notes", []) + score.get("notes", [])
    if notes:
        out.append("<h2>Notes</h2><ul>" + "".join(f"<li>{escape(n)}</li>" for n in notes) + "</ul>")
    tool = document.get("tool", {})
    meta = [("workspace", workspace), ("model", document["inputs"].get("model")),
            ("database", document["inputs"].get("database")), ("tool", f"{tool.get('name')} {tool.get('version')}"),
            ("pycolmap", tool.get("pycolmap")), ("schema", document.get("schema_version"))]
    out.append('<h2>Inputs</h2><table class="meta">' + "".join(
        f"<tr><td>{escape(k)}</td><td>{cell(v)}</td></tr>" for k, v in meta) + "</table>")
    out.append("</body></html>\n")
    return "\n".join(out)
