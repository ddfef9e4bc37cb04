"""GNSS positions from a text file: ``name lat lon alt`` (WGS84), or ``name x y z`` with ``--crs``.

Fields are separated by whitespace, or by commas when a line holds a comma. ``#`` starts
a comment. A first line with no numbers at all (``name,lat,lon,alt``) is taken as a header.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from colmap_holdout.accuracy.gnss.frames import to_wgs84
from colmap_holdout.accuracy.gnss.positions import SOURCE_FILE, GnssFix, check_geodetic
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS


@dataclass(frozen=True)
class FileRow:
    """One data line of the file."""

    line: int
    name: str
    values: tuple[float, float, float]


def split_fields(text: str) -> list[str]:
    """Comma-separated when the line holds a comma, otherwise whitespace-separated."""
    if "," in text:
        return [part.strip() for part in text.split(",")]
    return text.split()


def parse_rows(path: Path) -> list[FileRow]:
    """The data lines of the file; any malformed line is bad input, with its line number."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read --gnss {path}: {exc}") from exc
    rows: list[FileRow] = []
    seen: dict[str, int] = {}
    first_data_line = True
    for number, raw in enumerate(text.splitlines(), start=1):
        content = raw.split("#", 1)[0].strip()
        if not content:
            continue
        fields = split_fields(content)
        if first_data_line and not any(ch.isdigit() for ch in "".join(fields[1:])):
            first_data_line = False
            continue  # a header line
        first_data_line = False
        where = f"--gnss {path.name} line {number}"
        if len(fields) != 4 or not fields[0]:
            raise BadInputError(f"{where}: expected 4 fields 'name lat lon alt' (or 'name x y z'), got {len(fields)}")
        try:
            values = tuple(float(v) for v in fields[1:])
        except ValueError:
            raise BadInputError(f"{where}: not a number in {content!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise BadInputError(f"{where}: non-finite coordinate (NaN or inf) for {fields[0]!r}")
        if fields[0] in seen:
            raise BadInputError(f"{where}: image {fields[0]!r} already given on line {seen[fields[0]]}")
        seen[fields[0]] = number
        rows.append(FileRow(number, fields[0], (values[0], values[1], values[2])))
    if not rows:
        raise BadInputError(f"--gnss {path} holds no position")
    return rows


def read_file_fixes(path: Path, known_names: Collection[str], crs: CRS | None) -> dict[str, GnssFix]:
    """Every position in the file as WGS84; a name the project does not know is bad input."""
    rows = parse_rows(path)
    for row in rows:
        if row.name not in known_names:
            raise BadInputError(f"--gnss {path.name} line {row.line}: unknown image {row.name!r} "
                                "(not in the database or the model)")
    values = np.array([row.values for row in rows], dtype=np.float64)
    if crs is None:
        lat, lon, h = values[:, 0], values[:, 1], values[:, 2]
        detail = "file (WGS84 lat lon h)"
    else:
        lat, lon, h = to_wgs84(crs, values[:, 0], values[:, 1], values[:, 2])
        detail = f"file ({crs.to_string()})"
    fixes = {}
    for row, la, lo, hh in zip(rows, lat, lon, h, strict=True):
        if not all(math.isfinite(v) for v in (la, lo, hh)):
            raise BadInputError(f"--gnss {path.name} line {row.line}: {row.name!r} does not transform to WGS84")
        check_geodetic(float(la), float(lo), f"--gnss {path.name} line {row.line}")
        fixes[row.name] = GnssFix(row.name, float(la), float(lo), float(hh), SOURCE_FILE, detail=detail)
    return fixes
