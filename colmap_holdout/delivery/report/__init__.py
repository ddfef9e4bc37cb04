"""The HTML report of a check and its drawings (SVG maps, histograms, tables), self-contained in one file."""

from colmap_holdout.delivery.report.html import render_report

__all__ = ["render_report"]
