"""Choosing GNSS positions per image: pose_priors, then EXIF/XMP, then a file (or one forced source)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from colmap_holdout.accuracy.gnss.capture_time import SOURCE_EXIF_TIME, SOURCE_FILE_TIME, CaptureTimes
from colmap_holdout.accuracy.gnss.delivered import delivered_fixes
from colmap_holdout.accuracy.gnss.exif import read_capture_times, read_exif_fixes, with_image_rtk
from colmap_holdout.accuracy.gnss.frames import parse_crs
from colmap_holdout.accuracy.gnss.positions import (
    SOURCE_EXIF,
    SOURCE_FILE,
    SOURCE_OPENSFM,
    SOURCE_POSE_PRIORS,
    SOURCES,
    GnssFix,
)
from colmap_holdout.accuracy.gnss.priors import read_prior_fixes
from colmap_holdout.accuracy.gnss.textfile import read_file_fixes
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.workspace import Workspace

if TYPE_CHECKING:
    from pyproj import CRS


@dataclass(frozen=True)
class GnssRequest:
    """Where positions may come from."""

    source: str | None = None  # None: every available source, in preference order
    database_path: Path | None = None
    image_path: Path | None = None
    gnss_file: Path | None = None
    crs: CRS | None = None
    delivered: Mapping[str, GnssFix] = field(default_factory=dict)  # an OpenSfM/ODM delivery's own positions


@dataclass
class GnssCollection:
    """The chosen position of each image that has one, and an account of what was tried."""

    fixes: dict[str, GnssFix] = field(default_factory=dict)
    tried: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def source_counts(self) -> dict[str, int]:
        """How many positions came from each source."""
        return dict(sorted(Counter(fix.source for fix in self.fixes.values()).items()))

    def source_label(self) -> str | None:
        """The single source of every position, ``mixed`` when several, None when none."""
        counts = self.source_counts()
        if not counts:
            return None
        return next(iter(counts)) if len(counts) == 1 else "mixed"


def workspace_request(workspace: Workspace, source: str | None, gnss_file: Path | None,
                      crs: str | None) -> GnssRequest:
    """The sources a loaded workspace offers: its database, images, a file, and a delivery's own positions."""
    return GnssRequest(source, workspace.database_path, workspace.image_path, gnss_file,
                       parse_crs(crs) if crs else None, delivered_fixes(workspace.delivery))


def check_request(request: GnssRequest) -> None:
    """A forced source must be available, and ``--crs`` needs a file."""
    if request.source is not None and request.source not in SOURCES:
        raise BadInputError(f"--gnss-source must be one of {', '.join(SOURCES)}, got {request.source!r}")
    if request.crs is not None and request.gnss_file is None:
        raise BadInputError("--crs applies to a --gnss FILE; none was given")
    if request.gnss_file is not None and request.source not in (None, SOURCE_FILE):
        raise BadInputError(f"--gnss FILE cannot be combined with --gnss-source {request.source}")
    if request.source == SOURCE_FILE and request.gnss_file is None:
        raise BadInputError("--gnss-source file needs --gnss FILE")
    if request.source == SOURCE_POSE_PRIORS and request.database_path is None:
        raise BadInputError("--gnss-source pose_priors needs a database (WORKSPACE/database.db or --database_path)")
    if request.source == SOURCE_OPENSFM and not request.delivered:
        raise BadInputError("--gnss-source opensfm needs an OpenSfM dataset or ODM project with exif/*.exif or "
                            "gps_position")
    if request.source == SOURCE_EXIF and (request.image_path is None or not request.image_path.is_dir()):
        raise BadInputError("--gnss-source exif needs the images folder (WORKSPACE/images or --image_path)")


def available_sources(request: GnssRequest) -> list[str]:
    """The sources to try, in order."""
    if request.source is not None:
        return [request.source]
    chain = [SOURCE_OPENSFM] if request.delivered else []
    if request.database_path is not None:
        chain.append(SOURCE_POSE_PRIORS)
    if request.image_path is not None and request.image_path.is_dir():
        chain.append(SOURCE_EXIF)
    if request.gnss_file is not None:
        chain.append(SOURCE_FILE)
    return chain


def collect_gnss(request: GnssRequest, names: Sequence[str], known_names: Collection[str]) -> GnssCollection:
    """For each registered image, the position from the first source that has one."""
    check_request(request)
    collection = GnssCollection()
    for source in available_sources(request):
        missing = [name for name in names if name not in collection.fixes]
        if not missing:
            break
        collection.tried.append(source)
        if source == SOURCE_OPENSFM:
            found = dict(request.delivered)
        elif source == SOURCE_POSE_PRIORS:
            assert request.database_path is not None
            priors = read_prior_fixes(request.database_path, missing)
            found = priors.fixes
            if request.image_path is not None and request.image_path.is_dir():
                found = {name: with_image_rtk(fix, request.image_path) for name, fix in found.items()}
            if priors.n_non_finite:
                collection.notes.append(f"{priors.n_non_finite} pose priors hold NaN positions (unknown): not used")
            if priors.n_other_system:
                collection.notes.append(f"{priors.n_other_system} pose priors are not WGS84 (CARTESIAN or "
                                        "UNDEFINED): not used")
        elif source == SOURCE_EXIF:
            assert request.image_path is not None
            exif = read_exif_fixes(request.image_path, missing)
            found = exif.fixes
            if exif.missing_files:
                collection.notes.append(f"{len(exif.missing_files)} registered images are not in "
                                        f"{request.image_path}: no EXIF read")
            if exif.unreadable:
                collection.notes.append(f"{len(exif.unreadable)} images have unreadable EXIF "
                                        f"({', '.join(exif.unreadable[:3])}): no position")
            if exif.without_gps:
                collection.notes.append(f"{len(exif.without_gps)} images carry no EXIF GPS position")
        else:
            assert request.gnss_file is not None
            found = read_file_fixes(request.gnss_file, known_names, request.crs)
        collection.fixes.update({name: found[name] for name in missing if name in found})
    return collection


def capture_times(collection: GnssCollection, image_path: Path | None) -> CaptureTimes:
    """The capture time of every image with a position: the file's time column, else EXIF.

    The file's times are used when every position came with one (one clock for all);
    otherwise the EXIF ``DateTimeOriginal`` of the images (already read when the positions
    came from EXIF, read here for pose priors and files).
    """
    fixes = collection.fixes.values()
    if fixes and all(fix.source == SOURCE_FILE and fix.time_s is not None for fix in fixes):
        return CaptureTimes({fix.name: fix.time_s for fix in fixes if fix.time_s is not None}, SOURCE_FILE_TIME)
    known = {fix.name: fix.time_s for fix in fixes if fix.source == SOURCE_EXIF and fix.time_s is not None}
    unread = [fix.name for fix in fixes if fix.source != SOURCE_EXIF]
    if unread and image_path is not None and image_path.is_dir():
        known.update(read_capture_times(image_path, unread))
    return CaptureTimes(known, SOURCE_EXIF_TIME) if known else CaptureTimes.none()
