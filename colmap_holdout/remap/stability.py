"""v2: BA-independent stability (SPEC "v2") and the run-to-run floor (``--repeat``).

Re-map the database (a copy) on the retained images only, Sim3-align the new model to
the workspace's own model on the camera centres of the shared images (pycolmap's
Umeyama estimator), and compare the shared poses. ``--repeat K`` maps the full image
set K more times with other seeds and aligns every pair of runs: the spread between
runs of the same mapper on the same data is the floor below which v2 cannot resolve
anything.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.db import copy_database, image_ids_by_name, open_readonly, staged_folder
from colmap_holdout.db.copy import link_images
from colmap_holdout.db.schema import inspect_schema
from colmap_holdout.db.tables import require_verified_pairs
from colmap_holdout.errors import BadInputError
from colmap_holdout.holdout.geometry import camera_centre
from colmap_holdout.holdout.metrics import DEFAULT_THRESHOLDS, accuracy_by_threshold, percentile, threshold_key
from colmap_holdout.holdout.relocalize import compare_poses
from colmap_holdout.holdout.score import camera_extent
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED, choose_holdout
from colmap_holdout.io.output import write_json_atomic
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace, registered_images
from colmap_holdout.remap.mapping import (
    MappingSettings,
    Registered,
    largest_model,
    registered_image_names,
    run_mapping,
)

OUTPUT_NAME = "holdout_stability.json"
DATABASE_NAME = "database.db"
MIN_SHARED = 3
#: ``progress(label, total)`` returns the callback that receives the registered count.
ProgressFactory = Callable[[str, int], Registered]


@dataclass(frozen=True)
class ImageComparison:
    """One shared image: the candidate's aligned pose against the reference pose."""

    name: str
    rot_err_deg: float | None
    dir_err_deg: float | None
    err_deg: float | None
    centre_residual: float | None
    reason: str | None


@dataclass(frozen=True)
class ModelComparison:
    """A candidate model Sim3-aligned to a reference model on the shared camera centres."""

    shared: list[str]
    sim3: pycolmap.Sim3d | None
    images: list[ImageComparison]

    def by_name(self) -> dict[str, ImageComparison]:
        """The per-image comparisons keyed by name."""
        return {c.name: c for c in self.images}


def centres(images: dict[str, pycolmap.Image], names: Sequence[str]) -> np.ndarray:
    """The ``(n, 3)`` camera centres of the named images."""
    return np.array([camera_centre(images[name].cam_from_world()) for name in names], dtype=np.float64)


def compare_models(reference: pycolmap.Reconstruction, candidate: pycolmap.Reconstruction,
                   restrict: Sequence[str] | None = None) -> ModelComparison:
    """Align ``candidate`` to ``reference`` (Sim3 on centres) and compare every shared pose.

    Errors are in the reference's frame and units. Fewer than 3 shared images, or a
    degenerate (e.g. collinear) set of centres, gives no alignment and no comparison.
    """
    ref_images, cand_images = registered_images(reference), registered_images(candidate)
    shared = sorted(set(ref_images) & set(cand_images) & (set(restrict) if restrict is not None else set(ref_images)))
    if len(shared) < MIN_SHARED:
        return ModelComparison(shared, None, [])
    sim3 = pycolmap.estimate_sim3d(centres(cand_images, shared), centres(ref_images, shared))
    if sim3 is None or not (math.isfinite(sim3.scale) and sim3.scale > 0):
        return ModelComparison(shared, None, [])
    rows = []
    for name in shared:
        aligned = sim3.transform_camera_world(cand_images[name].cam_from_world())
        view = compare_poses(name, 0, 0, ref_images[name].cam_from_world(), aligned)
        rows.append(ImageComparison(name, view.rot_err_deg, view.dir_err_deg, view.err_deg, view.centre_offset,
                                    view.reason))
    return ModelComparison(shared, sim3, rows)


