"""v1: the track-leakage-free hold-out score (SPEC "v1")."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.holdout.geometry import bounding_box_diagonal, camera_centres
from colmap_holdout.holdout.metrics import (
    DEFAULT_THRESHOLDS,
    FINE_THRESHOLDS,
    accuracy_by_threshold,
    mean_average_accuracy,
    percentiles,
    threshold_key,
)
from colmap_holdout.holdout.relocalize import DEFAULT_MAX_ERROR_PX, ViewResult, relocalize_view
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED, choose_holdout
from colmap_holdout.holdout.trusted import (
    Correspondences,
    PointIds,
    allowed_rows,
    leaked_point_ids,
    trusted_point_ids,
    view_correspondences,
    views_correspondences,
)
from colmap_holdout.io.observations import Observations, PointTable, load_tables
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace, registered_images, registered_names

Progress = Callable[[int, int], None]

LEAKED_NOTE = (
    "--no-barrier: held-out views were re-localised against points they helped triangulate. "
    "This is the vacuous leaked ablation (errors tend to 0 whatever the model's accuracy); "
    "it is not a score."
)
GATE_NOTE = (
    "--min-confidence is a candidate gate that the paper does not validate: no known "
    "threshold separates failure from benign undersampling."
)


#: The per-view row's fields, in order (the row adds ``centre_offset_rel``).
VIEW_FIELDS = tuple(field.name for field in dataclasses.fields(ViewResult))


@dataclass(frozen=True)
class ScoreParameters:
    """Every choice that determines a score."""

    fraction: float = DEFAULT_FRACTION
    seed: int = DEFAULT_SEED
    tau: int = 2
    thresholds: tuple[float, ...] = DEFAULT_THRESHOLDS
    fine_thresholds: tuple[float, ...] = FINE_THRESHOLDS
    barrier: bool = True
    max_error_px: float = DEFAULT_MAX_ERROR_PX
    holdout: tuple[str, ...] = ()
    min_confidence: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for the JSON ``parameters`` block."""
        data = dataclasses.asdict(self)
        data["thresholds"] = list(self.thresholds)
        data["fine_thresholds"] = list(self.fine_thresholds)
        data["holdout"] = list(self.holdout)
        return data


@dataclass
class HoldoutEvaluation:
    """Per-view outcomes of a hold-out evaluation on one reconstruction."""

    held_out: list[str]
    n_trusted_points: int
    views: list[ViewResult]
    extent: float


def images_extent(images: Iterable[pycolmap.Image]) -> float:
    """Diagonal of the bounding box of the images' camera centres."""
    return bounding_box_diagonal(camera_centres([image.cam_from_world() for image in images]))


def camera_extent(reconstruction: pycolmap.Reconstruction) -> float:
    """Diagonal of the bounding box of the registered camera centres."""
    return images_extent(map(reconstruction.image, reconstruction.reg_image_ids()))


def registered_by_name(reconstruction: pycolmap.Reconstruction) -> dict[str, pycolmap.Image]:
    """The registered images by name, read once; a name registered twice is bad input (as
    :func:`registered_names` says it)."""
    images = [reconstruction.image(i) for i in reconstruction.reg_image_ids()]
    by_name = {image.name: image for image in images}
    if len(by_name) != len(images):
        registered_names(reconstruction)
    return by_name


def gather_all(tables: tuple[Observations, PointTable], image_ids: Sequence[int],
               allowed: NDArray[np.bool_] | None) -> list[Correspondences] | None:
    """Every held-out view's correspondences in one pass; None when that fails: each view then gathers its
    own, so a table inconsistency fails exactly the views it touches."""
    try:
        return views_correspondences(*tables, image_ids, allowed)
    except Exception:  # noqa: BLE001 - retried view by view, where any error fails its view
        return None


