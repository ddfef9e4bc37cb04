"""``colmap-holdout remap``: map the database again (v2 stability with ``--train-only``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from colmap_holdout.commands.common import explicit_holdout, load_from_options
from colmap_holdout.commands.options import parse_thresholds, split_options, workspace_options
from colmap_holdout.commands.render import fmt, key_value_table, rows_table, verdict_panel
from colmap_holdout.commands.subsample import new_workspace_options
from colmap_holdout.db.copy import check_destination
from colmap_holdout.errors import BadInputError, NoEvaluableViewsError
from colmap_holdout.io.model_files import model_format
from colmap_holdout.io.opensfm import reject_without_database
from colmap_holdout.io.result import STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace
from colmap_holdout.remap.mapping import MAPPERS, colmap_log
from colmap_holdout.remap.stability import OUTPUT_NAME, RemapInput, RemapParameters, plan_images, remap_workspace

IMAGE_COLUMNS = (("name", "image"), ("reregistered", "re-reg."), ("rot_err_deg", "rot°"), ("dir_err_deg", "dir°"),
                 ("centre_residual", "centre res."), ("reason", "note"))


def has_model(workspace: Path | None, input_path: Path | None, sample: bool) -> bool:
    """True when the options name a model to compare with (a degraded copy has none)."""
    if input_path is not None or sample:
        return True
    if workspace is None:
        return False
    return (workspace / "sparse").is_dir() or model_format(workspace) is not None


def remap_input(workspace: Path | None, input_path: Path | None, database_path: Path | None,
                image_path: Path | None, sample: bool) -> RemapInput:
    """The database to map, the model to compare with (if any) and the images (if any)."""
    if database_path is None:
        reject_without_database(workspace, "remap")
    reference: Workspace | None = None
    if has_model(workspace, input_path, sample):
        reference = load_from_options(workspace, input_path, database_path, image_path, sample)
    elif workspace is not None and not workspace.is_dir():
        raise BadInputError(f"workspace not found: {workspace}")
    database = database_path or (reference.database_path if reference else None)
    if database is None and workspace is not None:
        database = workspace / "database.db"
    if database is None:
        raise BadInputError("give a WORKSPACE folder or --database_path")
    if not database.is_file():
        raise BadInputError(f"database not found: {database}")
    images = image_path or (reference.image_path if reference else None)
    if images is None and workspace is not None and (workspace / "images").is_dir():
        images = workspace / "images"
    root = reference.root if reference is not None else workspace
    return RemapInput(database, reference, images, root)


def reading(result: Result) -> tuple[str, str, list[str]]:
    """An honest headline: stable under re-mapping, never 'accurate'."""
    s = result.summary
    lines = [f"re-registered {s['n_reregistered']}/{s['n_mapped_images']} mapped images "
             f"({s['n_models']} model{'s' if s['n_models'] != 1 else ''})"]
    if result.status != STATUS_OK:
        return "NO STABILITY SCORE", "red", lines + result.notes
    if s.get("n_shared") is None:
        return "MAPPED (no model to compare with)", "blue", lines + result.notes
    by_threshold = s["mAA_by_threshold"] or {}
    lines.append(f"v2 confidence (mAA at {', '.join(by_threshold)} deg): {fmt(s['confidence'])} "
                 f"over {s['n_shared']} shared images")
    lines.append(f"median rotation error {fmt(s['median_rot_err_deg'])} deg, "
                 f"median centre residual {fmt(s['median_centre_residual'])} (model units)")
    if "floor_median_rot_err_deg" in s:
        lines.append(f"run-to-run floor: {fmt(s['floor_median_rot_err_deg'])} deg, "
                     f"{fmt(s['floor_median_centre_residual'])} (model units)")
    lines += result.notes
    if s["confidence"] >= 1.0 and s["n_reregistered"] == s["n_mapped_images"]:
        return "STABLE UNDER RE-MAPPING (not a certificate of accuracy)", "green", lines
    return "STABILITY WARNING", "yellow", lines


def render(console: Console, result: Result, output: Path) -> None:
    """Summary, per-image table (when compared), verdict and caveat."""
    s = result.summary
    rows: list[tuple[str, Any]] = [
        ("mapper", s["mapper"]), ("train-only", s["train_only"]),
        ("images mapped / held out", f"{s['n_mapped_images']} / {s['n_held_out']}"),
        ("re-registered", s["n_reregistered"]), ("models", s["n_models"]),
        ("shared with the workspace model", s["n_shared"]),
        ("median / p90 rotation error (deg)", f"{fmt(s['median_rot_err_deg'])} / {fmt(s['p90_rot_err_deg'])}"),
        ("median centre residual (model units)", s["median_centre_residual"]),
        ("confidence (mAA)", s["confidence"]),
    ]
    if "floor_median_rot_err_deg" in s:
        rows += [("floor: median rotation error (deg)", s["floor_median_rot_err_deg"]),
                 ("floor: median centre residual", s["floor_median_centre_residual"])]
    console.print(key_value_table("remap (v2: BA-independent stability)" if s["train_only"] else "remap", rows))
    if s["n_shared"]:
        console.print(rows_table("images", result.rows, IMAGE_COLUMNS))
    headline, style, lines = reading(result)
    verdict_panel(console, headline, style, lines)
    console.print(f"wrote {click.format_filename(str(output))}/ (database.db, sparse/, {OUTPUT_NAME})")


def progress_factory(progress: Progress) -> Callable[[str, int], Callable[[int], None]]:
    """Rich tasks counting registered images, one per mapping run."""
    def start(label: str, total: int) -> Callable[[int], None]:
        task = progress.add_task(f"{label}: registered images", total=total)
        return lambda done: progress.update(task, completed=done)
    return start


@click.command()
@workspace_options
@split_options
@click.option("--mapper", type=click.Choice(MAPPERS), default="incremental", show_default=True,
              help="pycolmap's incremental mapper, or its global (GLOMAP) pipeline.")
@click.option("--threads", "threads", type=int, default=-1, show_default=True, help="Mapper threads (-1: all).")
@click.option("--train-only", "train_only", is_flag=True,
              help="v2: map the retained images only (the split options choose the held-out ones).")
@click.option("--repeat", type=click.IntRange(min=0), default=0, show_default=True,
              help="Also map the full set K times with seeds seed+1..seed+K and report the run-to-run floor.")
@click.option("--thresholds", default="1,3,5", show_default=True, help="mAA thresholds in degrees.")
@click.option("--max-runtime", "max_runtime", type=click.IntRange(min=1), metavar="SECONDS",
              help="Stop each incremental mapping run after this many seconds.")
@click.option("--structure-less-fallback/--no-structure-less-fallback", "structure_less_fallback", default=True,
              show_default=True, help="COLMAP's structure-less registration fallback (slow on corrupted graphs).")
@click.option("--verbose", "-v", is_flag=True, help="Show COLMAP's own log.")
@new_workspace_options
def remap(workspace: Path | None, input_path: Path | None, database_path: Path | None, image_path: Path | None,
          sample: bool, fraction: float, seed: int, holdout: tuple[str, ...], holdout_list: Path | None,
          mapper: str, threads: int, train_only: bool, repeat: int, thresholds: str, max_runtime: int | None,
          structure_less_fallback: bool, verbose: bool, output: Path, force: bool, quiet: bool) -> None:
    """Map the database again into the new workspace OUTPUT (OUTPUT/sparse/N).

    The database is copied first (the input is never opened for writing). When
    WORKSPACE has a model, the new model is Sim3-aligned to it on the shared camera
    centres and compared pose by pose. With --train-only the held-out images of the
    split never reach the mapper: that is v2, the BA-independent stability check.
    --repeat K maps the full set K more times to measure the mapper's own run-to-run
    floor. OUTPUT gets database.db, sparse/N, repeat/K/N and holdout_stability.json.

    \b
    Examples:
      colmap-holdout remap project/ -o project_remap
      colmap-holdout remap project/ --train-only --seed 7 -o project_v2
      colmap-holdout remap project/ --train-only --repeat 2 --threads 2 -o project_v2
      colmap-holdout remap d2_f08/ -o d2_f08_mapped && colmap-holdout score d2_f08_mapped
      colmap-holdout remap d2_f08/ --input_path project/sparse/0 -o d2_vs_nominal

    Exit codes: 0 mapped (and compared), 2 bad input, 3 no model or no alignment.
    Stable under re-mapping means internally consistent, not accurate.
    """
    params = RemapParameters(mapper=mapper, seed=seed, num_threads=threads, train_only=train_only, fraction=fraction,
                             holdout=explicit_holdout(holdout, holdout_list), repeat=repeat,
                             thresholds=parse_thresholds(thresholds), max_runtime_s=max_runtime,
                             structure_less_fallback=structure_less_fallback)
    if max_runtime is not None and mapper != "incremental":
        raise BadInputError("--max-runtime applies to the incremental mapper only")
    source = remap_input(workspace, input_path, database_path, image_path, sample)
    plan = plan_images(source, params)  # every bad input fails here, before any progress display
    check_destination(output, force)
    console = Console(highlight=False)
    with colmap_log(verbose), \
            Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                     console=console, transient=True, disable=quiet) as progress:
        result = remap_workspace(source, output, params, force, progress_factory(progress), plan)
    if not quiet:
        render(console, result, output)
    if result.status != STATUS_OK:
        raise NoEvaluableViewsError(f"remap: {result.notes[0] if result.notes else 'no stability score'}")
