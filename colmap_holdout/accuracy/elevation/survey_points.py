"""Survey point files (SPEC "Survey point files"): coordinate-only checkpoints, told apart from a gcp_list.txt.

A value of ``--checkpoints`` is a file when it names an existing file, has a path
separator, or ends in .txt, .csv or .xyz; anything else is a list of GCP names. A file
whose first line (after ``#`` comments) is a CRS header and whose data lines are
``X Y Z px py image [name]`` is a gcp_list.txt (image-marked checkpoints); any other file
is a survey point file: delimited text (comma, semicolon, tab or whitespace) of 3 to 5
columns. A first row with a non-numeric value in a coordinate column is a header naming
the columns; without one the order is PNEZD (``--point-order`` sets another). Points
without a name column are ``pt1``, ``pt2``, ... The CRS is a first line as in a
gcp_list.txt, else ``--checkpoint-crs``. Coordinates are returned as written, in that
CRS's units: converting them is "Coordinates and units" (:mod:`colmap_holdout.accuracy.control.units`).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.control.gcps import UTM_HEADER, GcpList, header_crs, looks_like_data, parse_gcp_list
from colmap_holdout.accuracy.gnss.frames import known_crs, parse_crs
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]

OPTION = "--checkpoints"
FILE_SUFFIXES = (".txt", ".csv", ".xyz")
#: The kinds of checkpoint file, as the output names them.
GCP_LIST = "gcp_list.txt"
SURVEY_POINTS = "survey points"
#: Header words (case-insensitive) and the column letter each names.
HEADER_WORDS = {
    **dict.fromkeys(("name", "id", "point"), "P"),
    **dict.fromkeys(("easting", "east", "e", "x"), "E"),
    **dict.fromkeys(("northing", "north", "n", "y"), "N"),
    **dict.fromkeys(("elevation", "height", "z", "h"), "Z"),
    **dict.fromkeys(("code", "description", "desc", "type"), "D"),
}
DEFAULT_ORDER = "PNEZD"
#: Delimiters tried before whitespace, in order.
DELIMITERS = ("\t", ";", ",")
DELIMITER_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", None: "whitespace"}
MIN_COLUMNS = 3


@dataclass(frozen=True)
class SurveyPointFile:
    """The points of one survey point file, as written (``e``, ``n``, ``z`` in the units of ``crs``).

    ``crs_from`` is ``"file"`` (its first line) or ``"--checkpoint-crs"``; ``columns`` the
    column letters read (e.g. ``"PNEZD"``), and ``header`` whether a header row named them.
    """

    path: Path
    names: tuple[str, ...]
    e: Array
    n: Array
    z: Array
    codes: tuple[str | None, ...]
    crs: CRS
    crs_from: str
    columns: str
    header: bool
    delimiter: str
    kind: str = SURVEY_POINTS

    def __len__(self) -> int:
        return len(self.names)


def checkpoint_value_kind(text: str) -> Literal["file", "names"]:
    """Whether a ``--checkpoints`` value is a file (exists, has a path separator, or ends in .txt/.csv/.xyz)."""
    separators = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
    if any(separator in text for separator in separators) or text.lower().endswith(FILE_SUFFIXES):
        return "file"
    return "file" if Path(text).is_file() else "names"


def content_lines(path: Path, what: str = OPTION) -> list[tuple[int, str]]:
    """The (line number, text) of every line that is neither blank nor a ``#`` comment."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read {what} {path}: {exc}") from exc
    lines = [(number, line.strip()) for number, line in enumerate(text.splitlines(), start=1)]
    return [(number, line) for number, line in lines if line and not line.startswith("#")]


def is_gcp_list(lines: list[tuple[int, str]]) -> bool:
    """SPEC's rule: a first line that is a CRS header, then data lines of ``X Y Z px py image [name]``."""
    if len(lines) < 2 or looks_like_data(lines[0][1].split()):
        return False
    return all(looks_like_data(line.split("#", 1)[0].split()) for _, line in lines[1:])


def checkpoint_file_kind(path: Path) -> str:
    """``"gcp_list.txt"`` or ``"survey points"``: which of the two kinds of checkpoint file ``path`` is."""
    return GCP_LIST if is_gcp_list(content_lines(path)) else SURVEY_POINTS


def is_crs_line(text: str) -> bool:
    """Whether a line names a CRS (``EPSG:32615``, a PROJ string, ``WGS84 UTM 15N``), as a gcp_list.txt header."""
    return bool(UTM_HEADER.match(text)) or known_crs(text) is not None


