"""Reading a delivery's files, each once, in one pass (the reader's second step, after the layout).

:func:`read_files` takes the reconstruction JSON, picks the scored component (the largest
by shots), and reads tracks.csv, reference_lla.json, the component's ``exif/`` files and
ground_control_points.json as they are; :mod:`colmap_holdout.io.opensfm.model` then
converts them without touching a file. ``tracks.csv`` is parsed without a Python object
per line: the tab and newline positions give every field's byte range, and the needed
columns are gathered as fixed-width byte strings that numpy converts at once.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.models import ModelSummary, choose_scored
from colmap_holdout.io.opensfm.layout import GCP_JSON_NAME, REFERENCE_NAME, TRACKS_NAME, DeliveryLayout

#: Columns of each tracks.csv version: image, track, feature, x, y, size, r, g, b[, segmentation, instance].
TRACKS_COLUMNS = {b"OPENSFM_TRACKS_VERSION_v1": 9, b"OPENSFM_TRACKS_VERSION_v2": 11}


def read_json(path: Path) -> Any:
    """A JSON file; unreadable or malformed is bad input naming the file and the place."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read {path}: {exc}") from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise BadInputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}); "
                            "truncated?") from None


def read_components(path: Path) -> list[dict[str, Any]]:
    """The reconstruction JSON's components (a list of objects with ``cameras`` and ``shots``)."""
    data = read_json(path)
    if not isinstance(data, list) or not all(isinstance(c, dict) and isinstance(c.get("shots"), dict)
                                             and isinstance(c.get("cameras"), dict) for c in data):
        raise BadInputError(f"{path}: not an OpenSfM reconstruction (a list of components with cameras and shots)")
    if not data:
        raise BadInputError(f"{path}: the reconstruction holds no component")
    return data


@dataclass(frozen=True)
class TrackRows:
    """The rows of tracks.csv that matter here: image name and track id codes, normalised x, y."""

    image_names: list[str]
    image_codes: NDArray[np.intp]
    track_ids: list[str]
    track_codes: NDArray[np.intp]
    xy: NDArray[np.float64]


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


def read_tracks(path: Path, name_width: int | None = None) -> TrackRows:
    """Parse tracks.csv (OpenSfM v1 or v2, tab-separated) in one numpy pass; a bad line is bad input with its number.

    ``name_width`` (bytes) may cut the image names short: one more byte than the longest name
    looked for keeps every longer name distinct from all of those.
    """
    try:
        data = path.read_bytes().replace(b"\r", b"")
    except OSError as exc:
        raise BadInputError(f"cannot read {path}: {exc}") from exc
    header, _, body = data.partition(b"\n")
    version = header.strip()
    columns = TRACKS_COLUMNS.get(version)
    if columns is None:
        raise BadInputError(f"{path}: unknown tracks format {header[:40].decode(errors='replace')!r} "
                            "(expected OPENSFM_TRACKS_VERSION_v1 or _v2)")
    body = body.rstrip(b"\n")
    if not body:
        return TrackRows([], np.zeros(0, np.intp), [], np.zeros(0, np.intp), np.zeros((0, 2)))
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


@dataclass(frozen=True)
class DeliveryFiles:
    """Every file of a delivery as read: the components, the scored one, its tracks, reference, exif and GCPs."""

    layout: DeliveryLayout
    components: list[dict[str, Any]]
    models: list[ModelSummary]
    scored: ModelSummary
    tracks: TrackRows | None
    reference: Any | None  # reference_lla.json
    exif: dict[str, Any]  # exif/NAME.exif of the scored component's shots, by shot name
    gcps: Any | None  # ground_control_points.json

    @property
    def component(self) -> dict[str, Any]:
        """The scored component."""
        return self.components[self.scored.index]


def read_files(layout: DeliveryLayout) -> DeliveryFiles:
    """Read the delivery's files once each; the tracks only of the scored component's shots' name width."""
    components = read_components(layout.reconstruction)
    models = [ModelSummary(index, layout.reconstruction, len(c["shots"]), len(c.get("points") or {}))
              for index, c in enumerate(components)]
    scored = choose_scored(models)
    if scored.n_registered == 0:
        raise BadInputError(f"the reconstruction has no shots: {layout.reconstruction}")
    shots = components[scored.index]["shots"]
    tracks_path = layout.optional(TRACKS_NAME)
    tracks = read_tracks(tracks_path, max(len(name.encode()) for name in shots) + 1) if tracks_path else None
    reference, gcps = (read_json(path) if (path := layout.optional(name)) is not None else None
                       for name in (REFERENCE_NAME, GCP_JSON_NAME))
    exif = {name: read_json(path) for name in sorted(shots)
            if (path := layout.dataset / "exif" / f"{name}.exif").is_file()}
    return DeliveryFiles(layout, components, models, scored, tracks, reference, exif, gcps)
