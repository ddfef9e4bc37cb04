"""The report's map of dz: the delivery's 3D points (east, north) coloured by height minus the reference surface.

The colours span the 5th to 95th percentile of dz, so that a few points on a roof or in
a tree do not flatten the rest; the extremes are drawn at the ends of the ramp.
"""

from __future__ import annotations

from html import escape
from typing import Any

from colmap_holdout.delivery.report.frames import frame_note, plan_label, surface_frame
from colmap_holdout.delivery.report.svg import colour_bar, ramp_colour, scale_bar
from colmap_holdout.io.formatting import fmt

SIZE, MARGIN, BAR_W = 520, 40, 170


def dz_map(points: list[list[float]], low: float, high: float, frame: str) -> str:
    """An SVG of (E, N, dz) points in plan view, coloured from ``low`` to ``high`` dz, with a scale bar (``frame``)."""
    east = [p[0] for p in points]
    north = [p[1] for p in points]
    extent = max(max(east) - min(east), max(north) - min(north), 1e-9)
    scale = (SIZE - 2 * MARGIN) / extent
    cx, cy = (max(east) + min(east)) / 2, (max(north) + min(north)) / 2
    span = high - low if high > low else 1.0
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE + BAR_W}" height="{SIZE}" role="img" '
             'aria-label="3D points coloured by height minus the reference surface">']
    for e, n, dz in points:
        parts.append(f'<circle cx="{SIZE / 2 + (e - cx) * scale:.1f}" cy="{SIZE / 2 - (n - cy) * scale:.1f}" r="2.2" '
                     f'fill="{ramp_colour((dz - low) / span)}"/>')
    parts.append(scale_bar(extent, scale, SIZE, MARGIN, frame))
    x0 = SIZE + 20
    parts.append(colour_bar(x0))
    parts.append(f'<text x="{x0}" y="48" font-size="11">dz (m), p5 to p95</text>'
                 f'<text x="{x0 + 24}" y="68" font-size="11">{escape(f"{high:+.3g}")} m and above</text>'
                 f'<text x="{x0 + 24}" y="358" font-size="11">{escape(f"{low:+.3g}")} m and below</text></svg>')
    return "".join(parts)


def surface_section(summary: dict[str, Any]) -> str:
    """The section on the reference surface: its figures and the dz map; empty without a surface."""
    points = summary.get("surface_map")
    if not points:
        return ""
    s = summary
    return (f'<h2 id="surface">3D points against the reference surface</h2>'
            f'<p>{escape(str(s["surface_file"]))} ({escape(str(s["surface_description"]))}, '
            f'{escape(str(s["surface_crs"]))}); points {escape(str(s["surface_compared_as"]))}. '
            f'dz = delivery minus reference: median {escape(fmt(s["surface_dz_median_m"]))} m, NMAD '
            f'{escape(fmt(s["surface_dz_nmad_m"]))} m, RMSE {escape(fmt(s["surface_dz_rmse_m"]))} m over '
            f'{s["surface_n"]} points ({s["surface_n_uncovered"]} with no reference below them, left out).</p>'
            f'<p class="small">A vertical datum mismatch shows as a constant dz (reported, not removed); in a DSM, '
            f'vegetation and buildings are part of the surface. {len(points)} of the {s["surface_n"]} points are '
            f'drawn.</p>' + frame_note(surface_frame(s))
            + dz_map(points, float(s["surface_dz_p5_m"]), float(s["surface_dz_p95_m"]),
                     plan_label(surface_frame(s))))
