"""The report's verdict colours and the coloured verdict label the sections share."""

from __future__ import annotations

from html import escape

VERDICT_COLOURS = {"PASS": "#1a7f37", "FAIL": "#cf222e", "UNVERIFIED": "#9a6700", "WARNING": "#9a6700",
                   "ERROR": "#cf222e"}


def badge(verdict: str) -> str:
    """A coloured verdict label."""
    colour = VERDICT_COLOURS.get(verdict, "#57606a")
    return f'<span class="badge" style="background:{colour}">{escape(verdict)}</span>'
