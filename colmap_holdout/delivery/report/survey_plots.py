"""The report's "Survey data" section: the figures' lines, the overlap map, the track-length histogram, orientation.

The overlap map draws each cell in Pix4D's band colours (red 1, orange 2, yellow 3-4,
green 5 or more images; white none), with the camera centres and the GCPs on it. Runs of
equal colour along a row are one rectangle, so the page stays small at 200 x 200 cells.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape
from typing import Any

from colmap_holdout.accuracy.survey_data.lines import survey_lines
from colmap_holdout.accuracy.survey_data.overlap import map_counts
from colmap_holdout.delivery.report.frames import frame_note, metric_frame, plan_label
from colmap_holdout.delivery.report.svg import scale_bar
from colmap_holdout.io.formatting import fmt

SIZE, MARGIN, LEGEND_W = 520, 40, 170
NUM = ' class="num"'
BAND_COLOURS = (("1 image", "#d73027"), ("2 images", "#fc8d59"), ("3-4 images", "#fee08b"),
                ("5 or more", "#1a9850"))
ORIENTATION_COLUMNS = (("name", "image"), ("gimbal_yaw_deg", "gimbal yaw"), ("gimbal_pitch_deg", "pitch"),
                       ("gimbal_roll_deg", "roll"), ("orientation_error_deg", "error (deg)"),
                       ("orientation_error_after_bias_deg", "after bias (deg)"), ("orientation_outlier", "outlier"))


def band_colour(count: int) -> str | None:
    """The Pix4D band colour of an overlap (None for 0)."""
    if count <= 0:
        return None
    return BAND_COLOURS[0 if count == 1 else 1 if count == 2 else 2 if count <= 4 else 3][1]


def cell_rects(counts: Sequence[Sequence[int]], x0: float, y0: float, pixel: float) -> list[str]:
    """One rectangle per run of equal colour along each row (row 0 is the south edge)."""
    rects = []
    n_rows = len(counts)
    for r, row in enumerate(counts):
        y = y0 + (n_rows - 1 - r) * pixel
        start = 0
        for c in range(1, len(row) + 1):
            if c == len(row) or band_colour(row[c]) != band_colour(row[start]):
                colour = band_colour(row[start])
                if colour is not None:
                    rects.append(f'<rect x="{x0 + start * pixel:.2f}" y="{y:.2f}" width="{(c - start) * pixel:.2f}" '
                                 f'height="{pixel:.2f}" fill="{colour}"/>')
                start = c
    return rects


def overlap_map(grid: dict[str, Any], cameras: Sequence[tuple[str, list[float]]],
                gcps: Sequence[dict[str, Any]], frame: str) -> str:
    """The overlap grid in band colours, with the camera centres (dots) and GCPs (diamonds, red when low_overlap)."""
    counts = map_counts(grid)
    side, (e0, n0) = float(grid["side_m"]), grid["origin_en_m"]
    extent = max(len(counts[0]), len(counts)) * side
    pixel = (SIZE - 2 * MARGIN) / max(len(counts[0]), len(counts))

    def xy(east: float, north: float) -> tuple[float, float]:
        return MARGIN + (east - e0) / side * pixel, MARGIN + (len(counts) - (north - n0) / side) * pixel

    parts = [f'<svg id="overlap-map" xmlns="http://www.w3.org/2000/svg" width="{SIZE + LEGEND_W}" height="{SIZE}" '
             'role="img" aria-label="overlap map: images seeing each cell" shape-rendering="crispEdges">',
             *cell_rects(counts, MARGIN, MARGIN, pixel)]
    for name, centre in cameras:
        x, y = xy(centre[0], centre[1])
        parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3" fill="#1f2328"><title>{escape(name)}</title></circle>')
    for gcp in gcps:
        if gcp.get("survey_enu_m") is None:
            continue
        x, y = xy(gcp["survey_enu_m"][0], gcp["survey_enu_m"][1])
        colour = "#cf222e" if gcp.get("low_overlap") else "#0969da"
        parts.append(f'<polygon class="gcp" points="{x:.1f},{y - 7:.1f} {x + 7:.1f},{y:.1f} {x:.1f},{y + 7:.1f} '
                     f'{x - 7:.1f},{y:.1f}" fill="{colour}" stroke="#fff"><title>{escape(str(gcp["gcp"]))}: overlap '
                     f'{escape(str(gcp.get("overlap")))}</title></polygon>')
    parts.append(scale_bar(extent, pixel / side, SIZE, MARGIN, frame))
    x0 = SIZE + 16
    for index, (label, colour) in enumerate(BAND_COLOURS):
        parts.append(f'<rect x="{x0}" y="{60 + 22 * index}" width="16" height="16" fill="{colour}"/>'
                     f'<text x="{x0 + 22}" y="{73 + 22 * index}" font-size="11">{escape(label)}</text>')
    parts.append(f'<circle cx="{x0 + 8}" cy="{160}" r="3" fill="#1f2328"/><text x="{x0 + 22}" y="164" '
                 f'font-size="11">camera centre</text><polygon points="{x0 + 8},176 {x0 + 15},183 {x0 + 8},190 '
                 f'{x0 + 1},183" fill="#0969da"/><text x="{x0 + 22}" y="187" font-size="11">GCP (red: low overlap)'
                 f'</text><text x="{x0}" y="48" font-size="11">overlap ({escape(fmt(side, 3))} m cells)</text></svg>')
    return "".join(parts)


def track_histogram(histogram: dict[str, int]) -> str:
    """Bars of the number of 3D points per track length (2 .. 9, 10+)."""
    width, height, left, bottom, top = 520, 240, 56, 40, 20
    labels = list(histogram)
    peak = max(max(histogram.values()), 1)
    step = (width - left - 10) / len(labels)
    parts = [f'<svg id="track-histogram" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             'role="img" aria-label="track-length histogram">',
             f'<line x1="{left}" x2="{width - 10}" y1="{height - bottom}" y2="{height - bottom}" stroke="#57606a"/>']
    for index, label in enumerate(labels):
        value = histogram[label]
        bar = (height - top - bottom) * value / peak
        x = left + index * step
        parts.append(f'<rect x="{x + 0.15 * step:.1f}" y="{height - bottom - bar:.1f}" width="{0.7 * step:.1f}" '
                     f'height="{bar:.1f}" fill="#21918c"><title>track length {escape(label)}: {value} points</title>'
                     f'</rect><text x="{x + step / 2:.1f}" y="{height - bottom + 14}" font-size="11" '
                     f'text-anchor="middle">{escape(label)}</text><text x="{x + step / 2:.1f}" '
                     f'y="{height - bottom - bar - 4:.1f}" font-size="10" text-anchor="middle">{value}</text>')
    parts.append(f'<text x="{left + (width - left) / 2:.0f}" y="{height - 6}" font-size="11" text-anchor="middle">'
                 'track length (images per 3D point)</text></svg>')
    return "".join(parts)


def orientation_table(images: Sequence[dict[str, Any]]) -> str:
    """Per image with a gimbal record: the record, the error before and after the bias; outliers in red."""
    rows = [row for row in images if row.get("orientation_error_deg") is not None]
    head = "".join(f"<th>{escape(header)}</th>" for _, header in ORIENTATION_COLUMNS)
    body = []
    for row in rows:
        css = ' class="fail"' if row.get("orientation_outlier") else ""
        cells = "".join(f'<td{NUM if key != "name" else ""}>{escape(fmt(row.get(key), 4))}</td>'
                        for key, _ in ORIENTATION_COLUMNS)
        body.append(f"<tr{css}>{cells}</tr>")
    return (f'<table id="orientation-table"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody>'
            "</table>")


def survey_data_section(align: dict[str, Any]) -> str:
    """The "Survey data" section: one line per figure, the map, the histogram, the table (warnings: in the cards)."""
    s = align.get("summary", {})
    if "survey_data_units" not in s and "survey_data_reason" not in s:
        return ""
    lines = survey_lines(s)
    out = ['<h2 id="survey-data">Survey data</h2>',
           '<ul id="survey-lines">' + "".join(f"<li>{escape(line)}</li>" for line in lines) + "</ul>"]
    out.append('<p class="small">Their warnings (weakly tied images, low overlap, orientation outliers) are in the '
               'findings above.</p>')
    images = align.get("images", [])
    if s.get("overlap_map"):
        cameras = [(str(row["name"]), row["centre_enu_m"]) for row in images if row.get("centre_enu_m")]
        out.append('<p class="small">Images in which each cell\'s centre, at its ground height, projects inside the '
                   'image through the camera model (Pix4D\'s bands).</p>' + frame_note(metric_frame(s)))
        out.append(overlap_map(s["overlap_map"], cameras, s.get("gcp_points") or [], plan_label(metric_frame(s))))
    elif s.get("overlap_reason"):
        out.append(f'<p class="small">Overlap: {escape(str(s["overlap_reason"]))}.</p>')
    if s.get("track_length_histogram"):
        out.append(f'<p class="small">Track lengths: {s.get("n_points3D")} points, mean '
                   f'{escape(fmt(s.get("mean_track_length"), 3))} images each.</p>')
        out.append(track_histogram(s["track_length_histogram"]))
    if s.get("orientation_bias_deg") is not None:
        out.append('<p class="small">The model\'s camera rotations in NED (through the reference similarity) against '
                   'the DJI gimbal record: the angle of D = R_model R_recorded^T, and after the robust bias.</p>'
                   + frame_note(metric_frame(s)))
        out.append(orientation_table(images))
    elif s.get("orientation_reason"):
        out.append(f'<p class="small">Orientation: {escape(str(s["orientation_reason"]))}.</p>')
    return "".join(out)
