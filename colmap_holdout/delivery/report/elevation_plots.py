"""The Elevation section's drawings: a surface's checkpoints on a plan coloured by dz, and the dz histogram.

The colours are symmetric about dz = 0 (the middle of the ramp) and span +-B, B the 95th
percentile of |dz| over the measured and steep points, so that one blunder does not
flatten the rest; beyond B a point is drawn at the ramp's end. Points with no dz (no
surface, control, excluded) are drawn by their state's own hollow symbol. Every marker
has its name, state, dz and reason as its tooltip.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from html import escape
from typing import Any

import numpy as np

from colmap_holdout.accuracy.elevation.states import CONTROL, EXCLUDED, MEASURED, NO_SURFACE, STEEP
from colmap_holdout.delivery.report.gcp_tables import ROLE_COLOURS
from colmap_holdout.delivery.report.svg import colour_bar, ramp_colour, scale_bar

SIZE, MARGIN, LEGEND_W = 520, 40, 210
#: The colour range never shrinks below this (metres), so a perfect surface is not all at the ramp's ends.
MIN_BOUND_M = 0.001
NO_SURFACE_COLOUR, EXCLUDED_COLOUR = "#57606a", "#cf222e"
CONTROL_COLOUR = ROLE_COLOURS["control"]
#: The legend's entries: the symbol's state, whether vegetated, and its label.
LEGEND = ((MEASURED, False, "measured"), (MEASURED, True, "measured, vegetated (VVA)"),
          (STEEP, False, "steep (not in NVA/VVA)"), (NO_SURFACE, False, "no surface"),
          (CONTROL, False, "control (tests nothing)"), (EXCLUDED, False, "excluded (--exclude)"))
#: Histogram bin widths are one of these times a power of ten.
NICE_STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)
FEET = re.compile(r"\bft(US)?\b|\bfeet\b|\bfoot\b", re.IGNORECASE)


def colour_bound(rows: Sequence[dict[str, Any]]) -> float:
    """B: the 95th percentile of |dz| (metres) over the measured and steep rows, at least :data:`MIN_BOUND_M`."""
    dz = [abs(float(r["dz_m"])) for r in rows if r.get("state") in (MEASURED, STEEP) and r.get("dz_m") is not None]
    return max(float(np.percentile(dz, 95)), MIN_BOUND_M) if dz else MIN_BOUND_M


def dz_colour(dz: float, bound: float) -> str:
    """The ramp's colour of ``dz`` on [-bound, +bound] (0 at the middle; clipped at the ends)."""
    return ramp_colour((dz + bound) / (2 * bound))


def marker(state: str, vegetated: bool, x: float, y: float, colour: str, label: str, css: str = "") -> str:
    """One checkpoint's symbol: by its state; filled with its dz colour where it has a dz."""
    cls = f' class="{css}"' if css else ""
    title = f"<title>{label}</title>" if label else ""
    if state == MEASURED and vegetated:
        return (f'<polygon{cls} points="{x:.1f},{y - 8:.1f} {x + 8:.1f},{y:.1f} {x:.1f},{y + 8:.1f} {x - 8:.1f},'
                f'{y:.1f}" fill="{colour}" stroke="#fff">{title}</polygon>')
    if state == MEASURED:
        return f'<circle{cls} cx="{x:.1f}" cy="{y:.1f}" r="6" fill="{colour}" stroke="#fff">{title}</circle>'
    if state == STEEP:
        return (f'<polygon{cls} points="{x:.1f},{y - 8:.1f} {x - 7:.1f},{y + 5:.1f} {x + 7:.1f},{y + 5:.1f}" '
                f'fill="{colour}" stroke="#1f2328" stroke-width="1.5">{title}</polygon>')
    if state == CONTROL:
        return (f'<rect{cls} x="{x - 5:.1f}" y="{y - 5:.1f}" width="10" height="10" fill="none" '
                f'stroke="{CONTROL_COLOUR}" stroke-width="2">{title}</rect>')
    if state == EXCLUDED:
        return (f'<path{cls} d="M{x - 5:.1f} {y - 5:.1f}L{x + 5:.1f} {y + 5:.1f}M{x - 5:.1f} {y + 5:.1f}'
                f'L{x + 5:.1f} {y - 5:.1f}" stroke="{EXCLUDED_COLOUR}" stroke-width="2.5">{title}</path>')
    return (f'<circle{cls} cx="{x:.1f}" cy="{y:.1f}" r="6" fill="none" stroke="{NO_SURFACE_COLOUR}" '
            f'stroke-width="1.5" stroke-dasharray="2,2">{title}</circle>')


