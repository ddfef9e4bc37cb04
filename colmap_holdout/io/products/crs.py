"""A product's CRS: the one given on the command line, else the file's own."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS


def product_crs(path: Path, from_file: CRS | None, given: CRS | None, option: str,
                what: str = "--reference-surface") -> tuple[CRS, str]:
    """``given`` (parsed from ``option``) when there is one, else the file's own CRS; neither is bad input.

    Returns the CRS and where it came from: ``option`` or ``"file"``.
    """
    if given is not None:
        return given, option
    if from_file is None:
        raise BadInputError(f"{what} {path}: the file names no CRS; give it with {option}")
    return from_file, "file"
