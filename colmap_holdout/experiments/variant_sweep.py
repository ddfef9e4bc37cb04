"""``sweep --mode variants``: the paper's confound-free ranking test (SPEC "Natural pipeline variants").

Each variant rebuilds the capture from its images with pycolmap (extraction, matching,
mapping; :mod:`colmap_holdout.experiments.variant_pipeline`), then gets the same row as
every other sweep mode (score, alignment, proxies) and the completeness-counting true
quality (:mod:`colmap_holdout.experiments.true_quality`).

Layout of the sweep folder::

    features/<key>/database.db    one extraction per distinct set of extraction options
    levels/<variant>/mapped/      the variant's database (a copy, matched), images link, sparse/N
    levels/<variant>/row.json     written last: a rerun reuses it while the options are unchanged
    sweep.csv, sweep.json

A variant's mapped model is kept, so ``reevaluate`` re-scores and re-aligns it without
mapping again (for example after the alignment gained a field).
"""

from __future__ import annotations

import dataclasses
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from colmap_holdout.accuracy.align import AlignParameters
from colmap_holdout.accuracy.reference import derived_thresholds
from colmap_holdout.db.images import image_names
from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.sweep import (
    CSV_NAME,
    JSON_NAME,
    LEVELS_FOLDER,
    NOTES,
    PLAN_NAME,
    ROW_COLUMNS,
    ROW_NAME,
    STATUS_FAILED,
    STATUS_NO_MODEL,
    SweepParameters,
    add_reason,
    clear_staging,
    commit_level,
    evaluate_model,
    fill_row,
    finished_row,
    prepare_output,
    read_json_object,
    table_csv,
    table_summary,
)
from colmap_holdout.experiments.true_quality import (
    COMPLETE_TRUTHS,
    DEFAULT_TRUTH_THRESHOLDS,
    complete_mAA,
    cv_residuals,
    failure_reason,
    gnss_mAA,
    has_model,
    reference_errors,
)
from colmap_holdout.experiments.variant_pipeline import (
    DATABASE_NAME,
    EXTRACTION_RECORD,
    CameraSetup,
    Features,
    StageCallback,
    StageTimes,
    build_variant,
    camera_setup,
    extract_shared,
    extraction_key,
)
from colmap_holdout.experiments.variants import DEFAULT_VARIANTS, Variant
from colmap_holdout.holdout.geometry import bounding_box_diagonal, camera_centre
from colmap_holdout.io.output import write_json_atomic, write_text_atomic
from colmap_holdout.io.parallel import Executor, OnDone, TaskOutcome, make_executor
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK, Result
from colmap_holdout.io.workspace import load_workspace, read_model
from colmap_holdout.meta import __version__
from colmap_holdout.remap.mapping import colmap_log

MODE = "variants"
FEATURES_FOLDER = "features"
MAPPED_FOLDER = "mapped"
#: ``on_stage(variant, stage)``: a variant enters a stage (extract, copy, match, map, evaluate).
VariantStageCallback = Callable[[str, str], None]
VARIANT_NOTES = [
    "Variants rebuild the capture from its images with no injected corruption (the paper's confound-free test).",
    "true_mAA and gnss_mAA count every database image: an unregistered image fails every threshold.",
    "A variant with no model, or with a model that could not be aligned to the truth, counts 0.0 in them "
    "(truth_reason says why).",
]