def pose_statistics(comparison: ModelComparison, thresholds: Sequence[float]) -> dict[str, Any]:
    """Medians and mAA over the shared images (a failed image fails every threshold)."""
    images = comparison.images
    if not images:
        return {"n_shared": len(comparison.shared), "median_rot_err_deg": None, "p90_rot_err_deg": None,
                "median_dir_err_deg": None, "median_centre_residual": None, "confidence": None,
                "mAA_by_threshold": None}
    by_threshold = accuracy_by_threshold([c.err_deg for c in images], thresholds)
    return {
        "n_shared": len(images),
        "median_rot_err_deg": percentile([c.rot_err_deg for c in images], 50),
        "p90_rot_err_deg": percentile([c.rot_err_deg for c in images], 90),
        "median_dir_err_deg": percentile([c.dir_err_deg for c in images], 50),
        "median_centre_residual": percentile([c.centre_residual for c in images], 50),
        "confidence": float(np.mean(list(by_threshold.values()))),
        "mAA_by_threshold": {threshold_key(t): v for t, v in by_threshold.items()},
    }


def sim3_dict(sim3: pycolmap.Sim3d | None) -> dict[str, Any] | None:
    """Plain-data form of a similarity (reference_from_candidate)."""
    if sim3 is None:
        return None
    return {"scale": float(sim3.scale), "rotation_xyzw": [float(v) for v in sim3.rotation.quat],
            "translation": [float(v) for v in sim3.translation]}


def repeat_floor(runs: Sequence[pycolmap.Reconstruction], reference: pycolmap.Reconstruction | None,
                 thresholds: Sequence[float]) -> dict[str, Any]:
    """Align every pair of runs; the floor is the median over pairs of each pair's medians.

    Centre residuals are converted to the reference's units (via each run's Sim3 to the
    reference) so the floor compares with the v2 residual; without a reference they
    stay in the first run's units.
    """
    pairs = []
    for i, j in combinations(range(len(runs)), 2):
        comparison = compare_models(runs[i], runs[j])
        scale = 1.0
        if reference is not None:
            to_reference = compare_models(reference, runs[i]).sim3
            scale = float(to_reference.scale) if to_reference is not None else math.nan
        stats = pose_statistics(comparison, thresholds)
        residual = stats["median_centre_residual"]
        pairs.append({"runs": [i, j], "n_shared": stats["n_shared"], "median_rot_err_deg": stats["median_rot_err_deg"],
                      "median_centre_residual": residual * scale if residual is not None else None,
                      "confidence": stats["confidence"]})
    return {
        "floor_median_rot_err_deg": percentile([p["median_rot_err_deg"] for p in pairs], 50),
        "floor_median_centre_residual": percentile([p["median_centre_residual"] for p in pairs], 50),
        "floor_units": "reference model" if reference is not None else "first repeat run",
        "repeat_pairs": pairs,
    }


@dataclass(frozen=True)
class RemapParameters:
    """Every choice that determines a remap and its stability numbers."""

    mapper: str = "incremental"
    seed: int = DEFAULT_SEED
    num_threads: int = -1
    train_only: bool = False
    fraction: float = DEFAULT_FRACTION
    holdout: tuple[str, ...] = ()
    repeat: int = 0
    thresholds: tuple[float, ...] = DEFAULT_THRESHOLDS
    max_runtime_s: float | None = None
    structure_less_fallback: bool = True

    def settings(self, seed: int | None = None) -> MappingSettings:
        """The mapper settings of one run."""
        return MappingSettings(self.mapper, self.seed if seed is None else seed, self.num_threads, self.max_runtime_s,
                               self.structure_less_fallback)

    def repeat_seeds(self) -> list[int]:
        """Seeds of the ``--repeat`` runs: the next K after ``seed``."""
        return [self.seed + 1 + k for k in range(self.repeat)]

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for the JSON ``parameters`` block."""
        data = dataclasses.asdict(self)
        data["holdout"] = list(self.holdout)
        data["thresholds"] = list(self.thresholds)
        return data


@dataclass(frozen=True)
class RemapInput:
    """What to re-map: a database, optionally the workspace's model to compare with, and images."""

    database: Path
    reference: Workspace | None = None
    image_path: Path | None = None
    workspace: Path | None = None

    def inputs(self) -> dict[str, Any]:
        """The JSON ``inputs`` block."""
        return {"workspace": str(self.workspace) if self.workspace else None, "database": str(self.database),
                "reference_model": str(self.reference.scored.path) if self.reference else None,
                "image_path": str(self.image_path) if self.image_path else None}


