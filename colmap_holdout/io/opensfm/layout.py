"""Where an OpenSfM dataset's or OpenDroneMap project's files are (the reader's first step).

Detection (SPEC "OpenSfM and OpenDroneMap deliveries"): an ODM project is a folder with
``opensfm/`` and ``images/``; an OpenSfM dataset is a folder with ``reconstruction.json``;
``--input_path`` may name a reconstruction JSON. A folder with ``sparse/`` stays a COLMAP
workspace. Nothing here reads a file's contents.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import FORMAT_ODM, FORMAT_OPENSFM
from colmap_holdout.io.model_files import model_format

TOPOCENTRIC_NAME = "reconstruction.topocentric.json"
RECONSTRUCTION_NAME = "reconstruction.json"
TRACKS_NAME = "tracks.csv"
REFERENCE_NAME = "reference_lla.json"
GCP_JSON_NAME = "ground_control_points.json"
IMAGE_SUFFIXES = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".dng", ".bmp", ".webp"}
EXPORT_HINT = ("make a COLMAP workspace from it with OpenSfM's export_colmap (`bin/opensfm export_colmap DATASET`, "
               "which writes DATASET/colmap_export/ with database.db) and run on that")


def is_file(entry: os.DirEntry[str]) -> bool:
    """``Path.is_file`` of a directory entry (symlinks followed; False when it cannot be told)."""
    try:
        return entry.is_file()
    except OSError:
        return False


@dataclass(frozen=True)
class DeliveryLayout:
    """Where a delivery's files are: the output root, the OpenSfM dataset folder and the JSON read."""

    format: str
    root: Path
    dataset: Path
    reconstruction: Path
    projected: bool  # ODM's projected reconstruction.json (no topocentric file)
    image_path: Path | None

    @cached_property
    def exif_listing(self) -> dict[str, bool]:
        """The names in ``exif/`` (one directory read), each with whether it is a file."""
        try:
            with os.scandir(self.dataset / "exif") as entries:
                return {entry.name: is_file(entry) for entry in entries}
        except OSError:
            return {}

    @cached_property
    def exif_paths(self) -> dict[str, Path]:
        """``exif/*.exif`` by file name, sorted."""
        folder = self.dataset / "exif"
        return {name: folder / name for name in sorted(name for name in self.exif_listing if name.endswith(".exif"))}

    @property
    def exif_files(self) -> list[Path]:
        """``exif/*.exif``, sorted."""
        return list(self.exif_paths.values())

    def exif_of(self, names: list[str]) -> dict[str, Path]:
        """``exif/NAME.exif`` of each of ``names`` that has that file, in the order given."""
        folder, listing, paths = self.dataset / "exif", self.exif_listing, self.exif_paths
        found = {}
        for name in names:
            if "/" not in name:
                if listing.get(f"{name}.exif", False):
                    found[name] = paths[f"{name}.exif"]
            elif (folder / f"{name}.exif").is_file():  # a name with folders: exif/sub/NAME.exif
                found[name] = folder / f"{name}.exif"
        return found

    def optional(self, name: str) -> Path | None:
        """``dataset/name`` when it is a file."""
        path = self.dataset / name
        return path if path.is_file() else None

    def files(self) -> list[Path]:
        """Every file the reader takes, in a fixed order (what ``--skip-done`` hashes)."""
        named = [self.optional(name) for name in (TRACKS_NAME, REFERENCE_NAME, GCP_JSON_NAME)]
        return [self.reconstruction, *(p for p in named if p is not None), *self.exif_files]

    def image_names(self) -> list[str] | None:
        """The images of the capture (the "database images" of completeness): ``images/``, else ``exif/``."""
        if self.image_path is not None and self.image_path.is_dir():
            return sorted(p.name for p in self.image_path.iterdir()
                          if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
        return [p.name[: -len(".exif")] for p in self.exif_files] or None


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
