"""Sweeps: one degradation knob over several levels, one row of numbers per level (issue 5).

Each level becomes a workspace, a score, an alignment and the competing proxies:

- ``sparsity`` (D1): ``subsample --every k`` of the database, then a fresh map;
- ``corruption`` (D2): ``corrupt --fraction f`` of the database, then a fresh map
  (structure-less fallback off and a time limit by default: corrupted graphs are slow);
- ``fraction``, ``tau``, ``seeds``: the workspace's own model re-scored with that hold-out
  fraction, trust threshold or split seed; the alignment uses the same split, so its
  out-of-sample numbers are for the same held-out images.

The error (``error_m``) is the GNSS RMSE of the in-sample similarity fit (against the camera
GNSS, whose own error it includes: not a true error), or with a ``reference`` model, the
ground truth, the RMSE of the camera-centre errors after a similarity fit to it (reference
units). ``summary.error_against`` says which (:mod:`colmap_holdout.experiments.error_reference`).
A level whose map fails, or that yields nothing evaluable, is a row of nulls with a
``status`` and a ``reason``; it is never dropped.

Each finished level writes ``DIR/levels/<level>/row.json`` atomically (last, after the
level's own score and align documents). A rerun with the same parameters skips every
level whose ``row.json`` exists, except rows of an internal failure, which are retried.
The tables ``DIR/sweep.csv`` and ``DIR/sweep.json`` are rewritten, atomically, at the end.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.reference import PosedImages
from colmap_holdout.accuracy.sim3 import ROBUST_DROP_FRACTION, fit_similarity, robust_refit
from colmap_holdout.durable import fsync_folder, fsync_tree
from colmap_holdout.errors import BadInputError, HoldoutError, internal_error_message
from colmap_holdout.experiments.error_reference import error_against
from colmap_holdout.experiments.proxies import model_proxies
from colmap_holdout.harness.degrade import (
    CORRUPT_RECORD,
    SUBSAMPLE_RECORD,
    Source,
    corrupt_workspace,
    subsample_workspace,
)
from colmap_holdout.holdout.score import ScoreParameters, score_workspace
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED
from colmap_holdout.io.opensfm import reject_without_database
from colmap_holdout.io.output import write_json_atomic, write_text_atomic
from colmap_holdout.io.parallel import Executor, OnDone, TaskOutcome, make_executor
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace, load_workspace, read_model, registered_names
from colmap_holdout.meta import __version__
from colmap_holdout.remap.mapping import colmap_log
from colmap_holdout.remap.stability import RemapInput, RemapParameters, remap_workspace

MODES = ("sparsity", "corruption", "fraction", "tau", "seeds", "variants")
#: Modes that build a degraded database and map it; the others re-score the workspace's model.
MAPPED_MODES = ("sparsity", "corruption")
INTEGER_MODES = ("sparsity", "tau", "seeds")
#: The paper's levels.
DEFAULT_LEVELS: dict[str, tuple[float, ...]] = {
    "sparsity": (1, 2, 3, 4, 5, 6),
    "corruption": (0.0, 0.2, 0.5, 0.8),
    "fraction": (0.05, 0.1, 0.2, 0.3, 0.5),
    "tau": (2, 3, 5),
    "seeds": tuple(range(10)),
    "variants": (),
}
#: Seconds per corrupted mapping run unless told otherwise (a 30-image f = 0.8 map took 8 min with defaults).
DEFAULT_CORRUPTION_MAX_RUNTIME_S = 900.0

ROW_NAME = "row.json"
CSV_NAME = "sweep.csv"
JSON_NAME = "sweep.json"
PLAN_NAME = "sweep_plan.json"
LEVELS_FOLDER = "levels"
SCORE_NAME = "holdout_score.json"
ALIGN_NAME = "holdout_align.json"

STATUS_NO_MODEL = "no_model"
STATUS_NO_ERROR = "no_error"
STATUS_FAILED = "failed"

ROW_COLUMNS = (
    "capture", "mode", "level", "variant", "status", "reason",
    "n_database_images", "n_models", "n_registered", "registration_rate",
    "confidence", "mAA_fine", "median_rot_err_deg", "p90_rot_err_deg", "median_dir_err_deg", "loc_rate",
    "n_held_out", "n_localized", "n_trusted_points",
    "error_source", "error_m", "robust_error_m", "oos_error_m", "n_oos", "error_rel_extent",
    "true_median_rot_err_deg", "true_mAA", "gnss_mAA", "truth_reason",
    "reproj_error_px", "ba_cov_median_pos_std", "ba_cov_median_pos_std_rel", "mean_track_length", "n_points3D",
    "ba_cov_reason", "n_corrupted_pairs",
    "consensus_rmse_m", "cv_rmse_m", "n_outliers", "gnss_sigma_m",
    "workspace",
    "features", "features_reused", "extract_s", "copy_s", "match_s", "map_s", "evaluate_s", "runtime_s",
)
#: Columns that describe the run rather than the result (left out when comparing tables).
RUN_COLUMNS = ("features_reused", "extract_s", "copy_s", "match_s", "map_s", "evaluate_s", "runtime_s")
NOTES = [
    "A sweep turns one knob that drives both the degradation and the error: any correlation "
    "between a signal and error_m over its levels is partly harness-induced.",
    "A row with status other than 'ok' is kept with nulls and its reason: a missing score is a failure, "
    "never a pass.",
]


def level_label(value: float) -> str:
    """A level as a folder name and CSV cell: ``3``, ``0.2``, ``0``."""
    number = float(value)
    return str(int(number)) if number.is_integer() else repr(number)


def parse_levels(mode: str, text: str | None) -> tuple[float, ...]:
    """The levels of ``--levels`` (comma list; ``a..b`` for integer modes), or the paper's defaults."""
    if mode not in MODES:
        raise BadInputError(f"unknown --mode {mode!r} (choose from {', '.join(MODES)})")
    if mode == "variants" and text is not None:
        raise BadInputError("--levels does not apply to --mode variants (give the variants with --variants FILE)")
    if text is None:
        return DEFAULT_LEVELS[mode]
    values: list[float] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            raise BadInputError(f"--levels {text!r}: empty entry")
        values += _parse_part(mode, part)
    if not values:
        raise BadInputError(f"--levels {text!r} names no level")
    labels = [level_label(v) for v in values]
    duplicated = sorted({label for label in labels if labels.count(label) > 1})
    if duplicated:
        raise BadInputError(f"--levels: level {duplicated[0]} is given twice")
    for value in values:
        check_level(mode, value)
    return tuple(values)