@dataclass(frozen=True)
class VariantSettings:
    """The variants and the choices every variant shares (besides :class:`SweepParameters`)."""

    variants: tuple[Variant, ...] = DEFAULT_VARIANTS
    max_image_size: int | None = None
    truth_thresholds: tuple[float, ...] = DEFAULT_TRUTH_THRESHOLDS
    #: One by default: with more, COLMAP numbers the images in the order they finish, and the map varies.
    extraction_threads: int = 1
    matching_threads: int = -1

    def __post_init__(self) -> None:
        if not self.variants:
            raise BadInputError("no variant to sweep")
        if not self.truth_thresholds or any(not t > 0 for t in self.truth_thresholds):
            raise BadInputError("--truth-thresholds must be positive metres")

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON ``parameters`` block."""
        return {"variants": [dataclasses.asdict(v) for v in self.variants], "max_image_size": self.max_image_size,
                "truth_thresholds": list(self.truth_thresholds), "extraction_threads": self.extraction_threads,
                "matching_threads": self.matching_threads}

    def identity(self) -> dict[str, Any]:
        """What a finished sweep folder must share to be resumed (not the variant list, nor threads)."""
        return {"truth_thresholds": list(self.truth_thresholds)}


@dataclass(frozen=True)
class VariantInput:
    """The images to rebuild, and the workspace database whose cameras they use (if any)."""

    root: Path
    image_path: Path
    database: Path | None

    @property
    def name(self) -> str:
        """The capture's default name: the workspace folder's name."""
        return self.root.resolve().name

    def inputs(self) -> dict[str, Any]:
        """The JSON ``inputs`` block."""
        return {"workspace": str(self.root.resolve()), "image_path": str(self.image_path.resolve()),
                "database": str(self.database.resolve()) if self.database is not None else None}


def resolve_variant_input(workspace: Path | None, database_path: Path | None,
                          image_path: Path | None) -> VariantInput:
    """The images (``--image_path`` or WORKSPACE/images) and the database (default WORKSPACE/database.db)."""
    if workspace is None and image_path is None:
        raise BadInputError("--mode variants needs a WORKSPACE with images/ (or --image_path)")
    images = image_path if image_path is not None else workspace / "images"  # type: ignore[operator]
    if not images.is_dir():
        raise BadInputError(f"images folder not found: {images} (--mode variants rebuilds from the images)")
    if not any(p.is_file() for p in images.iterdir()):
        raise BadInputError(f"images folder is empty: {images}")
    database = database_path
    if database is None and workspace is not None and (workspace / "database.db").is_file():
        database = workspace / "database.db"
    if database is not None and not database.is_file():
        raise BadInputError(f"database not found: {database}")
    root = workspace if workspace is not None else images.parent
    return VariantInput(root, images, database)


@dataclass(frozen=True)
class VariantJob:
    """Everything a worker needs to compute one variant's row."""

    source: VariantInput
    params: SweepParameters
    settings: VariantSettings
    camera: CameraSetup
    variant: Variant
    folder: Path
    features: Path
    capture: str
    reference_thresholds: tuple[float, ...] = ()
    reevaluate: bool = False
    charge_extraction: bool = False
    verbose: bool = False

    @property
    def label(self) -> str:
        """The variant's name (the row's and the folder's)."""
        return self.variant.name

    def build_identity(self) -> dict[str, Any]:
        """What the kept model depends on: a model built otherwise is never re-evaluated, it is rebuilt.

        The mapper's thread count is part of it: more than one thread changes the map.
        """
        return {"variant": self.variant.options(), "camera": self.camera.to_dict(), "seed": self.params.seed,
                "threads": self.params.threads, "inputs": self.source.inputs()}

    def identity(self) -> dict[str, Any]:
        """What a finished row must share to be reused."""
        return {**self.params.identity(), **self.settings.identity(), **self.build_identity()}

    def align_parameters(self) -> AlignParameters:
        """The alignment of every variant: the score's split and the reference's extent thresholds."""
        return dataclasses.replace(self.params.align_parameters(0), ref_thresholds=self.reference_thresholds)


def empty_variant_row(job: VariantJob) -> dict[str, Any]:
    """A row of nulls for one variant."""
    row: dict[str, Any] = dict.fromkeys(ROW_COLUMNS)
    row.update({"capture": job.capture, "mode": MODE, "variant": job.label, "status": STATUS_OK})
    return row


def kept_row(job: VariantJob) -> dict[str, Any] | None:
    """The previous row of this variant if its model was built the same way and is still there."""
    row = finished_row(job.folder / ROW_NAME, {"build": job.build_identity()})
    if row is None:
        return None
    if row.get("status") != STATUS_NO_MODEL and not any((job.folder / MAPPED_FOLDER / "sparse").glob("*")):
        return None
    return row


def evaluate_variant(job: VariantJob, row: dict[str, Any], on_stage: StageCallback | None) -> float:
    """Score, align, proxies and the true quality of the variant's kept model; the seconds it took."""
    if on_stage is not None:
        on_stage("evaluate")
    started = time.monotonic()
    workspace = load_workspace(job.folder / MAPPED_FOLDER)
    align = evaluate_model(workspace, job.folder, job.params.score_parameters(0), job.align_parameters(),
                           job.params.threads, row)
    database_names = workspace.database_images or []
    if align is None:
        row["truth_reason"] = "no alignment: no true quality"
    else:
        if job.params.reference is not None:
            row["true_mAA"] = complete_mAA(reference_errors(align.rows), database_names, job.reference_thresholds)
        row["gnss_mAA"], row["truth_reason"] = gnss_mAA(cv_residuals(align.rows), database_names,
                                                        job.settings.truth_thresholds)
    return round(time.monotonic() - started, 3)


