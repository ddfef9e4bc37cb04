"""Pieces the report's SVG plan views share: the colour ramp (viridis anchors), the scale bar, the colour bar."""

from __future__ import annotations

import math
from html import escape

#: Viridis anchors, low to high residual.
RAMP = ("#440154", "#3b528b", "#21918c", "#5ec962", "#fde725")


def ramp_colour(t: float) -> str:
    """The colour at ``t`` in [0, 1] along the viridis anchors (linear in RGB)."""
    t = min(1.0, max(0.0, t)) * (len(RAMP) - 1)
    low = min(int(t), len(RAMP) - 2)
    a, b = RAMP[low], RAMP[low + 1]
    mix = [round(int(a[i:i + 2], 16) + (int(b[i:i + 2], 16) - int(a[i:i + 2], 16)) * (t - low)) for i in (1, 3, 5)]
    return "#" + "".join(f"{c:02x}" for c in mix)


def scale_bar(extent: float, scale: float, size: int, margin: int, frame: str, unit: str = "m") -> str:
    """A round-length scale bar (in ``unit``) in the lower left and the north label of a plan view, naming ``frame``."""
    length = 10 ** math.floor(math.log10(extent / 4)) if extent > 0 else 1
    return (f'<line x1="{margin}" x2="{margin + length * scale:.1f}" y1="{size - 14}" y2="{size - 14}" '
            f'stroke="#1f2328" stroke-width="2"/><text x="{margin}" y="{size - 20}" font-size="11">'
            f'{escape(f"{length:g}")} {escape(unit)}</text>'
            f'<text x="{margin}" y="16" font-size="11" class="frame">N &#x2191; ({escape(frame)})</text>')


def colour_bar(x0: int) -> str:
    """The ramp as a vertical bar of 50 steps from y = 60 (high) to y = 360 (low)."""
    return "".join(f'<rect x="{x0}" y="{60 + (49 - step) * 6}" width="18" height="6" '
                   f'fill="{ramp_colour(step / 49)}"/>' for step in range(50))
