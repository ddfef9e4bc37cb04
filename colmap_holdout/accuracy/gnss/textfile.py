"""GNSS positions from a text file: ``name lat lon alt`` (WGS84), or ``name x y z`` with ``--crs``.

Fields are separated by whitespace, or by commas when a line holds a comma. ``#`` starts
a comment. A first line with no numbers at all (``name,lat,lon,alt``) is taken as a header.
A header may name one more column as the capture time (``name lat lon alt time``): seconds,
or an ISO 8601 date-time; the other three columns are the coordinates, in their order.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from colmap_holdout.accuracy.gnss.capture_time import parse_time_field
from colmap_holdout.accuracy.gnss.frames import to_wgs84
from colmap_holdout.accuracy.gnss.positions import SOURCE_FILE, GnssFix, check_geodetic
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

#: Header names of the optional capture-time column (any case).
TIME_COLUMNS = frozenset({"time", "t", "time_s", "timestamp", "datetime", "gps_time", "capture_time"})


@dataclass(frozen=True)
class FileRow:
    """One data line of the file."""

    line: int
    name: str
    values: tuple[float, float, float]
    time_s: float | None = None


def time_column(header: list[str], where: str) -> int | None:
    """The index of the header's capture-time column (None without one): one of five named columns."""
    named = [index for index, title in enumerate(header) if index > 0 and title.strip().lower() in TIME_COLUMNS]
    if not named:
        return None
    if len(header) != 5 or len(named) != 1:
        raise BadInputError(f"{where}: a header names 'name lat lon alt' and at most one time column "
                            f"({', '.join(sorted(TIME_COLUMNS))}), got {', '.join(header)}")
    return named[0]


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
    time_index: int | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        content = raw.split("#", 1)[0].strip()
        if not content:
            continue
        fields = split_fields(content)
        if first_data_line and not any(ch.isdigit() for ch in "".join(fields[1:])):
            first_data_line = False
            time_index = time_column(fields, f"--gnss {path.name} line {number}")
            continue  # a header line
        first_data_line = False
        where = f"--gnss {path.name} line {number}"
        expected = 4 if time_index is None else 5
        if len(fields) != expected or not fields[0]:
            layout = "'name lat lon alt' (or 'name x y z')" if time_index is None else "as the header names them"
            raise BadInputError(f"{where}: expected {expected} fields {layout}, got {len(fields)}")
        time_s = None
        if time_index is not None:
            time_s = parse_time_field(fields[time_index])
            if time_s is None:
                raise BadInputError(f"{where}: not a time (seconds or ISO 8601) in {fields[time_index]!r}")
            fields = fields[:time_index] + fields[time_index + 1:]
        try:
            values = tuple(float(v) for v in fields[1:])
        except ValueError:
            raise BadInputError(f"{where}: not a number in {content!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise BadInputError(f"{where}: non-finite coordinate (NaN or inf) for {fields[0]!r}")
        if fields[0] in seen:
            raise BadInputError(f"{where}: image {fields[0]!r} already given on line {seen[fields[0]]}")
        seen[fields[0]] = number
        rows.append(FileRow(number, fields[0], (values[0], values[1], values[2]), time_s))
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
        fixes[row.name] = GnssFix(row.name, float(la), float(lo), float(hh), SOURCE_FILE, detail=detail,
                                  time_s=row.time_s)
    return fixes
