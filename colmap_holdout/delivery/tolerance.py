"""A tolerance in GSD multiples (``--tolerance 3gsd``): resolved to metres once the GSD is known.

Every line that shows the tolerance then shows both ("3 GSD = 0.050 m").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar

from colmap_holdout.errors import BadInputError


class Labelled(Protocol):
    """A finding dataclass: its headline and lines show the tolerance."""

    __dataclass_fields__: ClassVar[dict[str, Any]]
    headline: str
    lines: list[str]


FindingT = TypeVar("FindingT", bound=Labelled)


@dataclass(frozen=True)
class GsdMultiple:
    """``multiple`` times the model's ``gsd_median_m``."""

    multiple: float


def resolve_tolerance(multiple: float, summary: dict[str, Any]) -> tuple[float, str]:
    """The tolerance in metres and its label, from align's GSD; bad input without a metric GSD."""
    gsd = summary.get("gsd_median_m")
    if gsd is None or summary.get("survey_data_units") != "m":
        reason = summary.get("survey_data_reason") or "no reference similarity, so no metres"
        raise BadInputError(f"--tolerance {multiple:g}gsd needs the GSD in metres: {reason}")
    metres = multiple * gsd
    return metres, f"{multiple:g} GSD = {metres:.3f} m"


def no_reference_error(multiple: float, reason: str) -> BadInputError:
    """``Ngsd`` without a reference: there are no metres to multiply."""
    return BadInputError(f"--tolerance {multiple:g}gsd needs a reference in metres (camera GNSS): {reason}")


def with_label(finding: FindingT, tolerance_m: float, label: str) -> FindingT:
    """A finding whose headline and lines show the tolerance as its label ("3 GSD = 0.050 m")."""
    plain = f"{tolerance_m:g} m"
    return dataclasses.replace(finding, headline=finding.headline.replace(plain, label),
                               lines=[line.replace(plain, label) for line in finding.lines])