def parse_point_order(order: str) -> str:
    """``--point-order``: the letters N, E and Z, each once, with P and D optional (``PENZD``, ``NEZ``, ...)."""
    letters = order.strip().upper()
    problem = None
    if set(letters) - set("PNEZD"):
        problem = f"unknown letter {sorted(set(letters) - set('PNEZD'))[0]!r}"
    elif len(set(letters)) != len(letters):
        problem = "a letter is repeated"
    elif not set("NEZ") <= set(letters):
        problem = f"it lacks {', '.join(sorted(set('NEZ') - set(letters)))}"
    if problem:
        raise BadInputError(f"--point-order {order!r}: {problem} (the letters N, E and Z, with P and D optional: "
                            "PNEZD, PENZD, NEZ, ENZ, ...)")
    return letters


def split_row(text: str, delimiter: str | None, n_columns: int, rest_of_line: bool) -> list[str]:
    """The fields of one row; in a whitespace file the last column, when ``rest_of_line``, is the rest of the line."""
    if delimiter is None:
        return text.split(maxsplit=n_columns - 1) if rest_of_line else text.split()
    return [field.strip() for field in next(csv.reader([text], delimiter=delimiter))]


def detect_delimiter(rows: list[str]) -> str | None:
    """Tab, semicolon or comma (in that order) when every row holds it; else whitespace (None).

    A delimiter that splits the first row into fewer than 3 fields yields to whitespace
    when whitespace gives 3 or more (a comma in every description of a whitespace file).
    """
    held = [delimiter for delimiter in DELIMITERS if all(delimiter in row for row in rows)]
    for delimiter in held:
        if len(split_row(rows[0], delimiter, 0, False)) >= MIN_COLUMNS:
            return delimiter
    return held[0] if held and len(rows[0].split()) < MIN_COLUMNS else None


