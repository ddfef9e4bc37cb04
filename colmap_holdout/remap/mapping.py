"""Running COLMAP's mappers (pycolmap) on a database, seeded, with a registration callback.

The database must be a copy the caller owns: pycolmap opens it for writing.
"""

from __future__ import annotations

import contextlib
import json
import math
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pycolmap

from colmap_holdout.io.reconstruct import incremental_options
from colmap_holdout.io.workspace import ModelSummary, choose_scored

MAPPERS = ("incremental", "global")
#: The module that runs the global mapper in a child process, and the file it writes its error to.
GLOBAL_CHILD = "colmap_holdout.remap.global_child"
GLOBAL_ERROR_FILE = ".global_mapping_error"
#: How often the parent looks at the child (seconds): the delay before an interrupt kills it.
CHILD_POLL_S = 0.05
#: The child's standard output goes to standard error: ``--json -`` keeps standard output for the JSON.
STDERR_FD = 2
#: Called with the number of images registered so far (incremental mapper only).
Registered = Callable[[int], None]


@dataclass(frozen=True)
class MappingSettings:
    """Which mapper, its seed and thread count, and an optional time limit."""

    mapper: str = "incremental"
    seed: int = 0
    num_threads: int = -1
    max_runtime_s: float | None = None
    #: COLMAP's structure-less registration fallback (on by default; slow on corrupted graphs).
    structure_less_fallback: bool = True


def incremental_pipeline_options(settings: MappingSettings, image_names: Sequence[str],
                                 image_path: Path | None) -> pycolmap.IncrementalPipelineOptions:
    """COLMAP's incremental defaults with every seed set and the image subset applied."""
    options = incremental_options(settings.seed, settings.num_threads)
    options.triangulation.random_seed = settings.seed
    options.image_names = list(image_names)
    options.extract_colors = image_path is not None
    options.structure_less_registration_fallback = settings.structure_less_fallback
    if settings.max_runtime_s is not None:
        options.max_runtime_seconds = max(1, math.ceil(settings.max_runtime_s))
    return options


def global_pipeline_options(settings: MappingSettings, image_names: Sequence[str],
                            image_path: Path | None) -> pycolmap.GlobalPipelineOptions:
    """COLMAP's global (GLOMAP) defaults, CPU only, with every seed set and the image subset applied."""
    options = pycolmap.GlobalPipelineOptions()
    options.random_seed = settings.seed
    options.num_threads = settings.num_threads
    options.image_names = list(image_names)
    mapper = options.mapper
    mapper.random_seed = settings.seed
    mapper.num_threads = settings.num_threads
    mapper.rotation_averaging.random_seed = settings.seed
    mapper.global_positioning.random_seed = settings.seed
    mapper.global_positioning.use_gpu = False
    mapper.retriangulation.random_seed = settings.seed
    mapper.bundle_adjustment.ceres.use_gpu = False
    if image_path is not None:
        options.image_path = str(image_path)
    if settings.max_runtime_s is not None:
        raise ValueError("--max-runtime applies to the incremental mapper only")
    return options


def run_mapping(database: Path, output: Path, settings: MappingSettings, image_names: Sequence[str] = (),
                image_path: Path | None = None, on_registered: Registered | None = None
                ) -> dict[int, pycolmap.Reconstruction]:
    """Map ``database`` into ``output/N`` (N = 0, 1, ...); ``image_names`` restricts the images used.

    An empty ``image_names`` means every image of the database.
    """
    if settings.mapper not in MAPPERS:
        raise ValueError(f"unknown mapper {settings.mapper!r} (choose from {', '.join(MAPPERS)})")
    output.mkdir(parents=True, exist_ok=True)
    images = str(image_path) if image_path is not None else str(output)
    if settings.mapper == "global":
        return run_global_mapping(database, images, output, settings, image_names, image_path)
    registered = [0]

    def initial_pair() -> None:
        registered[0] = registered[0] + 2
        if on_registered is not None:
            on_registered(registered[0])

    def next_image() -> None:
        registered[0] = registered[0] + 1
        if on_registered is not None:
            on_registered(registered[0])

    with cancel_on_signals() as token:
        models = pycolmap.incremental_mapping(
            database, images, output, options=incremental_pipeline_options(settings, image_names, image_path),
            initial_image_pair_callback=initial_pair, next_image_callback=next_image, cancellation_token=token)
    return dict(models)


