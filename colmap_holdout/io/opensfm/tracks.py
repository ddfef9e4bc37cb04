"""Parsing ``tracks.csv`` (OpenSfM v1 or v2, tab-separated) into the rows that matter here.

Two parsers give the same rows. pyarrow's CSV reader (the ``fast`` extra) takes a plainly
well-formed file: one C++ pass, the image and track columns dictionary-encoded as they are
read. Anything it would read differently from numpy, or not at all (a carriage return or NUL
byte, a line of the wrong width, an empty or non-UTF-8 field, track ids that numpy reads as
integers and pyarrow does not), goes to the numpy parser, which is also the one used without
pyarrow: no Python object per line, the needed columns converted by ``np.loadtxt`` in one C
pass, and a bad line reported as bad input with its number.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from itertools import repeat
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError

#: Columns of each tracks.csv version: image, track, feature, x, y, size, r, g, b[, segmentation, instance].
TRACKS_COLUMNS = {b"OPENSFM_TRACKS_VERSION_v1": 9, b"OPENSFM_TRACKS_VERSION_v2": 11}
#: A field numpy may read as an integer (then every track id must be one).
NUMPY_INTEGER = re.compile(r"\s*[+-]?[0-9]+\s*")
#: Track ids that numpy and pyarrow both read as the same int64 (the track ids OpenSfM writes).
DECIMAL = r"^-?[0-9]{1,18}$"
#: ``str(int)`` of an int64 (no sign on 0, no leading zero, at most 19 digits).
CANONICAL = r"^(0|-?[1-9][0-9]{0,18})$"


@dataclass(frozen=True)
class TrackRows:
    """The rows of tracks.csv that matter here: image name and track id codes, normalised x, y."""

    image_names: list[str]
    image_codes: NDArray[np.intp]
    track_ids: Any  # list[str] from numpy; from pyarrow, an array of those strings or of the integers read
    track_codes: NDArray[np.intp]
    xy: NDArray[np.float64]


def empty_rows() -> TrackRows:
    """The rows of a tracks.csv without any."""
    return TrackRows([], np.zeros(0, np.intp), [], np.zeros(0, np.intp), np.zeros((0, 2)))


def short_line(lines: list[bytes], columns: int, path: Path, version: bytes) -> BadInputError:
    """The error for the first line whose column count is wrong (the slow path, after a failed parse)."""
    for number, line in enumerate(lines, start=2):
        found = line.count(b"\t") + 1
        if found != columns:
            kind = "too few" if found < columns else "too many"
            return BadInputError(f"{path} line {number}: {kind} columns ({found}, expected {columns} for "
                                 f"{version.decode()})")
    return BadInputError(f"{path}: a field is not a number where one is expected")


def codes(column: NDArray[Any]) -> tuple[list[str], NDArray[np.intp]]:
    """Distinct values of a column (as text) and each row's index into them.

    Integers (OpenSfM's track ids) take one integer sort; byte strings (image names, which
    come in runs) are compared with their neighbours and only the runs' first rows decoded.
    """
    if column.dtype.kind == "i":
        unique, inverse = np.unique(column, return_inverse=True)
        return [str(int(v)) for v in unique], inverse.reshape(-1)
    starts = np.flatnonzero(np.concatenate([[True], column[1:] != column[:-1]]))
    index: dict[bytes, int] = {}
    run_code = np.array([index.setdefault(bytes(column[k]), len(index)) for k in starts], dtype=np.intp)
    return ([text.decode("utf-8", errors="replace") for text in index],
            np.repeat(run_code, np.diff(np.append(starts, len(column)))))


def parse_table(body: bytes, width: int, name_width: int) -> NDArray[Any]:
    """Image, track, x, y of every line in one C pass: integer track ids when they all are, else text."""
    for track in ("i8", f"S{width}"):
        fields = [("image", f"S{name_width}"), ("track", track), ("x", "f8"), ("y", "f8")]
        try:
            return np.loadtxt(io.BytesIO(body), delimiter="\t", usecols=(0, 1, 3, 4), dtype=fields, ndmin=1,
                              encoding=None, comments=None)
        except ValueError:
            continue
    raise ValueError("tracks.csv does not parse")


def numpy_rows(body: bytes, columns: int, path: Path, version: bytes, name_width: int | None) -> TrackRows:
    """The rows by numpy (``body``: the lines after the header, without carriage returns)."""
    body = body.rstrip(b"\n")
    if not body:
        return empty_rows()
    newlines = np.flatnonzero(np.frombuffer(body, dtype=np.uint8) == 10)
    width = int(np.diff(newlines, prepend=-1, append=len(body)).max())
    try:
        table = parse_table(body, width, min(width, name_width) if name_width else width)
    except ValueError:
        raise short_line(body.split(b"\n"), columns, path, version) from None
    if len(table) and body.count(b"\t") != len(table) * (columns - 1):
        raise short_line(body.split(b"\n"), columns, path, version)
    image_names, image_codes = codes(table["image"])
    track_ids, track_codes = codes(table["track"])
    return TrackRows(image_names, image_codes, track_ids, track_codes, np.column_stack([table["x"], table["y"]]))


def arrow_table(data: bytes, columns: int, track_type: Any) -> Any:
    """Image, track, x, y of every line after the header by pyarrow (raises on anything unusual)."""
    import pyarrow as pa
    import pyarrow.csv as csv

    names = [f"c{k}" for k in range(columns)]
    return csv.read_csv(
        pa.BufferReader(pa.py_buffer(data)),
        read_options=csv.ReadOptions(column_names=names, skip_rows=1, block_size=1 << 24),
        parse_options=csv.ParseOptions(delimiter="\t", quote_char=False, double_quote=False, escape_char=False,
                                       newlines_in_values=False, ignore_empty_lines=True),
        convert_options=csv.ConvertOptions(include_columns=["c0", "c1", "c3", "c4"], check_utf8=True,
                                           column_types={"c0": pa.string(), "c1": track_type, "c3": pa.float64(),
                                                         "c4": pa.float64()},
                                           null_values=[], strings_can_be_null=False))


def arrow_codes(column: Any) -> tuple[Any, NDArray[np.intp]]:
    """Distinct values of a pyarrow column (a pyarrow array) and each row's index into them (one hash pass)."""
    encoded = column.dictionary_encode().combine_chunks()
    return encoded.dictionary, np.asarray(encoded.indices, dtype=np.intp)