def database_image_names(database: Path) -> list[str]:
    """The database's image names; rejects foreign files and databases without verified pairs."""
    connection = open_readonly(database)
    try:
        inspect_schema(connection, database)
        require_verified_pairs(connection, database)
        return sorted(image_ids_by_name(connection))
    finally:
        connection.close()


Plan = tuple[list[str], list[str], list[str]]


def plan_images(source: RemapInput, params: RemapParameters) -> Plan:
    """``(database names, images given to the mapper, held-out names)``; rejects bad input early."""
    names = database_image_names(source.database)
    if params.repeat == 1 or params.repeat < 0:
        raise BadInputError(f"--repeat needs at least 2 runs to compare, got {params.repeat}")
    if not params.train_only:
        return names, names, []
    if source.reference is None:
        raise BadInputError("--train-only needs the workspace's model (sparse/) to split and compare with")
    registered = source.reference.registered_names
    missing = sorted(set(registered) - set(names))
    if missing:
        raise BadInputError(f"the model registers {missing[0]!r}, which is not in the database {source.database}")
    held_out = choose_holdout(registered, params.fraction, params.seed, params.holdout)
    held = set(held_out)
    return names, [name for name in registered if name not in held], held_out


def image_rows(names: Sequence[str], held_out: set[str], registered: set[str],
               comparison: ModelComparison | None) -> list[dict[str, Any]]:
    """The per-image table of a remap."""
    compared = comparison.by_name() if comparison is not None else {}
    rows = []
    for name in names:
        c = compared.get(name)
        reason: str | None
        if name in held_out:
            reason = "held out (not given to the mapper)"
        elif name not in registered:
            reason = "not re-registered"
        elif c is None:
            reason = "not in the reference model" if comparison is not None and comparison.sim3 else "not compared"
        else:
            reason = c.reason
        rows.append({"name": name, "held_out": name in held_out, "reregistered": name in registered,
                     "rot_err_deg": c.rot_err_deg if c else None, "dir_err_deg": c.dir_err_deg if c else None,
                     "err_deg": c.err_deg if c else None, "centre_residual": c.centre_residual if c else None,
                     "reason": reason})
    return rows


def remap_workspace(source: RemapInput, output: Path, params: RemapParameters, force: bool = False,
                    progress: ProgressFactory | None = None, plan: Plan | None = None) -> Result:
    """Re-map ``source`` into the new workspace ``output`` and measure v2 stability.

    ``output`` receives ``database.db`` (a copy), ``sparse/N``, ``repeat/K/N`` with
    ``--repeat``, and ``holdout_stability.json``; it appears only when complete.
    ``plan`` is :func:`plan_images`' answer when the caller already validated the input.
    """
    names, candidates, held_out = plan if plan is not None else plan_images(source, params)
    held = set(held_out)
    reference = source.reference.reconstruction if source.reference is not None else None
    with staged_folder(output, force) as staging:
        database = staging / DATABASE_NAME
        copy_database(source.database, database)
        link_images(source.workspace, staging)
        callback = progress("mapping", len(candidates)) if progress is not None else None
        models = run_mapping(database, staging / "sparse", params.settings(),
                             candidates if params.train_only else (), source.image_path, callback)
        everywhere = set().union(*(registered_image_names(m) for m in models.values())) if models else set()
        leaked = sorted(everywhere & held)
        if leaked:
            raise RuntimeError(f"held-out image {leaked[0]!r} entered the train-only model: no v2 result")
        best = largest_model(models)
        registered = registered_image_names(best[1]) if best is not None else set()
        comparison = compare_models(reference, best[1], candidates) if reference is not None and best else None
        summary = remap_summary(names, candidates, held_out, models, best, registered, comparison, source, params)
        if params.repeat:
            runs = []
            for k, seed in enumerate(params.repeat_seeds()):
                callback = progress(f"repeat {k + 1}/{params.repeat}", len(names)) if progress is not None else None
                run = largest_model(run_mapping(database, staging / "repeat" / str(k), params.settings(seed),
                                                (), source.image_path, callback))
                if run is not None:
                    runs.append(run[1])
            summary.update(repeat_floor(runs, reference, params.thresholds))
            summary["repeat_seeds"] = params.repeat_seeds()
            summary["n_repeat_models"] = len(runs)
        status, notes = remap_status(summary, reference is not None)
        rows = image_rows(sorted(set(candidates) | held), held, registered, comparison)
        result = Result("remap", source.inputs(), params.to_dict(), status, summary, "images", rows, notes)
        write_json_atomic(staging / OUTPUT_NAME, result.to_dict())
    return result


