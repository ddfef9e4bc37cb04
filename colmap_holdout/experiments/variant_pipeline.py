"""One pipeline variant from the images: pycolmap's extraction, matching and mapping, timed by stage.

Nothing of COLMAP is re-implemented: extraction is ``pycolmap.extract_features`` with the
workspace's camera model, matching ``pycolmap.match_exhaustive`` or
``pycolmap.match_sequential``, mapping :func:`colmap_holdout.remap.mapping.run_mapping`
(incremental or global, every seed set). Variants with equal extraction options share one
feature database (:func:`extract_shared`); each variant copies it before matching
(:func:`build_variant`), so the shared one is never written after it is complete.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pycolmap

from colmap_holdout.db.cameras import read_cameras
from colmap_holdout.db.copy import copy_database, staged_folder
from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.variants import Variant
from colmap_holdout.io.output import write_json_atomic
from colmap_holdout.remap.mapping import MappingSettings, run_mapping

DATABASE_NAME = "database.db"
EXTRACTION_RECORD = "extraction.json"
#: Without a database in the workspace: COLMAP's default camera model, one camera for all images.
DEFAULT_CAMERA_MODEL = "SIMPLE_RADIAL"
#: Without a database: COLMAP's own default largest image side.
DEFAULT_MAX_IMAGE_SIZE = 3200
#: ``on_stage(stage)`` is called as each stage starts (extract, copy, match, map, evaluate).
StageCallback = Callable[[str], None]


@dataclass(frozen=True)
class CameraSetup:
    """How images become cameras: COLMAP's model name, one shared camera or not, the largest side."""

    camera_model: str = DEFAULT_CAMERA_MODEL
    single_camera: bool = True
    max_image_size: int = DEFAULT_MAX_IMAGE_SIZE
    source: str = "default"

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON ``parameters`` block."""
        return {"camera_model": self.camera_model, "single_camera": self.single_camera,
                "max_image_size": self.max_image_size, "camera_source": self.source}


def camera_setup(database: Path | None, max_image_size: int | None = None) -> CameraSetup:
    """The workspace's own cameras: the model of its first camera, single when it has one camera.

    The largest image side is the largest camera's (the resolution the workspace was built
    at) unless ``max_image_size`` is given. Without a database: SIMPLE_RADIAL, one camera,
    3200 px (COLMAP's defaults).
    """
    if database is None or not database.is_file():
        return CameraSetup(max_image_size=max_image_size or DEFAULT_MAX_IMAGE_SIZE)
    cameras = read_cameras(database)
    if not cameras:
        return CameraSetup(max_image_size=max_image_size or DEFAULT_MAX_IMAGE_SIZE)
    models = {c.model_id for c in cameras}
    if len(models) > 1:
        raise BadInputError(f"{database}: its cameras use {len(models)} camera models; variants need one")
    size = max_image_size or max(max(c.width, c.height) for c in cameras)
    model = pycolmap.CameraModelId(cameras[0].model_id).name
    return CameraSetup(model, len(cameras) == 1, size, "database")


def extraction_key(variant: Variant, camera: CameraSetup) -> str:
    """A stable folder name for a feature database: a hash of every option it depends on."""
    data = {**variant.extraction, **camera.to_dict()}
    data.pop("camera_source")
    text = json.dumps(data, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def extraction_options(variant: Variant, camera: CameraSetup, num_threads: int) -> pycolmap.FeatureExtractionOptions:
    """SIFT extraction options of a variant on CPU."""
    options = pycolmap.FeatureExtractionOptions()
    options.max_image_size = camera.max_image_size
    options.num_threads = num_threads
    options.use_gpu = False
    options.sift.max_num_features = variant.max_num_features
    options.sift.first_octave = variant.first_octave
    options.sift.num_octaves = variant.num_octaves
    options.sift.peak_threshold = variant.peak_threshold
    return options


def extract(database: Path, image_path: Path, variant: Variant, camera: CameraSetup, num_threads: int = -1) -> None:
    """``pycolmap.extract_features`` into a new database (pose priors from EXIF GPS included)."""
    reader = pycolmap.ImageReaderOptions()
    reader.camera_model = camera.camera_model
    mode = pycolmap.CameraMode.SINGLE if camera.single_camera else pycolmap.CameraMode.AUTO
    pycolmap.extract_features(database, image_path, camera_mode=mode, reader_options=reader,
                              extraction_options=extraction_options(variant, camera, num_threads),
                              device=pycolmap.Device.cpu)


@dataclass(frozen=True)
class Features:
    """A shared feature database and how long its extraction took."""

    folder: Path
    key: str
    extract_s: float
    reused: bool

    @property
    def database(self) -> Path:
        """The database file (complete; only ever copied)."""
        return self.folder / DATABASE_NAME


def extract_shared(folder: Path, image_path: Path, variant: Variant, camera: CameraSetup,
                   num_threads: int = -1) -> Features:
    """The feature database of ``variant``'s extraction options in ``folder`` (built once, then reused).

    It is built in a staging folder and renamed into place with its record, so a folder
    that exists is complete.
    """
    key = folder.name
    record = folder / EXTRACTION_RECORD
    if record.is_file() and (folder / DATABASE_NAME).is_file():
        data = json.loads(record.read_text(encoding="utf-8"))
        return Features(folder, key, float(data["extract_s"]), True)
    with staged_folder(folder, force=True) as staging:
        started = time.monotonic()
        extract(staging / DATABASE_NAME, image_path, variant, camera, num_threads)
        seconds = round(time.monotonic() - started, 3)
        write_json_atomic(staging / EXTRACTION_RECORD, {"key": key, "extraction": variant.extraction,
                                                        "camera": camera.to_dict(), "extract_s": seconds})
    return Features(folder, key, seconds, False)


def matching_options(variant: Variant, num_threads: int) -> pycolmap.FeatureMatchingOptions:
    """SIFT matching options of a variant on CPU."""
    options = pycolmap.FeatureMatchingOptions()
    options.num_threads = num_threads
    options.use_gpu = False
    options.sift.max_ratio = variant.max_ratio
    options.sift.cross_check = variant.cross_check
    return options


def verification_options(variant: Variant, seed: int) -> pycolmap.TwoViewGeometryOptions:
    """Two-view verification of a variant, its RANSAC seeded."""
    options = pycolmap.TwoViewGeometryOptions()
    options.min_num_inliers = variant.min_num_inliers
    options.ransac.random_seed = seed
    return options


def sequential_pairing(variant: Variant) -> pycolmap.SequentialPairingOptions:
    """COLMAP's sequential pairing with the variant's overlap (its other defaults kept, loop detection off)."""
    options = pycolmap.SequentialPairingOptions()
    options.overlap = variant.overlap
    return options


def match(database: Path, variant: Variant, seed: int, num_threads: int = -1) -> None:
    """Match and verify a variant's database with pycolmap's exhaustive or sequential matcher."""
    matching = matching_options(variant, num_threads)
    verification = verification_options(variant, seed)
    if variant.pairing == "sequential":
        pycolmap.match_sequential(database, matching_options=matching, pairing_options=sequential_pairing(variant),
                                  verification_options=verification, device=pycolmap.Device.cpu)
    else:
        pycolmap.match_exhaustive(database, matching_options=matching, verification_options=verification,
                                  device=pycolmap.Device.cpu)


@dataclass
class StageTimes:
    """Seconds per stage of one variant; a reused extraction costs nothing here."""

    extract_s: float = 0.0
    features_reused: bool = True
    copy_s: float | None = None
    match_s: float | None = None
    map_s: float | None = None
    evaluate_s: float | None = None

    def to_row(self) -> dict[str, Any]:
        """The row's stage columns."""
        return {"extract_s": self.extract_s, "features_reused": self.features_reused, "copy_s": self.copy_s,
                "match_s": self.match_s, "map_s": self.map_s, "evaluate_s": self.evaluate_s}


def timed(times: StageTimes, stage: str, on_stage: StageCallback | None, work: Callable[[], Any]) -> Any:
    """Run one stage, announce it, and record its seconds in ``times``."""
    if on_stage is not None:
        on_stage(stage)
    started = time.monotonic()
    try:
        return work()
    finally:
        setattr(times, f"{stage}_s", round(time.monotonic() - started, 3))


def build_variant(features: Path, image_path: Path, output: Path, variant: Variant, seed: int,
                  matching_threads: int, mapper_threads: int, times: StageTimes,
                  on_stage: StageCallback | None = None) -> dict[int, pycolmap.Reconstruction]:
    """Copy the shared features, match, map: ``output`` (database.db, images link, sparse/N) appears complete."""
    with staged_folder(output, force=True) as staging:
        database = staging / DATABASE_NAME
        timed(times, "copy", on_stage, lambda: copy_database(features, database))
        (staging / "images").symlink_to(image_path.resolve(), target_is_directory=True)
        timed(times, "match", on_stage, lambda: match(database, variant, seed, matching_threads))
        settings = MappingSettings(variant.mapper, seed, mapper_threads)
        models: dict[int, pycolmap.Reconstruction] = timed(
            times, "map", on_stage, lambda: run_mapping(database, staging / "sparse", settings, (), image_path))
    return models