def marker_label(row: dict[str, Any]) -> str:
    """A marker's tooltip (escaped): name, state, dz, and the reason or note."""
    dz = row.get("dz_m")
    text = f"{row['name']}: {row['state']}" + (f", dz {float(dz):+.3f} m" if dz is not None else "")
    why = row.get("reason") or row.get("note")
    return escape(text + (f" ({why})" if why else ""))


def horizontal_unit(frame: str) -> str:
    """The unit of a surface's easting and northing: feet where its frame's CRS says so, else metres."""
    return "ft" if FEET.search(frame) else "m"


def short_frame(frame: str) -> str:
    """The frame's name up to its first comma or bracket ("ENU metres", "WGS 84 / UTM zone 15N")."""
    return re.split(r"[,(]", frame, maxsplit=1)[0].strip() or frame


def checkpoint_map(entry: dict[str, Any], rows: Sequence[dict[str, Any]], svg_id: str) -> str:
    """The surface's checkpoints at (e, n), coloured by dz, with the colour bar, the states' legend and a scale bar."""
    placed = [r for r in rows if r.get("e") is not None and r.get("n") is not None]
    if not placed:
        return '<p class="small">No checkpoint has a position on this surface: no map.</p>'
    east = [float(r["e"]) for r in placed]
    north = [float(r["n"]) for r in placed]
    extent = max(max(east) - min(east), max(north) - min(north), 1.0)
    scale = (SIZE - 2 * MARGIN) / extent
    cx, cy = (max(east) + min(east)) / 2, (max(north) + min(north)) / 2
    bound = colour_bound(placed)
    frame = str(entry.get("frame") or "")
    aria = escape(f"checkpoints on {entry.get('surface')}, coloured by dz")
    parts = [f'<svg id="{escape(svg_id)}" xmlns="http://www.w3.org/2000/svg" width="{SIZE + LEGEND_W}" '
             f'height="{SIZE}" role="img" aria-label="{aria}"><title>{escape(frame)}</title>']
    for row, e, n in zip(placed, east, north, strict=True):
        dz = row.get("dz_m")
        colour = dz_colour(float(dz), bound) if dz is not None else "none"
        parts.append(marker(str(row["state"]), bool(row.get("vegetated")), SIZE / 2 + (e - cx) * scale,
                            SIZE / 2 - (n - cy) * scale, colour, marker_label(row), f"cp {escape(str(row['state']))}"))
    parts.append(scale_bar(extent, scale, SIZE, MARGIN, short_frame(frame), horizontal_unit(frame)))
    x0 = SIZE + 16
    parts.append(f'<text x="{x0}" y="48" font-size="11">dz = surface minus survey (m)</text>{colour_bar(x0)}'
                 f'<text x="{x0 + 24}" y="68" font-size="11">{escape(f"{bound:+.3g}")} m and above</text>'
                 f'<line x1="{x0 + 18}" x2="{x0 + 22}" y1="210" y2="210" stroke="#1f2328"/>'
                 f'<text x="{x0 + 24}" y="214" font-size="11">0 m</text>'
                 f'<text x="{x0 + 24}" y="358" font-size="11">{escape(f"{-bound:+.3g}")} m and below</text>')
    for index, (state, vegetated, label) in enumerate(LEGEND):
        y = 392 + 20 * index
        colour = "#21918c" if state in (MEASURED, STEEP) else "none"
        parts.append(marker(state, vegetated, x0 + 9, y, colour, "")
                     + f'<text x="{x0 + 24}" y="{y + 4}" font-size="11">{escape(label)}</text>')
    parts.append("</svg>")
    return "".join(parts)


