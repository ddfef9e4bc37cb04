"""What every finding is: a verdict, its headline, its lines and evidence; the verdict words and their order."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from colmap_holdout.meta import CAVEAT

PASS = "PASS"
FAIL = "FAIL"
UNVERIFIED = "UNVERIFIED"
WARNING = "WARNING"
#: A workspace that could not be checked at all (batch rows only).
ERROR = "ERROR"
#: Worst first: the order of batch summaries and the rule for a batch's exit code.
VERDICT_ORDER = (ERROR, FAIL, UNVERIFIED, WARNING, PASS)
#: Fewer out-of-sample images than this is flagged as a small sample.
FEW_OOS = 5
COMPLETENESS = "completeness"
INTERNAL = "internal_consistency"
EXTERNAL = "external_accuracy"
POINTS = "points_3d"
PRODUCTS = "products"
FINDING_TITLES = {COMPLETENESS: "Completeness", INTERNAL: "Internal consistency", EXTERNAL: "External accuracy",
                  POINTS: "3D points", PRODUCTS: "Products"}


@dataclass
class Finding:
    """One of the four answers: a verdict, a one-line headline, its evidence and any warnings."""

    name: str
    verdict: str
    headline: str
    lines: list[str]
    evidence: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    @property
    def title(self) -> str:
        """The finding's name for people."""
        return FINDING_TITLES[self.name]

    def to_dict(self) -> dict[str, Any]:
        """The finding as one JSON row."""
        return {"finding": self.name, "title": self.title, "verdict": self.verdict, "headline": self.headline,
                "lines": self.lines, "warnings": self.warnings, "evidence": self.evidence, "caveat": CAVEAT}


def overall_verdict(findings: Sequence[Finding]) -> str:
    """FAIL if any finding fails, otherwise UNVERIFIED if any is unverified, otherwise PASS."""
    verdicts = {finding.verdict for finding in findings}
    if FAIL in verdicts:
        return FAIL
    if UNVERIFIED in verdicts:
        return UNVERIFIED
    return PASS


def lowered(title: str) -> str:
    """A finding's title inside a sentence ("External accuracy" -> "external accuracy"; "3D points" stays)."""
    return title[:1].lower() + title[1:]
