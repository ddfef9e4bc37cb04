"""Reading sweep CSV tables robustly: one capture per table, or per value of a ``capture`` column.

Cells stay text until a column is asked for; only then are they parsed, so a table can
carry any non-numeric columns (notes, status) that no statistic reads. Empty cells and
the usual missing markers (``nan``, ``null``, ``None``, ``NA``, ``-``) are missing values,
as are non-finite numbers; anything else that is not a number is bad input, reported with
its file, line and column.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError

CAPTURE_COLUMN = "capture"
MISSING = frozenset({"", "nan", "-nan", "null", "none", "na", "n/a", "-"})
DELIMITERS = ",;\t"


@dataclass(frozen=True)
class Capture:
    """The rows of one capture: its name, where it came from, and its cells by column."""

    name: str
    source: Path
    header: tuple[str, ...]
    cells: tuple[tuple[str, ...], ...]
    lines: tuple[int, ...]

    @property
    def n_rows(self) -> int:
        """The number of data rows."""
        return len(self.cells)

    def has(self, column: str) -> bool:
        """True when the table has this column."""
        return column in self.header

    def numeric(self, column: str) -> NDArray[np.float64]:
        """A column as floats, NaN where the cell is missing; non-numeric text is bad input."""
        if column not in self.header:
            raise missing_column(self, column)
        index = self.header.index(column)
        values = np.empty(len(self.cells), dtype=np.float64)
        for row, (cells, line) in enumerate(zip(self.cells, self.lines, strict=True)):
            values[row] = parse_cell(cells[index], self.source, line, column)
        return values


def missing_column(capture: Capture, column: str) -> BadInputError:
    """The one-line error for a column a table does not have."""
    return BadInputError(f"{capture.source}: no column {column!r} (columns: {', '.join(capture.header)})")


def parse_cell(text: str, source: Path, line: int, column: str) -> float:
    """One cell as a float (NaN when missing or non-finite)."""
    cell = text.strip()
    if cell.lower() in MISSING:
        return math.nan
    try:
        value = float(cell)
    except ValueError:
        raise BadInputError(f"{source}:{line}: column {column!r} is not numeric: {cell!r}") from None
    return value if math.isfinite(value) else math.nan


def sniff_delimiter(first_line: str) -> str:
    """The header's delimiter: whichever of comma, semicolon or tab it holds most (comma on a tie)."""
    counts = {d: first_line.count(d) for d in DELIMITERS}
    best = max(counts, key=lambda d: (counts[d], d == ","))
    return best if counts[best] else ","


def read_table(path: Path) -> tuple[tuple[str, ...], list[tuple[int, tuple[str, ...]]]]:
    """The header and the ``(line number, cells)`` of every non-blank data row of a CSV file."""
    if not path.is_file():
        raise BadInputError(f"table not found: {path}")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise BadInputError(f"{path}: not a UTF-8 text table") from None
    except OSError as exc:
        raise BadInputError(f"cannot read {path}: {exc.strerror or exc}") from exc
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise BadInputError(f"{path}: empty table (no header line)")
    reader = csv.reader(lines, delimiter=sniff_delimiter(lines[0]))
    header = tuple(cell.strip() for cell in next(reader))
    if any(not name for name in header):
        raise BadInputError(f"{path}: the header has an empty column name")
    duplicated = sorted({name for name in header if header.count(name) > 1})
    if duplicated:
        raise BadInputError(f"{path}: duplicate column {duplicated[0]!r}")
    rows: list[tuple[int, tuple[str, ...]]] = []
    for cells in reader:
        line = reader.line_num
        if not any(cell.strip() for cell in cells):
            continue
        if len(cells) != len(header):
            raise BadInputError(f"{path}:{line}: {len(cells)} cells for {len(header)} columns")
        rows.append((line, tuple(cells)))
    if not rows:
        raise BadInputError(f"{path}: the table has a header but no rows")
    return header, rows


def split_captures(path: Path, header: tuple[str, ...],
                   rows: list[tuple[int, tuple[str, ...]]]) -> list[Capture]:
    """One capture per table, or one per value of its ``capture`` column (blank: the file stem)."""
    groups: dict[str, list[tuple[int, tuple[str, ...]]]] = {}
    index = header.index(CAPTURE_COLUMN) if CAPTURE_COLUMN in header else None
    for line, cells in rows:
        name = cells[index].strip() if index is not None else ""
        groups.setdefault(name or path.stem, []).append((line, cells))
    return [Capture(name, path, header, tuple(c for _, c in members), tuple(n for n, _ in members))
            for name, members in groups.items()]


def load_captures(paths: Sequence[Path]) -> list[Capture]:
    """Every capture of every table, named uniquely (a clash of file stems adds the folder name)."""
    if not paths:
        raise BadInputError("give at least one TABLE.csv")
    tables = [(path, *read_table(path)) for path in paths]
    stems = [path.stem for path, _, _ in tables]
    captures: list[Capture] = []
    for path, header, rows in tables:
        for capture in split_captures(path, header, rows):
            if capture.name == path.stem and stems.count(path.stem) > 1:
                capture = Capture(f"{path.resolve().parent.name}/{path.stem}", capture.source, capture.header,
                                  capture.cells, capture.lines)
            captures.append(capture)
    names = [capture.name for capture in captures]
    clashing = sorted({name for name in names if names.count(name) > 1})
    if clashing:
        raise BadInputError(f"two tables hold a capture named {clashing[0]!r}: rename one or add a 'capture' column")
    return captures


def require_columns(captures: Sequence[Capture], columns: Sequence[str]) -> None:
    """Bad input unless every capture has every column."""
    for capture in captures:
        for column in columns:
            if not capture.has(column):
                raise missing_column(capture, column)