def build(job: VariantJob, row: dict[str, Any], on_stage: StageCallback | None) -> StageTimes:
    """Copy the shared features, match and map into the level folder; the stage times."""
    record = read_json_object(job.features / EXTRACTION_RECORD) or {}
    times = StageTimes(extract_s=float(record.get("extract_s", 0.0)) if job.charge_extraction else 0.0,
                       features_reused=not job.charge_extraction)
    database = job.features / DATABASE_NAME
    models = build_variant(database, job.source.image_path, job.folder / MAPPED_FOLDER, job.variant,
                           job.params.seed, job.settings.matching_threads, job.params.threads, times, on_stage)
    row["workspace"] = str(Path(LEVELS_FOLDER) / job.label / MAPPED_FOLDER)
    if not models:
        row.update({"status": STATUS_NO_MODEL, "n_models": 0, "n_registered": 0, "registration_rate": 0.0,
                    "n_database_images": len(image_names(database))})
        add_reason(row, "mapping: the mapper registered no model")
    return times


def compute_variant(job: VariantJob, on_stage: StageCallback | None = None) -> dict[str, Any]:
    """One variant's row; an internal error is a ``failed`` row."""
    row = empty_variant_row(job)
    row["features"] = job.features.name

    def work() -> None:
        previous = kept_row(job) if job.reevaluate else None
        if previous is not None:
            for key in ("features", "features_reused", "extract_s", "copy_s", "match_s", "map_s", "workspace",
                        "n_database_images", "n_models", "n_registered", "registration_rate"):
                row[key] = previous.get(key)
            if previous.get("status") == STATUS_NO_MODEL:
                row["status"], row["reason"] = STATUS_NO_MODEL, previous.get("reason")
        else:
            row.update(build(job, row, on_stage).to_row())
        if row["status"] != STATUS_NO_MODEL:
            row["evaluate_s"] = evaluate_variant(job, row, on_stage)

    return fill_row(row, work)


