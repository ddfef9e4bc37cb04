"""The report's drawings of the shapes of the camera residuals, each only where it is significant.

- the consensus residual against capture order, with every run of outliers shaded;
- the along-track residual against speed, with the fitted ``along_m = -speed * dt``;
- the vertical residual against ``rho^2``, with the fitted ``u = a + b * rho^2``.

Inline SVG like the rest of the page; every string from the data is escaped.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from html import escape
from typing import Any

from colmap_holdout.accuracy.cameras.shapes import dome_line, run_line, timing_line

WIDTH, HEIGHT, LEFT, RIGHT, TOP, BOTTOM = 760, 280, 64, 20, 16, 44
INLIER, OUTLIER, FIT, BAND = "#21918c", "#cf222e", "#9a6700", "#fde2e1"


@dataclass(frozen=True)
class Point:
    """One image in a drawing."""

    x: float
    y: float
    outlier: bool
    label: str


def span(values: Sequence[float]) -> tuple[float, float]:
    """The range of ``values`` with a 5% margin (a unit range around a single value)."""
    low, high = min(values), max(values)
    pad = (high - low) * 0.05 or 1.0
    return low - pad, high + pad


def scatter(title: str, points: Sequence[Point], x_label: str, y_label: str,
            line: tuple[float, float, float, float] | None = None,
            bands: Sequence[tuple[float, float]] = ()) -> str:
    """An SVG scatter of ``points`` (outliers red), a fitted line and shaded x-ranges."""
    x_low, x_high = span([p.x for p in points] + [v for band in bands for v in band])
    y_low, y_high = span([p.y for p in points] + ([line[1], line[3]] if line else []) + [0.0])

    def sx(value: float) -> float:
        return LEFT + (WIDTH - LEFT - RIGHT) * (value - x_low) / (x_high - x_low)

    def sy(value: float) -> float:
        return TOP + (HEIGHT - TOP - BOTTOM) * (1 - (value - y_low) / (y_high - y_low))

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" role="img" '
             f'aria-label="{escape(title)}">']
    for start, stop in bands:
        parts.append(f'<rect x="{sx(start):.1f}" y="{TOP}" width="{max(sx(stop) - sx(start), 2.0):.1f}" '
                     f'height="{HEIGHT - TOP - BOTTOM}" fill="{BAND}"/>')
    parts.append(f'<line x1="{LEFT}" x2="{WIDTH - RIGHT}" y1="{sy(0.0):.1f}" y2="{sy(0.0):.1f}" stroke="#d0d7de"/>')
    for value, height in ((y_low, HEIGHT - BOTTOM), (y_high, TOP + 10)):
        parts.append(f'<text x="{LEFT - 6}" y="{height}" font-size="11" text-anchor="end">'
                     f'{escape(f"{value:.3g}")}</text>')
    for value, anchor in ((x_low, "start"), (x_high, "end")):
        parts.append(f'<text x="{sx(value):.1f}" y="{HEIGHT - BOTTOM + 14}" font-size="11" '
                     f'text-anchor="{anchor}">{escape(f"{value:.3g}")}</text>')
    if line is not None:
        parts.append(f'<line x1="{sx(line[0]):.1f}" y1="{sy(line[1]):.1f}" x2="{sx(line[2]):.1f}" '
                     f'y2="{sy(line[3]):.1f}" stroke="{FIT}" stroke-width="2" stroke-dasharray="6,4"/>')
    for point in points:
        colour = OUTLIER if point.outlier else INLIER
        parts.append(f'<circle cx="{sx(point.x):.1f}" cy="{sy(point.y):.1f}" r="4" fill="{colour}">'
                     f'<title>{escape(point.label)}</title></circle>')
    parts.append(f'<text x="{(LEFT + WIDTH - RIGHT) / 2:.0f}" y="{HEIGHT - 8}" font-size="11" '
                 f'text-anchor="middle">{escape(x_label)}</text>'
                 f'<text x="14" y="{(HEIGHT - BOTTOM + TOP) / 2:.0f}" font-size="11" text-anchor="middle" '
                 f'transform="rotate(-90 14 {(HEIGHT - BOTTOM + TOP) / 2:.0f})">{escape(y_label)}</text></svg>')
    return "".join(parts)


def with_fields(images: Sequence[dict[str, Any]], *keys: str) -> list[dict[str, Any]]:
    """The image rows that carry every one of ``keys``."""
    return [row for row in images if all(row.get(key) is not None for key in keys)]


def runs_plot(shapes: dict[str, Any], images: Sequence[dict[str, Any]]) -> str:
    """Consensus residual against capture order; the runs shaded."""
    rows = with_fields(images, "capture_order", "consensus_residual_m")
    points = [Point(row["capture_order"], row["consensus_residual_m"], bool(row.get("outlier")),
                    f'{row["name"]}: {row["consensus_residual_m"]:.3g} m') for row in rows]
    bands = [(run["first_order"] - 0.5, run["first_order"] + run["count"] - 0.5) for run in shapes["runs"]]
    order = "capture time" if shapes["order_from"] == "capture_time" else "image name (no capture times)"
    return scatter("consensus residual against capture order", points, f"image, in order of {order}",
                   "consensus residual (m)", bands=bands)


def timing_plot(shapes: dict[str, Any], images: Sequence[dict[str, Any]]) -> str:
    """Along-track residual against speed; the fitted ``-speed * dt``."""
    rows = with_fields(images, "speed_m_s", "along_m")
    points = [Point(row["speed_m_s"], row["along_m"], bool(row.get("outlier")),
                    f'{row["name"]}: {row["along_m"]:.3g} m at {row["speed_m_s"]:.3g} m/s') for row in rows]
    top = max(p.x for p in points)
    dt = shapes["timing_offset_s"]
    return scatter("along-track residual against speed", points, "GNSS speed (m/s)",
                   "along-track residual (m)", line=(0.0, 0.0, top, -top * dt))


def dome_plot(shapes: dict[str, Any], images: Sequence[dict[str, Any]]) -> str:
    """Vertical residual against rho^2; the fitted ``a + b rho^2`` (a from the inliers' means)."""
    rows = with_fields(images, "rho_m", "consensus_residual_v_m")
    points = [Point(row["rho_m"] ** 2, row["consensus_residual_v_m"], bool(row.get("outlier")),
                    f'{row["name"]}: {row["consensus_residual_v_m"]:+.3g} m at {row["rho_m"]:.3g} m')
              for row in rows]
    inliers = [p for p in points if not p.outlier]
    b = shapes["dome_m"] / shapes["dome_rho_max_m"] ** 2
    a = sum(p.y for p in inliers) / len(inliers) - b * sum(p.x for p in inliers) / len(inliers)
    top = shapes["dome_rho_max_m"] ** 2
    return scatter("vertical residual against squared distance from the centre", points,
                   "rho^2, squared horizontal distance from the inliers' centroid (m^2)",
                   "vertical residual (m)", line=(0.0, a, top, a + b * top))


def shape_section(align: dict[str, Any]) -> str:
    """The drawings of the significant shapes (runs, timing offset, dome); empty when none is."""
    shapes = align.get("summary", {}).get("shapes") or {}
    images = align.get("images", [])
    if shapes.get("reason"):
        return ""
    out = []
    if shapes.get("runs"):
        lines = "".join(f"<li>{escape(run_line(run))}</li>" for run in shapes["runs"])
        out.append(f"<h3>Runs of outliers in capture order</h3><ul>{lines}</ul>{runs_plot(shapes, images)}")
    if shapes.get("timing_offset_significant"):
        out.append(f"<h3>Timing offset</h3><p>{escape(timing_line(shapes))}.</p>{timing_plot(shapes, images)}")
    if shapes.get("dome_significant"):
        out.append(f"<h3>Dome</h3><p>{escape(dome_line(shapes))}.</p>{dome_plot(shapes, images)}")
    if not out:
        return ""
    return ('<h2 id="shapes">The shape of the camera residuals (external accuracy)</h2>'
            '<p class="small">Consensus residuals (model minus GNSS, ENU metres, in-sample); red points are '
            'consensus outliers. Only the significant shapes are drawn.</p>' + "".join(out))
