"""Shared fixtures: real workspaces built from ../shared/data (cached) and synthetic scenes.

Real workspaces are built once with pycolmap and cached under ``tests/.cache/``, keyed by
the build settings and the pycolmap version. Tests treat them as read-only: copy one with
:func:`copy_workspace` before changing anything.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pycolmap
import pytest

from colmap_holdout.io.reconstruct import ReconstructionSettings, reconstruct_workspace
from colmap_holdout.sample import sample_workspace

REPO = Path(__file__).resolve().parent.parent
#: Test modules of one part use helpers of another (``from test_align import ...``): every part's
#: folder is importable, so a part's tests also run on their own (``pytest tests/harness``).
for _part in sorted(p for p in Path(__file__).resolve().parent.iterdir() if any(p.glob("test_*.py"))):
    if str(_part) not in sys.path:
        sys.path.append(str(_part))
SHARED = Path(os.environ.get("COLMAP_HOLDOUT_SHARED", REPO.parent / "shared"))
DATA = SHARED / "data"
CACHE = REPO / "tests" / ".cache"

TEMPLE_SETTINGS = ReconstructionSettings(max_image_size=640, max_num_features=4096, seed=0)


def require_data(name: str) -> Path:
    """The capture folder ``../shared/data/<name>``, or skip with the reason."""
    folder = DATA / name
    if not (folder / "images").is_dir():
        pytest.skip(f"real capture {name!r} not available: {folder} is absent (../shared/data)")
    return folder


def cached(folder: str, build: Callable[[Path], object]) -> Path:
    """``CACHE/folder``, made once by ``build(scratch)`` and renamed into place; later calls reuse it.

    Under pytest-xdist several workers may ask at once: a lock file makes the others wait for
    the first build instead of repeating it (a workspace build takes a core for a minute).
    """
    target = CACHE / folder
    if target.is_dir():
        return target
    CACHE.mkdir(parents=True, exist_ok=True)
    with open(CACHE / f".{folder}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if target.is_dir():  # another worker made it while this one waited
            return target
        scratch = Path(tempfile.mkdtemp(dir=CACHE, prefix=f".{folder}-"))
        try:
            build(scratch / "ws")
            os.replace(scratch / "ws", target)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    return target


def cached_workspace(name: str, images: Path, settings: ReconstructionSettings) -> Path:
    """A workspace built once from its images, keyed by the build settings and the pycolmap version."""
    key = hashlib.sha256(f"{name}:{settings}:{pycolmap.__version__}".encode()).hexdigest()[:12]
    return cached(f"{name}-{key}", lambda folder: reconstruct_workspace(images, folder, settings))


def cached_copy(name: str, source: Path) -> Path:
    """A read-only-by-convention copy of ``source`` in the cache, keyed by its files' contents."""
    digest = hashlib.sha256()
    for path in sorted(p for p in source.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(source)).encode() + b"\0" + path.read_bytes())
    return cached(f"{name}-copy-{digest.hexdigest()[:12]}", lambda folder: shutil.copytree(source, folder))


def copy_workspace(source: Path, destination: Path) -> Path:
    """A private, writable copy of a workspace."""
    shutil.copytree(source, destination, symlinks=False)
    return destination


@pytest.fixture(scope="session")
def brighton_workspace() -> Path:
    """brighton_beach: the bundled sample (database, sparse/0; images in shared), as a private cached copy.

    The sample is the workspace ``scripts/build_sample.py`` builds with pycolmap from the 18 real
    drone images (SIFT at 1600 px, 2048 features, exhaustive matching, incremental mapping, seed 0).
    Building it again here cost three CPU-minutes of every fresh run; the build itself stays tested
    through temple_ring, which is built from its images.
    """
    require_data("brighton_beach")
    return cached_copy("brighton_beach", sample_workspace())


@pytest.fixture(scope="session")
def temple_workspace() -> Path:
    """temple_ring: 19 Middlebury views (database, sparse/0; ground truth in shared)."""
    data = require_data("temple_ring")
    return cached_workspace("temple_ring", data / "images", TEMPLE_SETTINGS)


@pytest.fixture
def team_umask() -> Iterator[None]:
    """Run with umask 022, as a shared project folder usually has."""
    previous = os.umask(0o022)
    yield
    os.umask(previous)


def synthetic_reconstruction(num_images: int = 20, num_points: int = 400, track_length: int = -1,
                             database: pycolmap.Database | None = None,
                             prior_position: bool = False) -> pycolmap.Reconstruction:
    """A noise-free synthetic scene with a single PINHOLE camera (exact answers)."""
    options = pycolmap.SyntheticDatasetOptions()
    options.num_rigs = 1
    options.num_cameras_per_rig = 1
    options.num_frames_per_rig = num_images
    options.num_points3D = num_points
    options.track_length = track_length
    options.camera_model_id = pycolmap.CameraModelId.PINHOLE
    options.camera_params = [1280.0, 1280.0, 512.0, 384.0]
    options.num_points2D_without_point3D = 10
    options.prior_position = prior_position
    pycolmap.set_random_seed(0)
    if database is None:
        return pycolmap.synthesize_dataset(options)
    return pycolmap.synthesize_dataset(options, database)


@pytest.fixture
def synthetic_workspace(tmp_path: Path) -> Callable[..., Path]:
    """Factory: a workspace folder (database.db + sparse/0) holding a synthetic scene."""
    def make(num_images: int = 20, num_points: int = 400, **kwargs: object) -> Path:
        root = tmp_path / f"synthetic-{num_images}-{num_points}"
        (root / "sparse" / "0").mkdir(parents=True)
        database = pycolmap.Database.open(str(root / "database.db"))
        reconstruction = synthetic_reconstruction(num_images, num_points, database=database, **kwargs)  # type: ignore[arg-type]
        database.close()
        reconstruction.write_binary(str(root / "sparse" / "0"))
        return root
    return make