def row_document(job: VariantJob, row: dict[str, Any]) -> dict[str, Any]:
    """The content of a variant's ``row.json``."""
    return {"tool_version": __version__, "variant": job.label, "identity": job.identity(),
            "build": job.build_identity(), "computed_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "row": row}


def run_variant(job: VariantJob, on_stage: VariantStageCallback | None = None) -> dict[str, Any]:
    """A worker's job: compute one variant and write its ``row.json`` (atomically, last)."""
    job.folder.mkdir(parents=True, exist_ok=True)
    clear_staging(job.folder)
    callback = partial(on_stage, job.label) if on_stage is not None else None
    with colmap_log(job.verbose):
        row = compute_variant(job, callback)
    commit_level(job.folder, row_document(job, row))
    return row


@dataclass(frozen=True)
class ExtractionJob:
    """One shared extraction (a worker's job in the first phase)."""

    folder: Path
    image_path: Path
    variant: Variant
    camera: CameraSetup
    num_threads: int
    verbose: bool = False


def run_extraction(job: ExtractionJob) -> Features:
    """Build (or find) one shared feature database."""
    with colmap_log(job.verbose):
        return extract_shared(job.folder, job.image_path, job.variant, job.camera, job.num_threads)


def reusable_variant_row(job: VariantJob) -> dict[str, Any] | None:
    """The row of a finished variant with the same options and inputs (never a failed one)."""
    return finished_row(job.folder / ROW_NAME, {"variant": job.label, "identity": job.identity()})


@dataclass
class VariantPlan:
    """The variants of a sweep: those to compute and those already done."""

    source: VariantInput
    params: SweepParameters
    settings: VariantSettings
    camera: CameraSetup
    output: Path
    jobs: list[VariantJob]
    reused: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def labels(self) -> list[str]:
        """Every variant's name, in sweep order."""
        return [v.name for v in self.settings.variants]

    def parameters(self) -> dict[str, Any]:
        """The JSON ``parameters`` block."""
        data = {**self.params.to_dict(), **self.settings.to_dict(), "camera": self.camera.to_dict()}
        data.pop("levels")
        return data

    def extraction_jobs(self) -> list[ExtractionJob]:
        """One job per distinct extraction the variants still to compute need (built or not yet)."""
        jobs: dict[Path, ExtractionJob] = {}
        for job in self.jobs:
            jobs.setdefault(job.features, ExtractionJob(job.features, self.source.image_path, job.variant,
                                                        self.camera, self.settings.extraction_threads, job.verbose))
        return list(jobs.values())


def plan_document(source: VariantInput, params: SweepParameters, settings: VariantSettings,
                  camera: CameraSetup) -> dict[str, Any]:
    """The content of ``sweep_plan.json``."""
    return {"tool_version": __version__, "identity": {**params.identity(), **settings.identity(),
                                                      "camera": camera.to_dict()},
            "inputs": source.inputs()}


def reference_thresholds(reference: Path | None) -> tuple[float, ...]:
    """IMC-style distance thresholds from the whole reference model's extent (the same for every variant)."""
    if reference is None:
        return ()
    truth = read_model(reference)
    centres = np.array([camera_centre(truth.image(i).cam_from_world()) for i in truth.reg_image_ids()])
    return derived_thresholds(bounding_box_diagonal(centres))


def plan_variants(source: VariantInput, params: SweepParameters, settings: VariantSettings, output: Path,
                  force: bool = False, reevaluate: bool = False, verbose: bool = False) -> VariantPlan:
    """Prepare ``output`` and sort the variants into those to compute and those finished.

    With ``reevaluate`` every variant is computed again, but a kept model built with the
    same options is re-scored and re-aligned rather than rebuilt; the evaluation
    parameters (``--reference``, the split) may then differ from the folder's.
    """
    if params.mode != MODE:
        raise BadInputError(f"plan_variants needs mode {MODE!r}, got {params.mode!r}")
    camera = camera_setup(source.database, settings.max_image_size)
    document = plan_document(source, params, settings, camera)
    if reevaluate and (output / PLAN_NAME).is_file():
        write_json_atomic(output / PLAN_NAME, document)
    prepare_output(output, document, force)
    if force:
        shutil.rmtree(output / FEATURES_FOLDER, ignore_errors=True)
    (output / FEATURES_FOLDER).mkdir(exist_ok=True)
    capture = params.capture or source.name
    thresholds = reference_thresholds(params.reference)
    plan = VariantPlan(source, params, settings, camera, output, [])
    for variant in settings.variants:
        features = output / FEATURES_FOLDER / extraction_key(variant, camera)
        job = VariantJob(source, params, settings, camera, variant, output / LEVELS_FOLDER / variant.name, features,
                         capture, thresholds, reevaluate, verbose=verbose)
        previous = None if reevaluate else reusable_variant_row(job)
        if previous is not None:
            plan.reused[job.label] = previous
        else:
            plan.jobs.append(job)
    return plan


def extract_all(plan: VariantPlan, executor: Executor,
                on_stage: VariantStageCallback | None = None) -> dict[Path, Features | str]:
    """The first phase: every shared extraction still missing (each once); the features or the error."""
    wanted = [job for job in plan.extraction_jobs()
              if not all(j.reevaluate and kept_row(j) is not None for j in plan.jobs if j.features == job.folder)]
    if on_stage is not None:
        for job in plan.jobs:
            if any(w.folder == job.features for w in wanted):
                on_stage(job.label, "extract")
    outcomes: list[TaskOutcome[Features]] = executor.run(run_extraction, wanted)
    return {job.folder: outcome.value if outcome.value is not None else (outcome.error or "extraction failed")
            for job, outcome in zip(wanted, outcomes, strict=True)}


def truth_sources(rows: Sequence[dict[str, Any]], reference: bool) -> list[str]:
    """The completeness-counting truths the capture has: ``true_mAA`` with ``--reference``, and any a row measured.

    GNSS counts as a source once one variant was measured against it; when none was, the
    capture has no GNSS truth (every row would be 0.0 and tie anyway).
    """
    return [column for column in COMPLETE_TRUTHS
            if (column == "true_mAA" and reference) or any(row.get(column) is not None for row in rows)]


def fill_failure_truth(rows: Sequence[dict[str, Any]], reference: bool = False) -> None:
    """0.0 in each truth column the capture has, for every variant whose true quality is missing.

    A variant with no model registered nothing. A model that could not be aligned to the
    truth (too few images, a degenerate or failed fit, an error in the evaluation) is a
    failure too: ``truth_reason`` says so beside why it was not measured. A measured value
    is never replaced, and a row with no model count (its build failed) is left alone.
    """
    for column in truth_sources(rows, reference):
        for row in rows:
            if row.get(column) is not None:
                continue
            if row["status"] == STATUS_NO_MODEL:
                row[column] = 0.0
                add_reason(row, f"{column}: no model, every database image fails every threshold")
            elif has_model(row.get("n_registered")):
                row[column] = 0.0
                add_reason(row, failure_reason(column), "truth_reason")


def record_failure(job: VariantJob, reason: str) -> dict[str, Any]:
    """A ``failed`` row for a variant its executor lost or whose extraction failed, written to its folder."""
    row = empty_variant_row(job)
    row.update({"status": STATUS_FAILED, "features": job.features.name})
    add_reason(row, reason)
    job.folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(job.folder / ROW_NAME, row_document(job, row))
    return row


def execute_variants(plan: VariantPlan, executor: Executor | None = None, on_done: OnDone | None = None,
                     on_stage: VariantStageCallback | None = None) -> Result:
    """Extract once per extraction, build and evaluate every variant, then write the tables (atomically).

    ``on_stage`` (only called with an in-process executor) announces each variant's stages.
    """
    executor = executor if executor is not None else make_executor()
    inline = executor.description == "in-process"
    stage = on_stage if inline else None
    built = extract_all(plan, executor, stage)
    charged: set[Path] = set()
    jobs: list[VariantJob] = []
    failed: dict[str, dict[str, Any]] = {}
    for job in plan.jobs:
        features = built.get(job.features)
        if isinstance(features, str):
            failed[job.label] = record_failure(job, f"extraction: {features}")
            continue
        fresh = features is not None and not features.reused and job.features not in charged
        if fresh:
            charged.add(job.features)
        jobs.append(dataclasses.replace(job, charge_extraction=fresh))
    function = partial(run_variant, on_stage=stage) if stage is not None else run_variant
    outcomes: list[TaskOutcome[dict[str, Any]]] = executor.run(function, jobs, on_done)
    computed: dict[str, dict[str, Any]] = dict(failed)
    for job, outcome in zip(jobs, outcomes, strict=True):
        computed[job.label] = outcome.value if outcome.value is not None else record_failure(
            job, outcome.error or "the variant returned nothing")
    by_label = {**plan.reused, **computed}
    rows = [by_label[label] for label in plan.labels]
    fill_failure_truth(rows, plan.params.reference is not None)
    return write_tables(plan, rows, list(computed), executor.description)


def write_tables(plan: VariantPlan, rows: list[dict[str, Any]], computed: Sequence[str], description: str) -> Result:
    """``sweep.csv`` and ``sweep.json`` of a variant sweep."""
    summary = table_summary(MODE, plan.labels, set(plan.reused), rows, computed, description)
    summary.update(variant_summary(rows))
    status = STATUS_OK if summary["n_confidence"] else STATUS_NO_EVALUABLE
    notes = list(NOTES[1:]) + VARIANT_NOTES
    if plan.params.reference is not None:
        notes.append("true_mAA is the camera-centre mAA against the reference over every database image, at "
                     "fractions of the reference's extent; error_m is the RMSE against it, in its units")
    if not any(row.get("gnss_mAA") is not None for row in rows):
        notes.append("gnss_mAA is null: align's rows carry no consensus CV residuals (cv_residual_m)")
    result = Result("sweep", plan.source.inputs(), plan.parameters(), status, summary, "levels", rows, notes)
    write_text_atomic(plan.output / CSV_NAME, table_csv(rows))
    write_json_atomic(plan.output / JSON_NAME, result.to_dict())
    return result


def variant_summary(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The stage totals the feature-sharing cache is judged by."""
    def total(key: str) -> float:
        return round(sum(float(row.get(key) or 0.0) for row in rows), 3)

    return {"variants": [row["variant"] for row in rows],
            "n_extractions": sum(row.get("features_reused") is False for row in rows),
            "n_distinct_features": len({row.get("features") for row in rows if row.get("features")}),
            "stage_totals_s": {key: total(key) for key in ("extract_s", "copy_s", "match_s", "map_s", "evaluate_s")}}


def sweep_variants(source: VariantInput, params: SweepParameters, settings: VariantSettings, output: Path,
                   force: bool = False, reevaluate: bool = False, executor: Executor | None = None) -> Result:
    """Plan and run a whole variant sweep (the function Python users call)."""
    return execute_variants(plan_variants(source, params, settings, output, force, reevaluate), executor)