def evaluate_view(reconstruction: pycolmap.Reconstruction, tables: tuple[Observations, PointTable],
                  image: pycolmap.Image, allowed: NDArray[np.bool_] | None, params: ScoreParameters,
                  gathered: Correspondences | None = None) -> ViewResult:
    """Gather one view's trusted correspondences (unless ``gathered``) and re-localise it; any error fails the view."""
    try:
        correspondences = gathered if gathered is not None else view_correspondences(*tables, image.image_id,
                                                                                       allowed)
        stored = image.cam_from_world()
        camera = reconstruction.camera(image.camera_id)
    except Exception as exc:  # noqa: BLE001 - fail closed
        return ViewResult.failure(image.name, 0, f"error: {type(exc).__name__}: {exc}")
    return relocalize_view(image.name, stored, correspondences, camera, params.seed, params.max_error_px)


def evaluate_holdout(reconstruction: pycolmap.Reconstruction, held_out: Sequence[str], params: ScoreParameters,
                     progress: Progress | None = None, model_path: Path | None = None,
                     threads: int = 1, tables: tuple[Observations, PointTable] | None = None,
                     by_name: dict[str, pycolmap.Image] | None = None) -> HoldoutEvaluation:
    """Re-localise every held-out view against the trusted points (or all its points, leaked).

    Views run on ``threads`` threads (pycolmap releases the GIL); each view's RANSAC seed
    depends only on its name, so the result does not depend on the thread count.
    ``by_name``: the registered images by name, when the caller has them.
    """
    by_name = registered_images(reconstruction) if by_name is None else by_name
    extent = images_extent(by_name.values())
    retained = len(by_name) - len(held_out)
    if retained <= params.tau:
        reason = (f"too few retained images ({retained}) for tau = {params.tau}: the hold-out needs more retained "
                  "images than tau, or every trusted point is seen by all of them")
        return HoldoutEvaluation(list(held_out), 0, [ViewResult.failure(name, 0, reason) for name in held_out],
                                 extent)
    images = [by_name[name] for name in held_out]
    held_out_ids = [image.image_id for image in images]
    observations, points = tables if tables is not None else load_tables(reconstruction, model_path)
    trusted: PointIds | None
    if params.barrier:
        trusted = trusted_point_ids(observations, held_out_ids, params.tau)
        n_trusted_points = len(trusted)
    else:
        trusted = None
        n_trusted_points = len(leaked_point_ids(observations, held_out_ids))
    allowed = allowed_rows(points, trusted)
    gathered = gather_all((observations, points), held_out_ids, allowed)

    def evaluate(k: int) -> ViewResult:
        return evaluate_view(reconstruction, (observations, points), images[k], allowed, params,
                             gathered[k] if gathered is not None else None)

    views = []
    if threads > 1:
        from concurrent.futures import ThreadPoolExecutor  # only a threaded run needs it
    with ThreadPoolExecutor(max_workers=threads) if threads > 1 else nullcontext() as pool:
        indices = range(len(images))
        results = pool.map(evaluate, indices) if pool is not None else map(evaluate, indices)
        for done, view in enumerate(results, start=1):
            views.append(view)
            if progress is not None:
                progress(done, len(held_out))
    return HoldoutEvaluation(list(held_out), n_trusted_points, views, extent)


def view_rows(evaluation: HoldoutEvaluation) -> list[dict[str, Any]]:
    """The per-view table, with the centre offset also relative to the model extent."""
    rows = []
    for view in evaluation.views:
        row = {name: getattr(view, name) for name in VIEW_FIELDS}  # asdict without its deep copies of scalars
        offset = view.centre_offset
        row["centre_offset_rel"] = offset / evaluation.extent if offset is not None and evaluation.extent > 0 else None
        rows.append(row)
    return rows


