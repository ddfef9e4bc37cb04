"""GCP image names against the delivery's images (SPEC "Survey control", image names), and what was not measured.

An observation's image name is matched exactly first. Otherwise a unique case-insensitive
match is used (Windows tools write ``dji_0033.jpg`` for ``DJI_0033.JPG``), and one warning
counts those observations. A name the delivery does not hold at all is named in a warning
with its nearest image name (difflib). Every GCP and checkpoint that is not measured is
named with its reason, in lines that count them.
"""

from __future__ import annotations

import difflib
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

#: difflib's similarity below which no image name is offered as the one meant.
NEAR_CUTOFF = 0.6
#: Role words of the "not measured" lines, singular and plural.
ROLE_WORDS = {"checkpoint": ("checkpoint", "checkpoints"), "control": ("control point", "control points")}


@dataclass(frozen=True)
class ImageNames:
    """Each observed image name resolved to the delivery's (exact or by case); the unknown ones with their nearest."""

    resolved: dict[str, str]
    by_case: dict[str, str]
    unknown: dict[str, str | None]

    def image_of(self, name: str) -> str | None:
        """The delivery's name for an observed one (None when it holds no such image)."""
        return self.resolved.get(name)


def match_image_names(observed: Iterable[str], held: Collection[str]) -> ImageNames:
    """Exact first; else the one held name equal but for case; else unknown, with the nearest held name."""
    folded: dict[str, list[str]] = {}
    for name in sorted(held):
        folded.setdefault(name.casefold(), []).append(name)
    resolved: dict[str, str] = {}
    by_case: dict[str, str] = {}
    unknown: dict[str, str | None] = {}
    for name in dict.fromkeys(observed):
        same_but_case = folded.get(name.casefold(), [])
        if name in held:
            resolved[name] = name
        elif len(same_but_case) == 1:
            resolved[name] = by_case[name] = same_but_case[0]
        else:
            close = difflib.get_close_matches(name.casefold(), list(folded), n=1, cutoff=NEAR_CUTOFF)
            unknown[name] = folded[close[0]][0] if close else None
    return ImageNames(resolved, by_case, unknown)


def unknown_text(names: Sequence[str], images: ImageNames) -> str:
    """``DJI_033.JPG, did you mean DJI_0033.JPG?`` for each unknown name, joined by semicolons."""
    parts = []
    for name in dict.fromkeys(names):
        nearest = images.unknown.get(name)
        parts.append(f"{name}, did you mean {nearest}?" if nearest else f"{name} (no image name is close)")
    return "; ".join(parts)


def plural(n: int, word: str, words: str | None = None) -> str:
    """``1 observation``, ``3 observations``."""
    return f"{n} {word if n == 1 else words or word + 's'}"


def name_warnings(observed: Sequence[str], images: ImageNames) -> list[str]:
    """One warning counting the observations matched by case; one naming the images the delivery does not hold."""
    warnings = []
    by_case = [name for name in observed if name in images.by_case]
    if by_case:
        example = by_case[0]
        warnings.append(f"{plural(len(by_case), 'GCP observation')} name their image in another case (e.g. "
                        f"{example} for {images.by_case[example]}): matched case-insensitively")
    unknown = [name for name in observed if name in images.unknown]
    if unknown:
        warnings.append(f"{plural(len(unknown), 'GCP observation')} name images the delivery does not hold: "
                        f"{unknown_text(unknown, images)}")
    return warnings


def unmeasured_reason(observed: Sequence[str], images: ImageNames, registered: Collection[str],
                      n_usable: int) -> str:
    """Why a surveyed point has no model position: unknown images, too few registered views, or no triangulation."""
    if n_usable >= 2:
        return f"its {n_usable} registered views do not triangulate (degenerate geometry)"
    unknown = [name for name in observed if name in images.unknown]
    if len(unknown) == len(observed):
        verb = "names an image" if len(observed) == 1 else "name images"
        return (f"its {plural(len(observed), 'observation')} {verb} the delivery does not hold: "
                f"{unknown_text(unknown, images)}")
    parts = [f"seen in {plural(n_usable, 'registered image')}, 2 are needed"]
    unregistered = [name for name in observed
                    if images.image_of(name) is not None and images.image_of(name) not in registered]
    if unregistered:
        parts.append(f"{plural(len(unregistered), 'observation')} in images the model does not register: "
                     f"{', '.join(dict.fromkeys(unregistered))}")
    if unknown:
        parts.append(f"{plural(len(unknown), 'observation')} in images the delivery does not hold: "
                     f"{unknown_text(unknown, images)}")
    return "; ".join(parts)


def measured_lines(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Per role with a point not measured: "24 of 25 checkpoints measured; not measured: cp00 (its reason)"."""
    lines = []
    for role, (word, words) in ROLE_WORDS.items():
        of_role = [row for row in rows if row["role"] == role]
        missing = [row for row in of_role if not row["triangulated"]]
        if missing:
            named = ", ".join(f"{row['gcp']} ({row.get('not_measured') or 'not triangulated'})" for row in missing)
            lines.append(f"{len(of_role) - len(missing)} of {len(of_role)} "
                         f"{word if len(of_role) == 1 else words} measured; not measured: {named}")
    return lines
