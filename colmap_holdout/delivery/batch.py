"""Checking many workspaces: expanding the arguments, one job per workspace, a summary sorted by verdict.

A workspace that cannot be checked gives one row with verdict ``ERROR`` and its reason; it
never stops the others. ``skip_done`` reuses a workspace's ``holdout_check.json`` when its
parameters and tool version are the same and its recorded input hashes (sha256 of every
model file, the database and the GNSS/GCP files) still match the files on disk. With a
local executor those reruns are found in this process before any worker starts (hashing
is the whole cost of a reused workspace, and hashlib hashes in parallel threads).
"""

from __future__ import annotations

import csv
import glob
import io
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.elevation.states import CONTROL
from colmap_holdout.delivery.check import GCP_FILE_NAME, CheckParameters, check_workspace, checkpoint_files
from colmap_holdout.delivery.findings.finding import ERROR, FAIL, PASS, UNVERIFIED, VERDICT_ORDER
from colmap_holdout.delivery.hashes import delivery_product_files, input_hashes
from colmap_holdout.errors import BadInputError, HoldoutError, internal_error_message
from colmap_holdout.io.delivered import FORMAT_COLMAP
from colmap_holdout.io.opensfm import locate_delivery
from colmap_holdout.io.output import write_json_atomic, write_text_atomic
from colmap_holdout.io.parallel import Executor, OnDone, TaskOutcome, make_executor
from colmap_holdout.io.result import STATUS_ERROR, Result
from colmap_holdout.io.workspace import discover_models, load_workspace
from colmap_holdout.meta import __version__

#: Joins the outlier names in one CSV cell.
OUTLIER_SEPARATOR = ";"
CSV_COLUMNS = ("workspace", "format", "verdict", "completeness", "internal_consistency", "external_accuracy",
               "points_3d",
               "registration_rate", "n_models", "confidence", "loc_rate", "oos_rmse_m", "gcp_rmse_m",
               "cv_rmse_m", "n_outliers", "outliers", "depth_uncertainty_m", "focal_drift", "tolerance_m", "reused",
               "error", "output", "gcp_reference", "n_checkpoints", "checkpoint_rmse_m", "control_outliers",
               "gsd_median_m", "overlap_ge5_share", "n_weakly_tied", "n_orientation_outliers",
               "elevation_nva_rmse_m", "n_elevation_points", "products_verdict")


@dataclass(frozen=True)
class Target:
    """One workspace to check, and where its ``holdout_check.json`` goes."""

    workspace: Path | None
    destination: Path | None
    input_path: Path | None = None
    database_path: Path | None = None
    image_path: Path | None = None

    @property
    def label(self) -> str:
        """The workspace as the user named it."""
        return str(self.workspace if self.workspace is not None else self.input_path)


@dataclass(frozen=True)
class CheckJob:
    """Everything a worker needs to check one workspace."""

    target: Target
    params: CheckParameters
    skip_done: bool = False


@dataclass(frozen=True)
class BatchRow:
    """One line of the batch summary."""

    workspace: str
    verdict: str
    format: str | None = None  # colmap, opensfm or odm
    completeness: str | None = None
    internal_consistency: str | None = None
    external_accuracy: str | None = None
    points_3d: str | None = None
    registration_rate: float | None = None
    n_models: int | None = None
    confidence: float | None = None
    loc_rate: float | None = None
    oos_rmse_m: float | None = None
    gcp_rmse_m: float | None = None
    cv_rmse_m: float | None = None
    n_outliers: int | None = None
    outliers: tuple[str, ...] = ()
    depth_uncertainty_m: float | None = None
    focal_drift: float | None = None
    tolerance_m: float | None = None
    reused: bool = False
    error: str | None = None
    output: str | None = None
    gcp_reference: str | None = None
    n_checkpoints: int | None = None
    checkpoint_rmse_m: float | None = None
    control_outliers: tuple[str, ...] = ()
    gsd_median_m: float | None = None
    overlap_ge5_share: float | None = None
    n_weakly_tied: int | None = None
    n_orientation_outliers: int | None = None
    elevation_nva_rmse_m: float | None = None  # the worst surface's NVA RMSE
    n_elevation_points: int | None = None  # distinct checkpoints on the surfaces (control points left out)
    products_verdict: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (CSV and JSON rows)."""
        return asdict(self)


def read_list_file(path: Path) -> list[str]:
    """Workspace paths from ``--from-file``: one per line, ``#`` comments, relative to the file's folder."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read --from-file {path}: {exc}") from exc
    entries = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if line:
            entries.append(line if Path(line).is_absolute() else str(path.parent / line))
    if not entries:
        raise BadInputError(f"--from-file {path} names no workspace")
    return entries