def nice_width(span: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten at least ``span``."""
    power = 10 ** math.floor(math.log10(span))
    return next(step * power for step in NICE_STEPS if step * power >= span * (1 - 1e-12))


def histogram_edges(values: Sequence[float], bins: int = 10) -> np.ndarray:
    """Bin edges of a round width, about ``bins`` of them over the values' range (one bin for equal values)."""
    low, high = min(values), max(values)
    span = high - low if high > low else max(abs(low) * 0.1, 0.01)
    width = nice_width(span / bins)
    first = math.floor(low / width)
    count = max(math.ceil(high / width) - first, 1)
    edges = (first + np.arange(count + 1)) * width
    edges[0], edges[-1] = min(edges[0], low), max(edges[-1], high)
    return edges


def axis_unit(width: float) -> tuple[float, str]:
    """The histogram axis's unit for a bin width in metres: metres, or mm or micrometres for fine bins."""
    if width >= 0.01:
        return 1.0, "m"
    return (1e3, "mm") if width >= 1e-5 else (1e6, "\u00b5m")


def edge_label(value: float, width: float) -> str:
    """A bin edge with the decimals its width needs (0.025: three; 0.5: one); never "-0"."""
    decimals = next((d for d in range(8) if abs(round(width, d) - width) <= 1e-9 * max(1.0, width)), 8)
    shown = value if round(value, decimals) != 0 else 0.0
    return f"{shown:.{decimals}f}"


def dz_histogram(rows: Sequence[dict[str, Any]], svg_id: str) -> str:
    """Bars of the measured points' dz (non-vegetated, with the vegetated stacked on them), zero dashed."""
    measured = [(float(r["dz_m"]), bool(r.get("vegetated"))) for r in rows
                if r.get("state") == MEASURED and r.get("dz_m") is not None]
    if not measured:
        return '<p class="small">No measured point: no dz histogram.</p>'
    dz = [value for value, _ in measured]
    edges = histogram_edges(dz)
    nva, _ = np.histogram([v for v, veg in measured if not veg], bins=edges)
    vva, _ = np.histogram([v for v, veg in measured if veg], bins=edges)
    width, height, left, right, top, bottom = 520, 230, 40, 16, 22, 48
    peak = max(int((nva + vva).max()), 1)
    plot_w, plot_h = width - left - right, height - top - bottom

    def x(value: float) -> float:
        return left + plot_w * (value - edges[0]) / (edges[-1] - edges[0])

    def bar_height(count: int) -> float:
        return plot_h * count / peak

    base = height - bottom
    parts = [f'<svg id="{escape(svg_id)}" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             'role="img" aria-label="histogram of dz at the measured checkpoints">',
             f'<line x1="{left}" x2="{width - right}" y1="{base}" y2="{base}" stroke="#57606a"/>',
             f'<text x="{left - 6}" y="{top + 4}" font-size="10" text-anchor="end">{peak}</text>',
             f'<text x="{left - 6}" y="{base}" font-size="10" text-anchor="end">0</text>']
    factor, unit = axis_unit(float(edges[2] - edges[1]) if len(edges) > 2 else float(edges[-1] - edges[0]))
    scaled = edges * factor
    step = float(scaled[2] - scaled[1]) if len(edges) > 2 else float(scaled[-1] - scaled[0])
    for k in range(len(edges) - 1):
        x1, x2 = x(float(edges[k])), x(float(edges[k + 1]))
        low_h, high_h = bar_height(int(nva[k])), bar_height(int(nva[k] + vva[k]))
        label = escape(f"dz {edge_label(float(scaled[k]), step)} to {edge_label(float(scaled[k + 1]), step)} {unit}: "
                       f"{int(nva[k] + vva[k])} point(s)" + (f", {int(vva[k])} vegetated" if vva[k] else ""))
        if nva[k]:
            parts.append(f'<rect class="bar" x="{x1 + 1:.1f}" y="{base - low_h:.1f}" width="{max(x2 - x1 - 2, 1):.1f}" '
                         f'height="{low_h:.1f}" fill="#21918c"><title>{label}</title></rect>')
        if vva[k]:
            parts.append(f'<rect class="bar vva" x="{x1 + 1:.1f}" y="{base - high_h:.1f}" '
                         f'width="{max(x2 - x1 - 2, 1):.1f}" height="{high_h - low_h:.1f}" fill="#5ec962">'
                         f'<title>{label}</title></rect>')
    every = max(1, math.ceil((len(edges) - 1) / 8))
    for k in range(0, len(edges), every):
        parts.append(f'<text x="{x(float(edges[k])):.1f}" y="{base + 14}" font-size="10" text-anchor="middle">'
                     f'{escape(edge_label(float(scaled[k]), step))}</text>')
    if edges[0] < 0 < edges[-1]:
        parts.append(f'<line x1="{x(0.0):.1f}" x2="{x(0.0):.1f}" y1="{top}" y2="{base}" stroke="#1f2328" '
                     'stroke-dasharray="4,3"/>')
    key = ' (light: vegetated)' if vva.any() else ""
    parts.append(f'<text x="{left + plot_w / 2:.0f}" y="{height - 10}" font-size="11" text-anchor="middle">'
                 f'dz = surface minus survey ({unit}), {len(measured)} measured points{key}</text></svg>')
    return "".join(parts)
