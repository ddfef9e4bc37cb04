"""Finding an OpenSfM dataset or OpenDroneMap project and reading its files (JSON, tracks.csv).

Detection (SPEC "OpenSfM and OpenDroneMap deliveries"): an ODM project is a folder with
``opensfm/`` and ``images/``; an OpenSfM dataset is a folder with ``reconstruction.json``;
``--input_path`` may name a reconstruction JSON. A folder with ``sparse/`` stays a COLMAP
workspace. ``tracks.csv`` is parsed without a Python object per line: the tab and newline
positions give every field's byte range, and the needed columns are gathered as fixed-width
byte strings that numpy converts at once.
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
from colmap_holdout.io.delivered import FORMAT_ODM, FORMAT_OPENSFM
from colmap_holdout.io.model_files import model_format

TOPOCENTRIC_NAME = "reconstruction.topocentric.json"
RECONSTRUCTION_NAME = "reconstruction.json"
TRACKS_NAME = "tracks.csv"
REFERENCE_NAME = "reference_lla.json"
GCP_JSON_NAME = "ground_control_points.json"
#: Columns of each tracks.csv version: image, track, feature, x, y, size, r, g, b[, segmentation, instance].
TRACKS_COLUMNS = {b"OPENSFM_TRACKS_VERSION_v1": 9, b"OPENSFM_TRACKS_VERSION_v2": 11}
IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".dng", ".bmp", ".webp"}
EXPORT_HINT = ("make a COLMAP workspace from it with OpenSfM's export_colmap (`bin/opensfm export_colmap DATASET`, "
               "which writes DATASET/colmap_export/ with database.db) and run on that")


@dataclass(frozen=True)
class DeliveryLayout:
    """Where a delivery's files are: the output root, the OpenSfM dataset folder and the JSON read."""

    format: str
    root: Path
    dataset: Path
    reconstruction: Path
    projected: bool  # ODM's projected reconstruction.json (no topocentric file)
    image_path: Path | None

    @property
    def exif_files(self) -> list[Path]:
        """``exif/*.exif``, sorted."""
        folder = self.dataset / "exif"
        return [folder / name for name in sorted(p.name for p in folder.glob("*.exif"))] if folder.is_dir() else []

    def optional(self, name: str) -> Path | None:
        """``dataset/name`` when it is a file."""
        path = self.dataset / name
        return path if path.is_file() else None

    def files(self) -> list[Path]:
        """Every file the reader takes, in a fixed order (what ``--skip-done`` hashes)."""
        named = [self.optional(name) for name in (TRACKS_NAME, REFERENCE_NAME, GCP_JSON_NAME)]
        return [self.reconstruction, *(p for p in named if p is not None), *self.exif_files]


def odm_layout(root: Path, reconstruction: Path | None = None) -> DeliveryLayout:
    """An ODM project: the topocentric reconstruction when it exists, else the projected one."""
    dataset = root / "opensfm"
    if reconstruction is None:
        reconstruction = dataset / TOPOCENTRIC_NAME
        if not reconstruction.is_file():
            reconstruction = dataset / RECONSTRUCTION_NAME
    if not reconstruction.is_file():
        raise BadInputError(f"ODM project {root}: no opensfm/{TOPOCENTRIC_NAME} or opensfm/{RECONSTRUCTION_NAME}")
    return DeliveryLayout(FORMAT_ODM, root, dataset, reconstruction, reconstruction.name != TOPOCENTRIC_NAME,
                          root / "images")


def dataset_layout(dataset: Path, reconstruction: Path) -> DeliveryLayout:
    """An OpenSfM dataset folder (images in ``dataset/images`` when present)."""
    images = dataset / "images"
    return DeliveryLayout(FORMAT_OPENSFM, dataset, dataset, reconstruction, False,
                          images if images.is_dir() else None)


def is_odm_project(folder: Path) -> bool:
    """A folder with ``opensfm/`` and ``images/``."""
    return (folder / "opensfm").is_dir() and (folder / "images").is_dir()


def locate_delivery(workspace: Path | None, input_path: Path | None) -> DeliveryLayout | None:
    """The OpenSfM/ODM layout the arguments name, or None for a COLMAP workspace."""
    if input_path is not None:
        if not (input_path.is_file() and input_path.suffix.lower() == ".json"):
            return None
        dataset = input_path.parent
        if dataset.name == "opensfm" and is_odm_project(dataset.parent):
            return odm_layout(dataset.parent, input_path)
        return dataset_layout(dataset, input_path)
    if workspace is None or not workspace.is_dir() or (workspace / "sparse").is_dir() or model_format(workspace):
        return None
    if is_odm_project(workspace):
        return odm_layout(workspace)
    if (workspace / RECONSTRUCTION_NAME).is_file():
        return dataset_layout(workspace, workspace / RECONSTRUCTION_NAME)
    return None


def reject_without_database(workspace: Path | None, command: str) -> None:
    """Bad input when ``workspace`` is an OpenSfM dataset or ODM project: ``command`` needs a COLMAP database."""
    layout = locate_delivery(workspace, None) if workspace is not None else None
    if layout is not None:
        kind = "an ODM project" if layout.format == FORMAT_ODM else "an OpenSfM dataset"
        raise BadInputError(f"{workspace} is {kind}, which has no COLMAP database: {command} needs one; "
                            f"{EXPORT_HINT}")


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


def lla_of(value: Any, where: str) -> tuple[float, float, float]:
    """``{"latitude", "longitude", "altitude"}`` as three finite floats, or bad input."""
    try:
        lla = (float(value["latitude"]), float(value["longitude"]), float(value.get("altitude", 0.0)))
    except (TypeError, KeyError, ValueError):
        raise BadInputError(f"{where}: expected latitude, longitude and altitude") from None
    if not all(np.isfinite(lla)) or not (-90 <= lla[0] <= 90 and -180 <= lla[1] <= 180):
        raise BadInputError(f"{where}: latitude {lla[0]} / longitude {lla[1]} is not a WGS84 position")
    return lla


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