def run_global_mapping(database: Path, images: str, output: Path, settings: MappingSettings,
                       image_names: Sequence[str], image_path: Path | None) -> dict[int, pycolmap.Reconstruction]:
    """The global mapper in a child process that Ctrl-C or SIGTERM ends at once (KeyboardInterrupt here).

    pycolmap's global mapping takes no cancellation token and returns to Python only between
    its stages; in a child (``colmap_holdout.remap.global_child``) it can be killed instead.
    """
    global_pipeline_options(settings, image_names, image_path)  # bad settings fail here, before a child starts
    error_file = output / GLOBAL_ERROR_FILE
    job = {"database": str(database), "images": images, "output": str(output), "seed": settings.seed,
           "num_threads": settings.num_threads, "image_names": list(image_names),
           "image_path": str(image_path) if image_path is not None else None,
           "log_level": pycolmap.logging.minloglevel, "error_file": str(error_file)}
    with caught_signals() as interrupted:
        child = subprocess.Popen([sys.executable, "-m", GLOBAL_CHILD], stdin=subprocess.PIPE, stdout=STDERR_FD)
        try:
            assert child.stdin is not None
            with contextlib.suppress(BrokenPipeError):  # a child that died at start-up says why in its exit
                child.stdin.write(json.dumps(job).encode())
                child.stdin.close()
            while child.poll() is None and not interrupted.wait(CHILD_POLL_S):
                pass
        finally:
            if child.poll() is None:
                child.kill()
            child.wait()
    if interrupted.is_set():
        raise KeyboardInterrupt
    if child.returncode != 0:
        reason = error_file.read_text() if error_file.is_file() else f"exit status {child.returncode}"
        raise RuntimeError(f"global mapping failed: {reason}")
    return {int(folder.name): pycolmap.Reconstruction(str(folder))
            for folder in sorted(output.iterdir(), key=lambda f: f.name) if folder.name.isdigit()}


@contextmanager
def caught_signals(on_signal: Callable[[], None] | None = None) -> Iterator[threading.Event]:
    """SIGINT and SIGTERM set the event (and call ``on_signal``) instead of raising.

    Outside the main thread signals cannot be caught and the event is never set.
    """
    caught = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(_signum: int, _frame: object) -> None:
        caught.set()
        if on_signal is not None:
            on_signal()

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield caught
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextmanager
def cancel_on_signals() -> Iterator[pycolmap.CancellationToken]:
    """A cancellation token that Ctrl-C (SIGINT) or SIGTERM trips; the mapping then raises KeyboardInterrupt.

    pycolmap swallows a KeyboardInterrupt raised inside its callbacks, so without this a
    Ctrl-C during mapping would be ignored.
    """
    token = pycolmap.CancellationToken()
    with caught_signals(token.cancel) as caught:
        try:
            yield token
        except InterruptedError as exc:
            if caught.is_set():
                raise KeyboardInterrupt from exc
            raise
    if caught.is_set():
        raise KeyboardInterrupt


def largest_model(models: dict[int, pycolmap.Reconstruction]) -> tuple[int, pycolmap.Reconstruction] | None:
    """The model with the most registered images (ties: lowest index), as for scoring; None if empty."""
    if not models:
        return None
    summaries = [ModelSummary(index, Path(str(index)), m.num_reg_images(), m.num_points3D())
                 for index, m in models.items()]
    best = choose_scored(summaries)
    return best.index, models[best.index]


def registered_image_names(reconstruction: pycolmap.Reconstruction) -> set[str]:
    """Names of the registered images of a model."""
    return {reconstruction.image(i).name for i in reconstruction.reg_image_ids()}


#: glog's FATAL: without --verbose COLMAP prints nothing of its own, not even its errors ("Failed to
#: create any sparse model"): the tool reports every outcome itself, in one line.
QUIET_LOG_LEVEL = 3


@contextmanager
def colmap_log_level(level: int) -> Iterator[None]:
    """Raise COLMAP's (glog) minimum log level for the duration, e.g. to keep a progress bar readable."""
    previous = pycolmap.logging.minloglevel
    pycolmap.logging.minloglevel = max(previous, level)
    try:
        yield
    finally:
        pycolmap.logging.minloglevel = previous


def colmap_log(verbose: bool) -> contextlib.AbstractContextManager[None]:
    """COLMAP's own log as the user asked: all of it with ``--verbose``, else nothing below FATAL."""
    return colmap_log_level(0 if verbose else QUIET_LOG_LEVEL)