def is_number(text: str) -> bool:
    """A float literal (``nan`` and ``inf`` count: they are caught as non-finite values later)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def headerless_columns(fields: list[str], order: str | None) -> str:
    """The column letters of a headerless file: ``--point-order``, else PNEZD (D optional), or NEZ for 3 columns."""
    if order is not None:
        return order
    return "NEZ" if len(fields) == MIN_COLUMNS else DEFAULT_ORDER


def looks_like_header(fields: list[str], columns: str) -> bool:
    """SPEC: a first row with a non-numeric value in a coordinate column (N, E or Z) is a header."""
    return any(not is_number(value) for letter, value in zip(columns, fields, strict=False) if letter in "NEZ")


def header_columns(fields: list[str], path: Path, number: int) -> str:
    """The column letters a header row names; an unknown, repeated or missing column is bad input."""
    letters = []
    for word in fields:
        letter = HEADER_WORDS.get(word.strip().strip('"').lower())
        if letter is None:
            raise BadInputError(f"{OPTION} {path.name} line {number}: the header word {word!r} names no column "
                                "(name/id/point, easting/east/e/x, northing/north/n/y, elevation/height/z/h, "
                                "code/description/desc/type)")
        if letter in letters:
            raise BadInputError(f"{OPTION} {path.name} line {number}: the header names the {letter} column twice")
        letters.append(letter)
    missing = sorted(set("NEZ") - set(letters))
    if missing:
        raise BadInputError(f"{OPTION} {path.name} line {number}: the header has no "
                            f"{' / '.join({'E': 'easting', 'N': 'northing', 'Z': 'height'}[m] for m in missing)} "
                            "column")
    return "".join(letters)


def file_crs(lines: list[tuple[int, str]], path: Path, checkpoint_crs: str | None) -> tuple[CRS, str, int]:
    """The CRS (from a first line, else ``--checkpoint-crs``), where it came from, and the lines it took.

    A spreadsheet pads the CRS line with empty cells (``EPSG:32633,,,``): those are dropped.
    """
    first = lines[0][1].rstrip(",;\t ") if lines else ""
    if first and is_crs_line(first):
        return header_crs(first, path, OPTION), "file", 1
    if checkpoint_crs is not None:
        return parse_crs(checkpoint_crs, "--checkpoint-crs"), "--checkpoint-crs", 0
    raise BadInputError(f"{OPTION} {path.name}: no CRS (a first line such as EPSG:32615 or WGS84 UTM 15N); "
                        "give it with --checkpoint-crs")


def row_values(fields: list[str], columns: str, path: Path, number: int) -> tuple[str | None, float, float, float,
                                                                                    str | None]:
    """(name, e, n, z, code) of one data row; a missing column or a non-numeric coordinate is bad input."""
    required = columns[:-1] if columns.endswith("D") else columns
    if not len(required) <= len(fields) <= len(columns):
        raise BadInputError(f"{OPTION} {path.name} line {number}: {len(fields)} columns, expected "
                            f"{len(columns)} ({columns})")
    by_letter = dict(zip(columns, fields, strict=False))
    coordinates = {}
    for letter in "ENZ":
        value = by_letter[letter]
        try:
            number_value = float(value)
        except ValueError:
            raise BadInputError(f"{OPTION} {path.name} line {number}: {value!r} is not a number "
                                f"(the {'easting northing height'.split()['ENZ'.index(letter)]} column)") from None
        if not math.isfinite(number_value):
            raise BadInputError(f"{OPTION} {path.name} line {number}: non-finite value {value!r} "
                                "(coordinates must be finite numbers)")
        coordinates[letter] = number_value
    code = by_letter.get("D") or None
    return by_letter.get("P") or None, coordinates["E"], coordinates["N"], coordinates["Z"], code


def read_survey_points(path: Path, checkpoint_crs: str | None = None,
                       point_order: str | None = None) -> SurveyPointFile:
    """Read a survey point file; every problem is bad input in one line naming the file and its line."""
    lines = content_lines(path)
    if lines and all(looks_like_data(text.split("#", 1)[0].split()) for _, text in lines):
        raise BadInputError(f"{OPTION} {path.name}: a gcp_list.txt (X Y Z px py image) with no CRS header: its first "
                            "line must name the CRS, e.g. WGS84 UTM 15N or EPSG:32615")
    crs, crs_from, skip = file_crs(lines, path, checkpoint_crs)
    rows = lines[skip:]
    if not rows:
        raise BadInputError(f"{OPTION} {path.name} holds no point")
    order = parse_point_order(point_order) if point_order is not None else None
    delimiter = detect_delimiter([text for _, text in rows])
    first_number, first_text = rows[0]
    first_fields = split_row(first_text, delimiter, 0, False)
    header = looks_like_header(first_fields, headerless_columns(first_fields, order))
    if header and order is not None:
        raise BadInputError(f"{OPTION} {path.name} line {first_number}: --point-order {point_order} together with "
                            "a header row (the header names the columns; drop --point-order)")
    columns = header_columns(first_fields, path, first_number) if header else None
    names: list[str] = []
    lines_of: dict[str, int] = {}
    e, n, z, codes = [], [], [], []
    for number, text in rows[1:] if header else rows:
        if columns is None:
            columns = headerless_columns(split_row(text, delimiter, 0, False), order)
        fields = split_row(text, delimiter, len(columns), columns.endswith("D"))
        name, east, north, height, code = row_values(fields, columns, path, number)
        name = name if name is not None else f"pt{len(names) + 1}"
        if name in lines_of:
            raise BadInputError(f"{OPTION} {path.name} line {number}: the point name {name!r} is used twice "
                                f"(first on line {lines_of[name]}; names must be unique)")
        lines_of[name] = number
        names.append(name)
        e.append(east)
        n.append(north)
        z.append(height)
        codes.append(code)
    if not names:
        raise BadInputError(f"{OPTION} {path.name} holds no point (only a header)")
    return SurveyPointFile(path, tuple(names), np.array(e, dtype=np.float64), np.array(n, dtype=np.float64),
                           np.array(z, dtype=np.float64), tuple(codes), crs, crs_from, columns or "",
                           header, DELIMITER_NAMES[delimiter])


def read_checkpoint_file(path: Path, checkpoint_crs: str | None = None,
                         point_order: str | None = None) -> GcpList | SurveyPointFile:
    """A ``--checkpoints FILE``: a gcp_list.txt (its points named ``chk1``, ... when unnamed) or a survey point file."""
    if checkpoint_file_kind(path) == GCP_LIST:
        if point_order is not None:
            raise BadInputError(f"{OPTION} {path.name} is a gcp_list.txt (image-marked checkpoints): --point-order "
                                "applies only to survey point files")
        return parse_gcp_list(path, OPTION, prefix="chk")
    return read_survey_points(path, checkpoint_crs, point_order)