def summarise(evaluation: HoldoutEvaluation, params: ScoreParameters) -> tuple[str, dict[str, Any]]:
    """Status and summary statistics; no localised view means no confidence (fail closed)."""
    views = evaluation.views
    errors = [v.err_deg for v in views]
    n_localized = sum(v.localized for v in views)
    status = STATUS_OK if n_localized > 0 else STATUS_NO_EVALUABLE
    by_threshold = accuracy_by_threshold(errors, params.thresholds)
    median_rot, p90_rot = percentiles([v.rot_err_deg for v in views], (50, 90))
    median_dir, p90_dir = percentiles([v.dir_err_deg for v in views], (50, 90))
    median_offset, p90_offset = percentiles([v.centre_offset for v in views], (50, 90))
    summary: dict[str, Any] = {
        "confidence": mean_average_accuracy(errors, params.thresholds) if status == STATUS_OK else None,
        "mAA_by_threshold": {threshold_key(t): a for t, a in by_threshold.items()} if status == STATUS_OK else None,
        "mAA_fine": mean_average_accuracy(errors, params.fine_thresholds) if status == STATUS_OK else None,
        "loc_rate": n_localized / len(views),
        "n_held_out": len(views),
        "n_localized": n_localized,
        "held_out": evaluation.held_out,
        "n_trusted_points": evaluation.n_trusted_points,
        "median_rot_err_deg": median_rot,
        "p90_rot_err_deg": p90_rot,
        "median_dir_err_deg": median_dir,
        "p90_dir_err_deg": p90_dir,
        "median_centre_offset": median_offset,
        "p90_centre_offset": p90_offset,
        "median_centre_offset_rel": median_offset / evaluation.extent
        if median_offset is not None and evaluation.extent > 0 else None,
        "model_extent": evaluation.extent,
        "barrier": params.barrier,
    }
    return status, summary


def gate_summary(confidence: float | None, min_confidence: float) -> dict[str, Any]:
    """The optional ``--min-confidence`` gate; an absent confidence never passes."""
    return {
        "min_confidence": min_confidence,
        "passed": confidence is not None and confidence >= min_confidence,
        "validated": False,
        "note": GATE_NOTE,
    }


def score_reconstruction(reconstruction: pycolmap.Reconstruction, params: ScoreParameters,
                         progress: Progress | None = None, model_path: Path | None = None, threads: int = 1,
                         tables: tuple[Observations, PointTable] | None = None,
                         ) -> tuple[str, dict[str, Any], list[dict[str, Any]]]:
    """Split, evaluate and summarise one reconstruction: status, summary and per-view rows.

    ``model_path``, the folder the reconstruction was read from, lets its ``images.bin``
    be decoded directly (fast); without it pycolmap's objects are walked. ``tables``, when
    given (an OpenSfM delivery's), are the observations and points themselves.
    """
    by_name = registered_by_name(reconstruction)
    names = sorted(by_name)
    held_out = choose_holdout(names, params.fraction, params.seed, params.holdout)
    evaluation = evaluate_holdout(reconstruction, held_out, params, progress, model_path, threads, tables, by_name)
    status, summary = summarise(evaluation, params)
    summary["n_registered"] = len(names)
    return status, summary, view_rows(evaluation)


def score_workspace(workspace: Workspace, params: ScoreParameters,
                    progress: Progress | None = None, threads: int = 1) -> Result:
    """The ``score`` command's computation on a loaded workspace."""
    status, summary, rows = score_reconstruction(workspace.reconstruction, params, progress,
                                                 workspace.scored.path, threads, workspace.observation_tables())
    summary["registration_rate"] = workspace.registration_rate
    summary["n_database_images"] = len(workspace.database_images) if workspace.database_images is not None else None
    summary["n_models"] = len(workspace.models)
    summary["scored_model"] = workspace.scored.index
    summary["models"] = [
        {"index": m.index, "path": str(m.path), "n_registered": m.n_registered, "n_points3D": m.n_points3D}
        for m in workspace.models
    ]
    if params.min_confidence is not None:
        summary["gate"] = gate_summary(summary["confidence"], params.min_confidence)
    notes = (list(workspace.delivery.notes) if workspace.delivery else []) + ([] if params.barrier else [LEAKED_NOTE])
    inputs = {
        "workspace": str(workspace.root),
        "model": str(workspace.scored.path),
        **workspace.source_inputs(),
        "database": str(workspace.database_path) if workspace.database_path else None,
    }
    return Result("score", inputs, params.to_dict(), status, summary, "views", rows, notes)