def remap_summary(names: Sequence[str], candidates: Sequence[str], held_out: Sequence[str],
                  models: dict[int, pycolmap.Reconstruction], best: tuple[int, pycolmap.Reconstruction] | None,
                  registered: set[str], comparison: ModelComparison | None, source: RemapInput,
                  params: RemapParameters) -> dict[str, Any]:
    """The stability summary (SPEC field names first)."""
    n_reregistered = len(registered & set(candidates))
    stats = pose_statistics(comparison, params.thresholds) if comparison is not None else pose_statistics(
        ModelComparison([], None, []), params.thresholds)
    summary: dict[str, Any] = {
        "n_shared": stats["n_shared"] if comparison is not None else None,
        "n_reregistered": n_reregistered,
        "median_rot_err_deg": stats["median_rot_err_deg"],
        "median_centre_residual": stats["median_centre_residual"],
        "confidence": stats["confidence"],
        "mAA_by_threshold": stats["mAA_by_threshold"],
        "p90_rot_err_deg": stats["p90_rot_err_deg"],
        "median_dir_err_deg": stats["median_dir_err_deg"],
        "mapper": params.mapper,
        "train_only": params.train_only,
        "n_database_images": len(names),
        "n_mapped_images": len(candidates),
        "reregistration_rate": n_reregistered / len(candidates) if candidates else None,
        "n_held_out": len(held_out),
        "held_out": list(held_out),
        "n_models": len(models),
        "mapped_model": best[0] if best is not None else None,
    }
    if source.reference is not None and comparison is not None:
        extent = camera_extent(source.reference.reconstruction)
        residual = summary["median_centre_residual"]
        summary["median_centre_residual_rel"] = residual / extent if residual is not None and extent > 0 else None
        expected = [n for n in candidates if n in set(source.reference.registered_names)]
        compared = comparison.by_name()
        all_errors = [compared[n].err_deg if n in compared else None for n in expected]
        summary["confidence_retained"] = (float(np.mean(list(accuracy_by_threshold(all_errors, params.thresholds)
                                                             .values()))) if all_errors else None)
        summary["sim3"] = sim3_dict(comparison.sim3)
        summary["reference_model"] = source.reference.scored.index
    return summary


def remap_status(summary: dict[str, Any], has_reference: bool) -> tuple[str, list[str]]:
    """``ok`` when the stability numbers exist (or there was nothing to compare with); notes."""
    notes = []
    if summary["mapped_model"] is None:
        return STATUS_NO_EVALUABLE, ["the mapper registered no model: no stability score (never a pass)"]
    if not has_reference:
        notes.append("the workspace has no model (sparse/) to compare with: mapping only, no stability numbers")
        return STATUS_OK, notes
    if summary["confidence"] is None:
        return STATUS_NO_EVALUABLE, [f"fewer than {MIN_SHARED} shared images could be aligned: no stability score"]
    if summary["n_reregistered"] < summary["n_mapped_images"]:
        notes.append(f"{summary['n_mapped_images'] - summary['n_reregistered']} of the mapped images were not "
                     "re-registered; 'confidence_retained' counts them as failures")
    return STATUS_OK, notes