def _parse_part(mode: str, part: str) -> list[float]:
    """One ``--levels`` entry: a number, or ``a..b`` (inclusive) in an integer mode."""
    if ".." in part and mode in INTEGER_MODES:
        first, _, last = part.partition("..")
        start, stop = _integer(mode, first), _integer(mode, last)
        if stop < start:
            raise BadInputError(f"--levels: empty range {part!r}")
        return list(range(start, stop + 1))
    if mode in INTEGER_MODES:
        return [_integer(mode, part)]
    try:
        value = float(part)
    except ValueError:
        raise BadInputError(f"--levels: {part!r} is not a number") from None
    if not math.isfinite(value):
        raise BadInputError(f"--levels: {part!r} is not a finite number")
    return [value]


def _integer(mode: str, text: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise BadInputError(f"--levels: {text.strip()!r} is not an integer (--mode {mode} takes integers)") from None


def check_level(mode: str, value: float) -> None:
    """Reject a level the mode cannot use."""
    if mode == "sparsity" and value < 1:
        raise BadInputError(f"--levels: sparsity keeps every k-th image, k must be at least 1, got {value:g}")
    if mode == "corruption" and not 0.0 <= value <= 1.0:
        raise BadInputError(f"--levels: a corruption fraction must be in [0, 1], got {value:g}")
    if mode == "fraction" and not 0.0 < value < 1.0:
        raise BadInputError(f"--levels: a hold-out fraction must be in (0, 1), got {value:g}")
    if mode == "tau" and value < 1:
        raise BadInputError(f"--levels: tau must be at least 1, got {value:g}")
    if mode == "seeds" and value < 0:
        raise BadInputError(f"--levels: a seed must be non-negative, got {value:g}")


@dataclass(frozen=True)
class SweepParameters:
    """Every choice that determines a sweep.

    ``threads`` is not part of a level's identity, but more than one mapper thread makes
    the map vary slightly from run to run (COLMAP's multi-threaded bundle adjustment).
    """

    mode: str
    levels: tuple[float, ...]
    fraction: float = DEFAULT_FRACTION
    seed: int = DEFAULT_SEED
    tau: int = 2
    corruption_seed: int = 0
    reference: Path | None = None
    max_runtime_s: float | None = None
    structure_less_fallback: bool | None = None
    threads: int = 1
    capture: str | None = None

    def __post_init__(self) -> None:
        for value in self.levels:
            check_level(self.mode, value)

    @property
    def fallback(self) -> bool:
        """The structure-less fallback: COLMAP's default (on) for sparsity, off for corruption."""
        return self.structure_less_fallback if self.structure_less_fallback is not None else self.mode != "corruption"

    @property
    def runtime_limit(self) -> float | None:
        """The per-map time limit: the given one, else a default for corruption levels only."""
        if self.max_runtime_s is not None:
            return self.max_runtime_s
        return DEFAULT_CORRUPTION_MAX_RUNTIME_S if self.mode == "corruption" else None

    def score_parameters(self, level: float) -> ScoreParameters:
        """The hold-out score's parameters at one level."""
        return ScoreParameters(fraction=float(level) if self.mode == "fraction" else self.fraction,
                               seed=int(level) if self.mode == "seeds" else self.seed,
                               tau=int(level) if self.mode == "tau" else self.tau)

    def align_parameters(self, level: float) -> AlignParameters:
        """The alignment's parameters at one level: the score's split, so out-of-sample means the same images."""
        score = self.score_parameters(level)
        return AlignParameters(ReferenceOptions(depth_profile=False),  # a sweep records camera figures only
                               fraction=score.fraction, seed=score.seed, reference=self.reference)

    def remap_parameters(self) -> RemapParameters:
        """The mapper's parameters of every mapped level."""
        return RemapParameters(seed=self.seed, num_threads=self.threads, max_runtime_s=self.runtime_limit,
                               structure_less_fallback=self.fallback)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for the JSON ``parameters`` block."""
        data = dataclasses.asdict(self)
        data["levels"] = list(self.levels)
        data["reference"] = str(self.reference) if self.reference is not None else None
        data["structure_less_fallback"] = self.fallback
        data["max_runtime_s"] = self.runtime_limit
        return data

    def identity(self) -> dict[str, Any]:
        """What must match for a finished level to be reused (not the levels list, not the threads)."""
        data = self.to_dict()
        for key in ("levels", "threads"):
            data.pop(key)
        if data["reference"] is not None:
            data["reference"] = str(Path(data["reference"]).resolve())
        return data


@dataclass(frozen=True)
class SweepInput:
    """What is swept: a database (mapped modes) and/or a workspace's model (re-score modes)."""

    root: Path | None
    database: Path | None
    image_path: Path | None = None
    input_path: Path | None = None

    @property
    def name(self) -> str:
        """The capture's default name: the workspace folder's name."""
        base = self.root if self.root is not None else (self.database.parent if self.database else Path("capture"))
        return base.resolve().name

    def inputs(self) -> dict[str, Any]:
        """The JSON ``inputs`` block."""
        return {key: str(value.resolve()) if value is not None else None
                for key, value in (("workspace", self.root), ("database", self.database),
                                   ("image_path", self.image_path), ("input_path", self.input_path))}

    def workspace(self) -> Workspace:
        """The workspace's model (re-score modes)."""
        return load_workspace(self.root, input_path=self.input_path, database_path=self.database,
                              image_path=self.image_path)


def resolve_input(mode: str, workspace: Path | None, input_path: Path | None, database_path: Path | None,
                  image_path: Path | None) -> SweepInput:
    """Check that the input has what the mode needs (a database to degrade, or a model to re-score)."""
    reject_without_database(workspace, "sweep")
    if mode in MAPPED_MODES:
        source = Source.resolve(workspace, database_path)
        images = image_path
        if images is None and workspace is not None and (workspace / "images").is_dir():
            images = workspace / "images"
        return SweepInput(workspace, source.database, images, input_path)
    loaded = load_workspace(workspace, input_path=input_path, database_path=database_path, image_path=image_path)
    return SweepInput(workspace if workspace is not None else loaded.root, loaded.database_path, loaded.image_path,
                      input_path)


@dataclass(frozen=True)
class LevelJob:
    """Everything a worker needs to compute one level."""

    source: SweepInput
    params: SweepParameters
    level: float
    folder: Path
    capture: str
    verbose: bool = False

    @property
    def label(self) -> str:
        """The level's name."""
        return level_label(self.level)


def empty_row(job: LevelJob) -> dict[str, Any]:
    """A row of nulls for one level."""
    row: dict[str, Any] = dict.fromkeys(ROW_COLUMNS)
    row.update({"capture": job.capture, "mode": job.params.mode, "level": job.level, "status": STATUS_OK})
    return row


def add_reason(row: dict[str, Any], reason: str, key: str = "reason") -> None:
    """Append one reason to the row's ``reason`` cell (or to another reason cell, such as ``truth_reason``)."""
    reason = reason.replace("\n", " ")
    row[key] = f"{row[key]}; {reason}" if row.get(key) else reason


def clear_staging(folder: Path) -> None:
    """Remove the staging folders (``.*.partial``, ``.*.old``) an interrupted run left in a level folder."""
    for path in folder.glob(".*"):
        if path.is_dir() and (path.name.endswith(".partial") or path.name.endswith(".old")):
            shutil.rmtree(path, ignore_errors=True)


def clear_partials(folder: Path) -> None:
    """Remove what an interrupted level left: staging folders and the level's earlier outputs."""
    clear_staging(folder)
    for name in ("degraded", "mapped"):
        shutil.rmtree(folder / name, ignore_errors=True)


def map_level(job: LevelJob, row: dict[str, Any]) -> Path | None:
    """Degrade the database and map it: the mapped workspace, or None (the row says why)."""
    assert job.source.database is not None
    source = Source(job.source.database, job.source.root)
    degraded, mapped = job.folder / "degraded", job.folder / "mapped"
    if job.params.mode == "sparsity":
        record = subsample_workspace(source, degraded, int(job.level), force=True)
        row["n_database_images"] = record.summary["n_images_kept"]
        record_name = SUBSAMPLE_RECORD
    else:
        record = corrupt_workspace(source, degraded, float(job.level), job.params.corruption_seed, force=True)
        row["n_corrupted_pairs"] = record.summary["n_chosen"]
        record_name = CORRUPT_RECORD
    shutil.copy2(degraded / record_name, job.folder / record_name)
    started = time.monotonic()
    try:
        remapped = remap_workspace(RemapInput(degraded / "database.db", None, job.source.image_path, degraded),
                                   mapped, job.params.remap_parameters(), force=True)
    except HoldoutError as exc:
        row["status"] = STATUS_NO_MODEL
        add_reason(row, f"mapping: {exc}")
        return None
    finally:
        shutil.rmtree(degraded, ignore_errors=True)  # mapped/ holds its own copy of the database
    limit = job.params.runtime_limit
    if limit is not None and time.monotonic() - started >= limit:
        add_reason(row, f"mapping: stopped at the {limit:g} s time limit (the model may be partial)")
    if row["n_database_images"] is None:
        row["n_database_images"] = remapped.summary["n_database_images"]
    row["workspace"] = str(Path(LEVELS_FOLDER) / job.label / "mapped")
    if remapped.summary["mapped_model"] is None:
        row["status"] = STATUS_NO_MODEL
        add_reason(row, "mapping: the mapper registered no model")
        return None
    return mapped


def score_fields(score: Result) -> dict[str, Any]:
    """The row's hold-out columns from a score result."""
    s = score.summary
    keys = ("confidence", "mAA_fine", "median_rot_err_deg", "p90_rot_err_deg", "median_dir_err_deg", "loc_rate",
            "n_held_out", "n_localized", "n_trusted_points", "n_models", "n_registered", "registration_rate")
    return {key: s.get(key) for key in keys}


def rmse(values: Sequence[float | None]) -> float | None:
    """Root mean square of the present values (None when there are none)."""
    present = [v for v in values if v is not None]
    return float(np.sqrt(np.mean(np.square(present)))) if present else None


def reference_robust_rmse(workspace: Workspace, reference: Path) -> float | None:
    """The reference error after dropping the worst 20% of cameras and refitting (as ``align`` does for GNSS)."""
    truth = read_model(reference)
    common = sorted(set(workspace.registered_names) & set(registered_names(truth)))
    model_centres = PosedImages.of(workspace.reconstruction, common).centres
    truth_centres = PosedImages.of(truth, common).centres
    first = fit_similarity(model_centres, truth_centres, "--reference similarity")
    return robust_refit(model_centres, truth_centres, first, ROBUST_DROP_FRACTION).stats.rmse


def error_fields(align: Result, workspace: Workspace, reference: Path | None) -> dict[str, Any]:
    """The row's error columns: against the reference model (ground truth) if given, else against the camera GNSS.

    The GNSS consensus columns (``consensus_rmse_m`` in-sample, ``cv_rmse_m`` out-of-sample,
    ``n_outliers``, and the GNSS sigma that grades it) come with every row that has a GNSS fit, beside either.
    """
    s = align.summary
    gnss_consensus = {key: s.get(key) for key in ("consensus_rmse_m", "cv_rmse_m", "n_outliers", "gnss_sigma_m")}
    if reference is None:
        return {"error_source": "gnss", "error_m": s.get("rmse_m"), "robust_error_m": s.get("robust_rmse_m"),
                "oos_error_m": s.get("oos_rmse_m"), "n_oos": s.get("n_oos"),
                "error_rel_extent": s.get("rmse_rel_extent"), "true_median_rot_err_deg": None, **gnss_consensus}
    error = rmse([row.get("ref_centre_err") for row in align.rows])
    extent = s.get("ref_extent")
    oos = [row.get("ref_oos_centre_err") for row in align.rows if row.get("ref_oos_centre_err") is not None]
    return {"error_source": "reference", "error_m": error,
            "robust_error_m": reference_robust_rmse(workspace, reference), "oos_error_m": rmse(oos),
            "n_oos": len(oos), "error_rel_extent": error / extent if error is not None and extent else None,
            "true_median_rot_err_deg": s.get("median_rot_err_deg"), **gnss_consensus}


def evaluate_level(workspace: Workspace, job: LevelJob, row: dict[str, Any]) -> None:
    """Score, align and measure the proxies of one level's workspace, into ``row``."""
    evaluate_model(workspace, job.folder, job.params.score_parameters(job.level),
                   job.params.align_parameters(job.level), job.params.threads, row)


def evaluate_model(workspace: Workspace, folder: Path, score_params: ScoreParameters, align_params: AlignParameters,
                   threads: int, row: dict[str, Any]) -> Result | None:
    """Score, align and measure the proxies of a workspace into ``row``; the alignment (None if it failed).

    The score and align documents are written into ``folder``.
    """
    if row["n_database_images"] is None and workspace.database_images is not None:
        row["n_database_images"] = len(workspace.database_images)
    row.update({"n_models": len(workspace.models), "n_registered": workspace.scored.n_registered,
                "registration_rate": workspace.registration_rate})
    try:
        score = score_workspace(workspace, score_params, threads=max(1, threads))
        write_json_atomic(folder / SCORE_NAME, score.to_dict())
        row.update(score_fields(score))
        if score.status != STATUS_OK:
            row["status"] = STATUS_NO_EVALUABLE
            add_reason(row, "score: no held-out view could be evaluated")
    except HoldoutError as exc:
        row["status"] = STATUS_NO_EVALUABLE
        add_reason(row, f"score: {exc}")
    align: Result | None = None
    try:
        align = align_workspace(workspace, align_params)
        write_json_atomic(folder / ALIGN_NAME, align.to_dict())
        row.update(error_fields(align, workspace, align_params.reference))
    except HoldoutError as exc:
        add_reason(row, f"align: {exc}")
    if row["error_m"] is None:
        if row["status"] == STATUS_OK:
            row["status"] = STATUS_NO_ERROR
        if not row["reason"] or "align:" not in row["reason"]:
            add_reason(row, "align: no error (no GNSS fit and no reference)")
    proxies = model_proxies(workspace.reconstruction).to_dict()
    for key in ("reproj_error_px", "ba_cov_median_pos_std", "ba_cov_median_pos_std_rel", "mean_track_length",
                "n_points3D", "ba_cov_reason"):
        row[key] = proxies[key]
    return align


def compute_level(job: LevelJob) -> dict[str, Any]:
    """One level's row (mapping, score, alignment, proxies); an internal error is a ``failed`` row."""
    row = empty_row(job)

    def work() -> None:
        if job.params.mode in MAPPED_MODES:
            mapped = map_level(job, row)
            workspace = load_workspace(mapped) if mapped is not None else None
        else:
            workspace = job.source.workspace()
            row["workspace"] = str(workspace.root)
        if workspace is not None:
            evaluate_level(workspace, job, row)

    return fill_row(row, work)


def fill_row(row: dict[str, Any], work: Callable[[], None]) -> dict[str, Any]:
    """Run ``work`` (which fills ``row``) and time it; any error makes the row ``failed``, never the sweep's."""
    started = time.monotonic()
    try:
        work()
    except HoldoutError as exc:
        row["status"] = STATUS_FAILED
        add_reason(row, str(exc))
    except Exception as exc:  # noqa: BLE001 - one row's failure is its row, never the sweep's
        row["status"] = STATUS_FAILED
        add_reason(row, internal_error_message(exc))
    row["runtime_s"] = round(time.monotonic() - started, 3)
    return row


def row_document(job: LevelJob, row: dict[str, Any]) -> dict[str, Any]:
    """The content of a level's ``row.json``."""
    return {"tool_version": __version__, "level": job.label, "identity": job.params.identity(),
            "inputs": job.source.inputs(), "computed_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "row": row}


def run_level(job: LevelJob) -> dict[str, Any]:
    """A worker's job: compute one level and write its ``row.json`` (atomically, last)."""
    job.folder.mkdir(parents=True, exist_ok=True)
    clear_partials(job.folder)
    with colmap_log(job.verbose):
        row = compute_level(job)
    commit_level(job.folder, row_document(job, row))
    return row


def commit_level(folder: Path, document: dict[str, Any]) -> None:
    """Write a level's ``row.json`` last, once the level folder is durable as a whole (fsynced)."""
    fsync_tree(folder)
    write_json_atomic(folder / ROW_NAME, document)
    fsync_folder(folder.parent)


def read_json_object(path: Path) -> dict[str, Any] | None:
    """A JSON object from a file, or None if it is absent, unreadable or not an object."""
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return document if isinstance(document, dict) else None


def finished_row(path: Path, expected: dict[str, Any]) -> dict[str, Any] | None:
    """The row of a ``row.json`` whose document has every ``expected`` value (never a failed row)."""
    document = read_json_object(path)
    if document is None or any(document.get(key) != value for key, value in expected.items()):
        return None
    row = document.get("row")
    if not isinstance(row, dict) or row.get("status") == STATUS_FAILED:
        return None
    return {key: row.get(key) for key in ROW_COLUMNS}


def reusable_row(job: LevelJob) -> dict[str, Any] | None:
    """The row of a finished level with the same parameters and inputs (never a failed one)."""
    return finished_row(job.folder / ROW_NAME, {"level": job.label, "identity": job.params.identity(),
                                                "inputs": job.source.inputs()})


@dataclass
class SweepPlan:
    """The levels of a sweep: the ones to compute and the ones already done."""

    source: SweepInput
    params: SweepParameters
    output: Path
    jobs: list[LevelJob]
    reused: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def labels(self) -> list[str]:
        """Every level's name, in sweep order."""
        return [level_label(v) for v in self.params.levels]


def plan_document(source: SweepInput, params: SweepParameters) -> dict[str, Any]:
    """The content of ``sweep_plan.json``: what a folder's levels were computed with."""
    return {"tool_version": __version__, "identity": params.identity(), "inputs": source.inputs()}


def prepare_output(output: Path, wanted: dict[str, Any], force: bool) -> None:
    """Create or reuse the sweep folder for the plan document ``wanted``; another sweep there needs ``force``."""
    plan = output / PLAN_NAME
    if output.exists() and not output.is_dir():
        raise BadInputError(f"output exists and is not a folder: {output}")
    if output.is_dir():
        if plan.is_file():
            try:
                previous = json.loads(plan.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                previous = {}
            same = isinstance(previous, dict) and all(previous.get(k) == wanted[k] for k in ("identity", "inputs"))
            if not same and not force:
                raise BadInputError(f"output exists: {output} holds a sweep with other parameters or inputs "
                                    "(use --force to replace it)")
        elif any(output.iterdir()) and not force:
            raise BadInputError(f"output exists: {output} is not an empty folder (use --force to use it)")
        if force:
            shutil.rmtree(output / LEVELS_FOLDER, ignore_errors=True)
            for name in (CSV_NAME, JSON_NAME):
                (output / name).unlink(missing_ok=True)
    else:
        if not output.parent.is_dir():
            raise BadInputError(f"output folder's parent does not exist: {output.parent}")
        output.mkdir()
    (output / LEVELS_FOLDER).mkdir(exist_ok=True)
    write_json_atomic(plan, wanted)
    fsync_folder(output.parent)


def plan_sweep(source: SweepInput, params: SweepParameters, output: Path, force: bool = False,
               verbose: bool = False) -> SweepPlan:
    """Prepare ``output`` and sort the levels into those to compute and those already finished."""
    if params.mode == "variants":
        raise BadInputError("--mode variants is planned by experiments.variant_sweep (sweep_variants)")
    prepare_output(output, plan_document(source, params), force)
    capture = params.capture or source.name
    plan = SweepPlan(source, params, output, [])
    for level in params.levels:
        job = LevelJob(source, params, level, output / LEVELS_FOLDER / level_label(level), capture, verbose)
        previous = reusable_row(job)
        if previous is not None:
            plan.reused[job.label] = previous
        else:
            plan.jobs.append(job)
    return plan


def failed_row(job: LevelJob, error: str | None) -> dict[str, Any]:
    """The row of a level its executor lost (e.g. a worker process that died)."""
    row = empty_row(job)
    row["status"] = STATUS_FAILED
    add_reason(row, error or "the level returned nothing")
    return row


def table_csv(rows: Sequence[dict[str, Any]]) -> str:
    """The sweep table as CSV text (empty cells for nulls)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=ROW_COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: "" if row.get(key) is None else row[key] for key in ROW_COLUMNS})
    return buffer.getvalue()


def range_of(rows: Sequence[dict[str, Any]], key: str) -> list[float] | None:
    """``[min, max]`` of a column over the rows that have it."""
    values = [row[key] for row in rows if row.get(key) is not None]
    return [min(values), max(values)] if values else None


def sweep_summary(plan: SweepPlan, rows: Sequence[dict[str, Any]], computed: Sequence[str],
                  description: str) -> dict[str, Any]:
    """Counts, which levels were reused, and the ranges the paper's saturation finding reads."""
    return table_summary(plan.params.mode, plan.labels, set(plan.reused), rows, computed, description)


def table_summary(mode: str, labels: Sequence[str], reused: set[str], rows: Sequence[dict[str, Any]],
                  computed: Sequence[str], description: str) -> dict[str, Any]:
    """The summary of a sweep table whose rows are named by ``labels`` (levels or variants)."""
    errors = range_of(rows, "error_m")
    confidences = [row["confidence"] for row in rows if row.get("confidence") is not None]
    return {
        "capture": rows[0]["capture"] if rows else None,
        "mode": mode,
        "levels": list(labels),
        "n_levels": len(rows),
        "n_ok": sum(row["status"] == STATUS_OK for row in rows),
        "statuses": {label: row["status"] for label, row in zip(labels, rows, strict=True)},
        "computed": list(computed),
        "reused": [label for label in labels if label in reused],
        "confidence_range": range_of(rows, "confidence"),
        "n_confidence_1": sum(c >= 1.0 for c in confidences),
        "n_confidence": len(confidences),
        "error_range_m": errors,
        "error_against": error_against(rows),
        "error_swing": errors[1] / errors[0] if errors and errors[0] > 0 else None,
        "executor": description,
    }


def execute_sweep(plan: SweepPlan, executor: Executor | None = None, on_done: OnDone | None = None) -> Result:
    """Compute the levels still to do, then write ``sweep.csv`` and ``sweep.json`` (atomically)."""
    executor = executor if executor is not None else make_executor()
    outcomes: list[TaskOutcome[dict[str, Any]]] = executor.run(run_level, plan.jobs, on_done)
    computed: dict[str, dict[str, Any]] = {}
    for job, outcome in zip(plan.jobs, outcomes, strict=True):
        if outcome.value is not None:
            computed[job.label] = outcome.value
        else:
            row = failed_row(job, outcome.error)
            write_json_atomic(job.folder / ROW_NAME, row_document(job, row))
            computed[job.label] = row
    by_label = {**plan.reused, **computed}
    rows = [by_label[label] for label in plan.labels]
    summary = sweep_summary(plan, rows, list(computed), executor.description)
    status = STATUS_OK if summary["n_confidence"] else STATUS_NO_EVALUABLE
    notes = list(NOTES)
    if plan.params.mode == "corruption":
        notes.append(f"corrupted levels were mapped with the structure-less fallback "
                     f"{'on' if plan.params.fallback else 'off'} and at most {plan.params.runtime_limit:g} s per map")
    if plan.params.reference is not None:
        notes.append("error_m is the RMSE of the camera-centre errors against the reference model, in its units")
    result = Result("sweep", plan.source.inputs(), plan.params.to_dict(), status, summary, "levels", rows, notes)
    write_text_atomic(plan.output / CSV_NAME, table_csv(rows))
    write_json_atomic(plan.output / JSON_NAME, result.to_dict())
    return result


def sweep_workspace(source: SweepInput, params: SweepParameters, output: Path, force: bool = False,
                    executor: Executor | None = None,
                    on_done: Callable[[int, TaskOutcome[Any]], None] | None = None) -> Result:
    """Plan and run a whole sweep (the function Python users call)."""
    return execute_sweep(plan_sweep(source, params, output, force), executor, on_done)
