"""The survey data on check's findings: lines and warnings, never a verdict.

GSD, overlap and tie points are lines on completeness, with the weakly tied images, a
low-overlap share and low-overlap GCPs as its warnings; the orientation against the gimbal
record is a line on external accuracy, with its outliers as warnings.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from colmap_holdout.accuracy.survey_data.lines import (
    coverage_warnings,
    gsd_line,
    orientation_line,
    orientation_warnings,
    overlap_line,
    tie_points_line,
)


class Card(Protocol):
    """What a finding offers: its name, lines and warnings."""

    name: str
    lines: list[str]
    warnings: list[str]


def add_survey_data(findings: Sequence[Card], summary: dict[str, Any], completeness: str, external: str) -> None:
    """Append the survey lines and warnings to the completeness and external findings (verdicts unchanged)."""
    for finding in findings:
        if finding.name == completeness:
            finding.lines += [line for line in (gsd_line(summary), overlap_line(summary), tie_points_line(summary))
                              if line]
            finding.warnings += coverage_warnings(summary)
        elif finding.name == external:
            line = orientation_line(summary)
            finding.lines += [line] if line else []
            finding.warnings += orientation_warnings(summary)
