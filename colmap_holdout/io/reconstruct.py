"""Build a COLMAP workspace from a folder of images with pycolmap (extract, match, map)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pycolmap


@dataclass(frozen=True)
class ReconstructionSettings:
    """Feature, matching and mapping settings for :func:`reconstruct_workspace`."""

    max_image_size: int = 1600
    max_num_features: int = 4096
    single_camera: bool = True
    seed: int = 0
    num_threads: int = -1


def extract_and_match(
    database_path: Path, image_path: Path, settings: ReconstructionSettings
) -> None:
    """Extract SIFT features (with EXIF GPS pose priors) and match them exhaustively."""
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.max_image_size = settings.max_image_size
    extraction.sift.max_num_features = settings.max_num_features
    extraction.num_threads = settings.num_threads
    camera_mode = pycolmap.CameraMode.SINGLE if settings.single_camera else pycolmap.CameraMode.AUTO
    pycolmap.extract_features(
        database_path,
        image_path,
        camera_mode=camera_mode,
        extraction_options=extraction,
        device=pycolmap.Device.cpu,
    )
    matching = pycolmap.FeatureMatchingOptions()
    matching.num_threads = settings.num_threads
    verification = pycolmap.TwoViewGeometryOptions()
    verification.ransac.random_seed = settings.seed
    pycolmap.match_exhaustive(
        database_path,
        matching_options=matching,
        verification_options=verification,
        device=pycolmap.Device.cpu,
    )


def incremental_options(seed: int, num_threads: int = -1) -> pycolmap.IncrementalPipelineOptions:
    """Seeded incremental-mapping options (COLMAP's defaults otherwise)."""
    options = pycolmap.IncrementalPipelineOptions()
    options.random_seed = seed
    options.num_threads = num_threads
    options.mapper.random_seed = seed
    options.mapper.num_threads = num_threads
    return options


def reconstruct_workspace(
    image_path: Path, workspace: Path, settings: ReconstructionSettings = ReconstructionSettings()
) -> dict[int, pycolmap.Reconstruction]:
    """Create ``workspace/database.db`` and ``workspace/sparse/N`` from ``image_path``."""
    workspace.mkdir(parents=True, exist_ok=True)
    database_path = workspace / "database.db"
    if database_path.exists():
        raise FileExistsError(f"{database_path} already exists")
    extract_and_match(database_path, image_path, settings)
    sparse = workspace / "sparse"
    sparse.mkdir(exist_ok=True)
    return pycolmap.incremental_mapping(
        database_path,
        image_path,
        sparse,
        options=incremental_options(settings.seed, settings.num_threads),
    )