def arrow_rows(data: bytes, columns: int) -> TrackRows | None:
    """The rows by pyarrow (``data``: the whole file, without carriage returns),
    or None when it is not installed or the file is not one it reads as numpy does."""
    try:
        import pyarrow as pa
        import pyarrow.compute as compute
    except ImportError:
        return None
    if b"\x00" in data:
        return None
    table = None
    if b"x" not in data and b"X" not in data:  # no 0x: an integer pyarrow reads is one numpy reads alike
        try:
            table = arrow_table(data, columns, pa.int64())
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            pass  # text track ids, or integers with a sign
    integer = table is not None
    if table is None:
        try:
            table = arrow_table(data, columns, pa.string())
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            return None
    if table.num_rows == 0 or any(table.column(name).null_count for name in table.column_names):
        return None
    image_names, image_codes = arrow_codes(table.column("c0"))
    track_ids, track_codes = arrow_codes(table.column("c1"))
    if not integer and compute.all(compute.match_substring_regex(track_ids, DECIMAL)).as_py():
        track_ids, integer = track_ids.cast(pa.int64()), True
    if not integer and all(NUMPY_INTEGER.fullmatch(v) for v in track_ids.to_pylist()):
        return None  # integers with a sign or too many digits: numpy's own reading decides
    xy = np.column_stack([table.column("c3").to_numpy(), table.column("c4").to_numpy()])
    return TrackRows(image_names.to_pylist(), image_codes, track_ids, track_codes, xy)


def positions_in(values: Any, keys: list[str]) -> NDArray[np.int64]:
    """The index in ``keys`` (distinct) of each track id of ``values`` (as text, ``str(int)`` of an
    integer one), -1 where absent: a dict for numpy's ids, one pyarrow hash lookup for pyarrow's."""
    if isinstance(values, list):
        index = {key: k for k, key in enumerate(keys)}
        return np.fromiter(map(index.get, values, repeat(-1)), dtype=np.int64, count=len(values))
    import pyarrow as pa
    import pyarrow.compute as compute

    key_array = pa.array(keys, type=pa.string())
    if pa.types.is_integer(values.type):
        # Only a key that is the decimal text of an int64 can be str(int) of a track id: match those as integers.
        decimal = np.asarray(compute.match_substring_regex(key_array, CANONICAL), dtype=np.bool_)
        if not decimal.any():
            return np.full(len(values), -1, dtype=np.int64)
        try:
            integers = key_array.filter(pa.array(decimal)).cast(pa.int64())
        except (pa.ArrowInvalid, OverflowError):  # a 19-digit key beyond int64: match as text
            values = values.cast(pa.string())
        else:
            found = np.asarray(compute.index_in(values, value_set=integers).fill_null(-1), dtype=np.int64)
            return np.where(found >= 0, np.flatnonzero(decimal)[np.maximum(found, 0)], -1)
    found = compute.index_in(values, value_set=key_array)
    return np.asarray(found.fill_null(-1), dtype=np.int64)


def tracks_version(data: bytes, path: Path) -> tuple[bytes, int]:
    """The version line of tracks.csv and its column count; an unknown one is bad input."""
    end = data.find(b"\n")
    header = (data[:end] if end >= 0 else data).replace(b"\r", b"")
    version = header.strip()
    columns = TRACKS_COLUMNS.get(version)
    if columns is None:
        raise BadInputError(f"{path}: unknown tracks format {header[:40].decode(errors='replace')!r} "
                            "(expected OPENSFM_TRACKS_VERSION_v1 or _v2)")
    return version, columns


def read_tracks_fast(path: Path) -> TrackRows | None:
    """The rows by pyarrow, or None when :func:`read_tracks` must read the file (no pyarrow, a file
    pyarrow declines, one that cannot be read or a bad version line: it says why). Never raises
    bad input, so that it can run beside the reading of the other files."""
    try:
        import pyarrow  # noqa: F401 - without it, the file is read once, by numpy
    except ImportError:
        return None
    try:
        data = path.read_bytes()
        _, columns = tracks_version(data, path)
    except (OSError, BadInputError):
        return None
    return arrow_rows(data, columns) if b"\r" not in data else None


def read_tracks(path: Path, name_width: int | None = None) -> TrackRows:
    """Parse tracks.csv by pyarrow when it can, else by numpy; a bad line is bad input with its number.

    ``name_width`` (bytes) may cut the image names short in the numpy parser: one more byte
    than the longest name looked for keeps every longer name distinct from all of those.
    """
    try:
        data = path.read_bytes()  # not a memory map: a file truncated while mapped would kill the process (SIGBUS)
    except OSError as exc:
        raise BadInputError(f"cannot read {path}: {exc}") from exc
    version, columns = tracks_version(data, path)
    plain = b"\r" not in data
    fast = arrow_rows(data, columns) if plain else None
    if fast is not None:
        return fast
    text = data if plain else data.replace(b"\r", b"")
    return numpy_rows(text.partition(b"\n")[2], columns, path, version, name_width)