def expand_workspaces(arguments: Sequence[str | Path], from_file: Path | None = None) -> list[Path]:
    """Workspaces from paths, glob patterns and a list file, each once, in the order given.

    A pattern that matches nothing is kept as a path, so that it becomes a clear
    "not found" row rather than silently disappearing.
    """
    entries = [str(a) for a in arguments] + (read_list_file(from_file) if from_file is not None else [])
    expanded: list[Path] = []
    seen: set[Path] = set()
    for entry in entries:
        matches = sorted(glob.glob(entry)) if glob.has_magic(entry) else []
        for path in [Path(m) for m in matches] or [Path(entry)]:
            key = path.resolve()
            if key not in seen:
                seen.add(key)
                expanded.append(path)
    return expanded


def target_hashes(target: Target, params: CheckParameters) -> dict[str, str]:
    """The input hashes of a workspace on disk, found the way :func:`load_workspace` finds its files."""
    layout = locate_delivery(target.workspace, target.input_path)
    elevation = params.options.elevation
    if layout is not None:
        gcps = params.options.gcps if params.options.gcps is not None else layout.root / GCP_FILE_NAME
        products = delivery_product_files(layout.root, True, elevation.products, elevation.no_products)
        return input_hashes([], None, [*layout.files(), params.options.gnss_file, gcps,
                                       params.options.reference_surface, *checkpoint_files(params), *products])
    root, folders = discover_models(target.workspace, target.input_path)
    database = target.database_path
    if database is None and target.workspace is not None and (target.workspace / "database.db").is_file():
        database = target.workspace / "database.db"
    gcps = params.options.gcps if params.options.gcps is not None else root / GCP_FILE_NAME
    products = delivery_product_files(root, False, elevation.products, elevation.no_products)
    return input_hashes([folder for _, folder in folders], database,
                        [params.options.gnss_file, gcps, params.options.reference_surface, *checkpoint_files(params),
                         *products])


def reusable_document(target: Target, params: CheckParameters) -> dict[str, Any] | None:
    """The workspace's previous check, if its parameters, version and input hashes still match."""
    if target.destination is None or not target.destination.is_file():
        return None
    try:
        document = json.loads(target.destination.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(document, dict) or document.get("command") != "check":
        return None
    if document.get("tool", {}).get("version") != __version__ or document.get("parameters") != params.to_dict():
        return None
    recorded = document.get("summary", {}).get("input_hashes")
    if not recorded or recorded != target_hashes(target, params):
        return None
    return document


def elevation_columns(s: dict[str, Any]) -> dict[str, Any]:
    """The elevation test's columns: the worst surface's NVA RMSE, the distinct checkpoints, the Products verdict.

    Control points (state ``control``) test nothing and are not counted; without an
    elevation test the count is empty.
    """
    rmse = [entry["nva"]["rmse_m"] for entry in s.get("elevation") or [] if entry["nva"]["rmse_m"] is not None]
    points = s.get("elevation_points")
    names = {row["name"] for row in points or [] if row["state"] != CONTROL}
    return {"elevation_nva_rmse_m": max(rmse, default=None),
            "n_elevation_points": len(names) if points is not None else None,
            "products_verdict": s.get("products_verdict")}


def row_from_document(label: str, document: dict[str, Any], output: Path | None, reused: bool) -> BatchRow:
    """A summary row from a check document."""
    s = document["summary"]
    findings = s["findings"]
    return BatchRow(workspace=label, verdict=s["verdict"], format=document.get("inputs", {}).get("format"),
                    completeness=findings.get("completeness"),
                    internal_consistency=findings.get("internal_consistency"),
                    external_accuracy=findings.get("external_accuracy"), points_3d=findings.get("points_3d"),
                    registration_rate=s["registration_rate"],
                    n_models=s["n_models"], confidence=s["confidence"], loc_rate=s["loc_rate"],
                    oos_rmse_m=s["oos_rmse_m"], gcp_rmse_m=s["gcp_rmse_m"], cv_rmse_m=s.get("cv_rmse_m"),
                    n_outliers=s.get("n_outliers"), outliers=tuple(s.get("outliers") or ()),
                    depth_uncertainty_m=s.get("depth_uncertainty_m"), focal_drift=s.get("focal_drift"),
                    tolerance_m=s["tolerance_m"],
                    reused=reused, output=str(output) if output is not None else None,
                    gcp_reference=s.get("gcp_reference"), n_checkpoints=s.get("n_checkpoints"),
                    checkpoint_rmse_m=s.get("checkpoint_rmse_m"),
                    control_outliers=tuple(s.get("control_outliers") or ()),
                    **{key: s.get(key) for key in ("gsd_median_m", "overlap_ge5_share", "n_weakly_tied",
                                                   "n_orientation_outliers")},
                    **elevation_columns(s))


def check_target(target: Target, params: CheckParameters) -> Result:
    """Load and check one workspace (errors propagate)."""
    workspace = load_workspace(target.workspace, input_path=target.input_path, database_path=target.database_path,
                               image_path=target.image_path)
    return check_workspace(workspace, params)


def run_check_job(job: CheckJob) -> BatchRow:
    """A worker's job: reuse or check one workspace, write its JSON, return its row; errors become rows."""
    target = job.target
    try:
        if job.skip_done:
            previous = reusable_document(target, job.params)
            if previous is not None:
                return row_from_document(target.label, previous, target.destination, reused=True)
        document = check_target(target, job.params).to_dict()
        if target.destination is not None:
            write_json_atomic(target.destination, document)
        return row_from_document(target.label, document, target.destination, reused=False)
    except Exception as exc:  # noqa: BLE001 - a broken workspace is a row, never a stopped batch
        return failed_row(target, job.params, failure_message(exc))


def failed_row(target: Target, params: CheckParameters, message: str) -> BatchRow:
    """The row of a workspace that could not be checked (its stale result is replaced)."""
    replace_stale_result(target, params, message)
    return error_row(target.label, message, target_format(target))


def failure_message(exc: Exception) -> str:
    """A failed check as one line: the user's error as it is, anything else as internal."""
    return str(exc) if isinstance(exc, HoldoutError) else internal_error_message(exc)


def replace_stale_result(target: Target, params: CheckParameters, message: str) -> None:
    """Replace an earlier run's result at the destination by an ERROR record.

    A stale PASS must never outlive a check that failed. No file is created where there
    was none, so bad input still leaves no output.
    """
    if target.destination is not None and target.destination.exists():
        record = Result("check", {"workspace": target.label}, params.to_dict(), STATUS_ERROR,
                        {"verdict": ERROR, "error": message}, "findings", [], [message])
        write_json_atomic(target.destination, record.to_dict())


def target_format(target: Target) -> str | None:
    """``colmap``, ``opensfm`` or ``odm`` as the files on disk say; None when they cannot tell."""
    try:
        layout = locate_delivery(target.workspace, target.input_path)
    except HoldoutError:
        return None
    return layout.format if layout is not None else FORMAT_COLMAP


def error_row(label: str, message: str, format: str | None = None) -> BatchRow:
    """The one row of a workspace that could not be checked."""
    return BatchRow(workspace=label, verdict=ERROR, format=format, error=message.replace("\n", " "))


def row_of(job: CheckJob, outcome: TaskOutcome[BatchRow]) -> BatchRow:
    """The row of a finished job; a job lost by its executor is an error row."""
    if outcome.value is not None:
        return outcome.value
    return error_row(job.target.label, outcome.error or "the job returned nothing", target_format(job.target))


def screen_done(jobs: Sequence[CheckJob], threads: int) -> dict[int, BatchRow | None]:
    """For each ``skip_done`` job, by index: its reused row, or None when its previous check is stale.

    A job whose reuse check raises is left out: its worker then reports the error as its
    row, exactly as without screening. The inputs are hashed by ``threads`` threads at once
    (hashlib releases the GIL), so a rerun needs no process pool at all.
    """
    from concurrent.futures import ThreadPoolExecutor

    def screen(index: int) -> tuple[int, BatchRow | None] | None:
        target = jobs[index].target
        try:
            previous = reusable_document(target, jobs[index].params)
        except Exception:  # noqa: BLE001 - the worker reports it
            return None
        if previous is None:
            return index, None
        return index, row_from_document(target.label, previous, target.destination, reused=True)

    candidates = [index for index, job in enumerate(jobs) if job.skip_done]
    if not candidates:
        return {}
    with ThreadPoolExecutor(max_workers=max(1, threads), thread_name_prefix="skip-done") as pool:
        return dict(answer for answer in pool.map(screen, candidates) if answer is not None)


def run_batch(jobs: Sequence[CheckJob], executor: Executor | None = None,
              on_done: OnDone | None = None) -> list[BatchRow]:
    """Run every job (in-process by default) and return the rows sorted by verdict (worst first).

    With a local executor the ``skip_done`` jobs are screened here first (:func:`screen_done`);
    only the workspaces to check go to the executor. A remote (Dask) executor screens on its workers.
    """
    executor = executor if executor is not None else make_executor()
    screened = screen_done(jobs, executor.local_cores) if executor.local_cores else {}
    rows: dict[int, BatchRow] = {}
    for index, reused in screened.items():
        if reused is not None:
            rows[index] = reused
            if on_done is not None:
                on_done(index, TaskOutcome(index, reused))
    pending = [index for index in range(len(jobs)) if index not in rows]
    remaining = [replace(jobs[index], skip_done=False) if index in screened else jobs[index] for index in pending]

    def forward(position: int, outcome: TaskOutcome[Any]) -> None:
        if on_done is not None:
            on_done(pending[position], outcome)

    outcomes = executor.run(run_check_job, remaining, forward) if remaining else []
    for index, job, outcome in zip(pending, remaining, outcomes, strict=True):
        rows[index] = row_of(job, outcome)
    return sort_rows([rows[index] for index in range(len(jobs))])


def sort_rows(rows: Sequence[BatchRow]) -> list[BatchRow]:
    """Worst verdict first (ERROR, FAIL, UNVERIFIED, PASS), then by workspace."""
    return sorted(rows, key=lambda row: (VERDICT_ORDER.index(row.verdict), row.workspace))


def worst_verdict(rows: Sequence[BatchRow]) -> str:
    """The batch's verdict: FAIL if any row fails or errs, else UNVERIFIED if any is, else PASS."""
    verdicts = {row.verdict for row in rows}
    if verdicts & {FAIL, ERROR}:
        return FAIL
    if UNVERIFIED in verdicts:
        return UNVERIFIED
    return PASS


def verdict_counts(rows: Sequence[BatchRow]) -> dict[str, int]:
    """How many rows have each verdict, worst first, zeros left out."""
    return {v: n for v in VERDICT_ORDER if (n := sum(row.verdict == v for row in rows))}


def csv_cell(value: Any) -> Any:
    """A CSV cell: None empty, a list of names joined by ``;`` (worst first, as in the JSON)."""
    if value is None:
        return ""
    if isinstance(value, (list, tuple)):
        return OUTLIER_SEPARATOR.join(str(item) for item in value)
    return value


def summary_csv(rows: Sequence[BatchRow]) -> str:
    """The summary table as CSV text."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: csv_cell(value) for key, value in row.to_dict().items()})
    return buffer.getvalue()


def write_summary_csv(path: Path, rows: Sequence[BatchRow]) -> None:
    """Write the summary CSV atomically."""
    write_text_atomic(path, summary_csv(rows))


def batch_result(rows: Sequence[BatchRow], params: CheckParameters, workspaces: Sequence[str],
                 description: str) -> Result:
    """The batch as one document (``--json -``): the verdict counts and one row per workspace."""
    summary = {"verdict": worst_verdict(rows), "counts": verdict_counts(rows), "n_workspaces": len(rows),
               "executor": description}
    status = STATUS_ERROR if any(row.verdict == ERROR for row in rows) else "ok"
    return Result("check", {"workspaces": list(workspaces)}, params.to_dict(), status, summary, "workspaces",
                  [row.to_dict() for row in rows])
