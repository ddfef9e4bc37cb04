"""``colmap-holdout sweep``: one degradation knob over several levels, one table row per level."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from colmap_holdout.commands.common import console_for, emit
from colmap_holdout.commands.options import PathType, dask_timeout_option, parse_thresholds
from colmap_holdout.commands.render import fmt, rows_table
from colmap_holdout.errors import BadInputError, NoEvaluableViewsError
from colmap_holdout.experiments.error_reference import error_label
from colmap_holdout.experiments.sweep import (
    CSV_NAME,
    DEFAULT_CORRUPTION_MAX_RUNTIME_S,
    JSON_NAME,
    MODES,
    SweepParameters,
    execute_sweep,
    parse_levels,
    plan_sweep,
    resolve_input,
)
from colmap_holdout.experiments.true_quality import DEFAULT_TRUTH_THRESHOLDS
from colmap_holdout.experiments.variant_sweep import (
    VariantSettings,
    execute_variants,
    plan_variants,
    resolve_variant_input,
)
from colmap_holdout.experiments.variants import DEFAULT_VARIANTS, load_variants
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED
from colmap_holdout.io.parallel import TaskOutcome, make_executor
from colmap_holdout.io.result import STATUS_OK, Result

VARIANT_COLUMNS = (("variant", "variant"), ("status", "status"), ("n_registered", "reg."),
                   ("registration_rate", "reg. rate"), ("confidence", "conf."), ("median_rot_err_deg", "med rot°"),
                   ("true_mAA", "true mAA"), ("gnss_mAA", "GNSS mAA"), ("error_m", "error"),
                   ("extract_s", "extract s"), ("match_s", "match s"), ("map_s", "map s"), ("evaluate_s", "eval s"))
STAGES = ("extract", "copy", "match", "map", "evaluate")
LEVEL_COLUMNS = (("level", "level"), ("status", "status"), ("n_models", "models"), ("n_registered", "reg."),
                 ("confidence", "conf."), ("mAA_fine", "fine mAA"), ("median_rot_err_deg", "med rot°"),
                 ("error_m", "error"), ("oos_error_m", "oos error"), ("reproj_error_px", "reproj px"),
                 ("ba_cov_median_pos_std_rel", "BA std/ext"), ("mean_track_length", "track len"))

#: The level table is wide; it is drawn at least this wide even on a narrow terminal.
TABLE_WIDTH = 130


def render(console: Console, result: Result, output: Path) -> None:
    """The table of levels and the ranges that show (or not) the saturation."""
    s = result.summary
    variants = s["mode"] == "variants"
    rows_are = "variants" if variants else "levels"
    title = f"sweep {s['mode']} of {s['capture']} ({s['n_ok']}/{s['n_levels']} {rows_are} ok, " \
            f"{len(s['reused'])} reused)"
    wide = Console(file=console.file, width=max(console.width, TABLE_WIDTH + (20 if variants else 0)),
                   highlight=False)
    wide.print(rows_table(title, result.rows, VARIANT_COLUMNS if variants else LEVEL_COLUMNS))
    for row in result.rows:
        if row["reason"]:
            name = f"variant {row['variant']}" if variants else f"level {fmt(row['level'])}"
            console.print(f"[bold yellow]{name}:[/bold yellow] {row['reason']}")
    if variants:
        totals = s["stage_totals_s"]
        console.print(f"{s['n_extractions']} extraction(s) for {len(s['variants'])} variants; stage totals: "
                      + ", ".join(f"{key[:-2]} {fmt(value, 4)} s" for key, value in totals.items()))
    low_high = s["confidence_range"]
    errors = s["error_range_m"]
    console.print(f"confidence {fmt(low_high[0]) if low_high else '-'}..{fmt(low_high[1]) if low_high else '-'} "
                  f"({s['n_confidence_1']}/{s['n_confidence']} levels at 1.0); {error_label(s.get('error_against'))} "
                  f"{fmt(errors[0]) if errors else '-'}..{fmt(errors[1]) if errors else '-'} "
                  f"(swing {fmt(s['error_swing'], 3)}x)")
    for note in result.notes:
        console.print(f"[italic]{note}[/italic]")
    console.print(f"wrote {click.format_filename(str(output / CSV_NAME))} and {JSON_NAME}")


@click.command()
@click.argument("workspace", required=False, type=PathType)
@click.option("--input_path", "input_path", type=PathType,
              help="The model to re-score (fraction/tau/seeds), instead of WORKSPACE/sparse.")
@click.option("--database_path", "database_path", type=PathType,
              help="The COLMAP database (default: WORKSPACE/database.db). It is only read.")
@click.option("--image_path", "image_path", type=PathType,
              help="The images folder (default: WORKSPACE/images if present).")
@click.option("--mode", type=click.Choice(MODES), required=True,
              help="sparsity and corruption map a degraded database; fraction, tau and seeds re-score the model; "
                   "variants rebuilds the capture from its images under each pipeline variant.")
@click.option("--variants", "variants_file", type=PathType, metavar="FILE",
              help="--mode variants: a TOML or JSON file with a list 'variants' (name and pycolmap option keys). "
                   f"Default: the five of SPEC ({', '.join(v.name for v in DEFAULT_VARIANTS)}).")
@click.option("--truth-thresholds", "truth_thresholds", metavar="LIST",
              default=",".join(f"{t:g}" for t in DEFAULT_TRUTH_THRESHOLDS), show_default=True,
              help="--mode variants: metres of gnss_mAA (over every database image, from the consensus CV "
                   "residuals).")
@click.option("--max-image-size", "max_image_size", type=click.IntRange(min=16), metavar="PX",
              help="--mode variants: largest image side for extraction (default: the workspace's largest camera; "
                   "3200 without a database).")
@click.option("--extraction-threads", "extraction_threads", type=int, default=1, show_default=True,
              help="--mode variants: feature extraction threads (-1: all cores). With more than one, COLMAP "
                   "numbers the images in the order they finish, so the maps vary from run to run.")
@click.option("--matching-threads", "matching_threads", type=int, default=-1, show_default=True,
              help="--mode variants: matching threads (-1: all cores; the matches do not depend on it).")
@click.option("--reevaluate", is_flag=True,
              help="--mode variants: re-score and re-align every kept model (built with the same options) "
                   "without mapping again; the evaluation options may differ from the folder's.")
@click.option("--levels", metavar="LIST",
              help="Comma-separated levels (a..b ranges for sparsity/tau/seeds). Default: the paper's "
                   "(sparsity 1..6; corruption 0,0.2,0.5,0.8; fraction 0.05,0.1,0.2,0.3,0.5; tau 2,3,5; seeds 0..9).")
@click.option("--output", "-o", "output", type=PathType, required=True,
              help="The sweep folder (levels/<level>/, sweep.csv, sweep.json). Rerunning resumes it.")
@click.option("--reference", type=PathType,
              help="A ground-truth COLMAP model: error_m becomes its camera-centre RMSE instead of GNSS "
                   "(--mode variants: also true_mAA over every database image).")
@click.option("--fraction", type=click.FloatRange(0, 1, min_open=True, max_open=True), default=DEFAULT_FRACTION,
              show_default=True, help="Share of registered images held out (fixed unless --mode fraction).")
@click.option("--seed", type=int, default=DEFAULT_SEED, show_default=True,
              help="Seed of the split, RANSAC and the mapper (fixed unless --mode seeds).")
@click.option("--tau", type=click.IntRange(min=1), default=2, show_default=True,
              help="Retained images a trusted point needs (fixed unless --mode tau).")
@click.option("--corrupt-seed", "corrupt_seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the corrupted-pair choice (--mode corruption).")
@click.option("--max-runtime", "max_runtime", type=click.FloatRange(min=1), metavar="SECONDS",
              help=f"Stop each mapping run after this long (default: {DEFAULT_CORRUPTION_MAX_RUNTIME_S:g} s for "
                   "corruption levels, none for sparsity).")
@click.option("--structure-less-fallback/--no-structure-less-fallback", "structure_less_fallback", default=None,
              help="COLMAP's structure-less registration fallback (default: on for sparsity, off for corruption).")
@click.option("--capture", metavar="NAME", help="The capture's name in the table (default: the workspace folder).")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Levels computed in parallel, in local processes.")
@click.option("--dask-scheduler", "dask_scheduler", metavar="ADDRESS",
              help="Compute the levels on this Dask cluster (needs the dask extra and a shared file system).")
@dask_timeout_option
@click.option("--threads", type=int, default=1, show_default=True,
              help="Mapper and scoring threads per level (-1: all cores). More than one thread makes the "
                   "mapper's result vary from run to run; use --workers to use more cores reproducibly.")
@click.option("--json", "json_target", type=click.Choice(["-"]), help="'--json -' also prints sweep.json to stdout.")
@click.option("--force", is_flag=True,
              help="Recompute every level of an existing sweep folder, or use a non-empty one.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
@click.option("--verbose", "-v", is_flag=True, help="Show COLMAP's own log.")
def sweep(workspace: Path | None, input_path: Path | None, database_path: Path | None, image_path: Path | None,
          mode: str, levels: str | None, output: Path, reference: Path | None, fraction: float, seed: int, tau: int,
          corrupt_seed: int, max_runtime: float | None, structure_less_fallback: bool | None, capture: str | None,
          workers: int, dask_scheduler: str | None, dask_timeout: float, threads: int, json_target: str | None,
          force: bool, quiet: bool, verbose: bool, variants_file: Path | None = None,
          truth_thresholds: str = "1,2,5,10", max_image_size: int | None = None, extraction_threads: int = 1,
          matching_threads: int = -1, reevaluate: bool = False) -> None:
    """Sweep one degradation knob: degrade (or re-score), map, score, align; one row per level.

    sparsity keeps every k-th image of the database (subsample) and maps it again;
    corruption shuffles a fraction f of the verified pairs' inliers (corrupt) and maps it
    again; fraction, tau and seeds re-score the workspace's own model with that hold-out
    parameter. Every level gets the hold-out score, the error (against the camera GNSS
    from the database's pose priors or the images; the true error only against a
    ground-truth --reference), and the competing internal
    proxies (reprojection error, BA-covariance position std, registered images, mean
    track length). A level that fails to map or has nothing evaluable is a row of nulls
    with its reason. Each finished level writes OUTPUT/levels/<level>/row.json; running
    the same command again skips those levels. The table goes to OUTPUT/sweep.csv and
    OUTPUT/sweep.json.

    \b
    Examples:
      colmap-holdout sweep project/ --mode sparsity -o sweeps/d1
      colmap-holdout sweep project/ --mode corruption --levels 0,0.5,0.8 --workers 2 -o sweeps/d2
      colmap-holdout sweep temple/ --mode sparsity --levels 1,3 --reference gt/ -o sweeps/temple
      colmap-holdout sweep project/ --mode seeds --levels 0..9 -o sweeps/seeds
      colmap-holdout sweep temple/ --mode variants --reference gt/ -o sweeps/temple_variants
      colmap-holdout sweep project/ --mode variants --variants grid.toml -o sweeps/variants
      colmap-holdout stats sweeps/d1/sweep.csv && colmap-holdout plot sweeps/d1/sweep.csv -o figs/

    Exit codes: 0 swept, 2 bad input, 3 no level has an evaluable score.
    A flat confidence across levels whose error swings is the paper's saturation.
    """
    if reference is not None and not reference.is_dir():
        raise BadInputError(f"--reference model folder not found: {reference}")
    if mode == "variants":
        settings = VariantSettings(load_variants(variants_file) if variants_file is not None else DEFAULT_VARIANTS,
                                   max_image_size, truth_list(truth_thresholds), extraction_threads,
                                   matching_threads)
        params = SweepParameters(mode=mode, levels=parse_levels(mode, levels), fraction=fraction, seed=seed, tau=tau,
                                 reference=reference, threads=threads, capture=capture)
        executor = make_executor(workers, dask_scheduler, dask_timeout)
        run_variants(resolve_variant_input(workspace, database_path, image_path), params, settings, output,
                     force, reevaluate, executor, json_target, quiet, verbose)
        return
    if variants_file is not None or reevaluate:
        raise BadInputError("--variants and --reevaluate apply to --mode variants only")
    params = SweepParameters(mode=mode, levels=parse_levels(mode, levels), fraction=fraction, seed=seed, tau=tau,
                             corruption_seed=corrupt_seed, reference=reference, max_runtime_s=max_runtime,
                             structure_less_fallback=structure_less_fallback,
                             threads=threads, capture=capture)
    source = resolve_input(mode, workspace, input_path, database_path, image_path)
    executor = make_executor(workers, dask_scheduler, dask_timeout)
    plan = plan_sweep(source, params, output, force, verbose)
    console = console_for(json_target)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, transient=True, disable=quiet) as progress:
        task = progress.add_task(f"sweep {mode}: levels ({executor.description})", total=len(params.levels),
                                 completed=len(plan.reused))

        def done(index: int, outcome: TaskOutcome[Any]) -> None:
            row = outcome.value or {}
            if not quiet:
                progress.console.print(f"level {plan.jobs[index].label}: {row.get('status', 'failed')} "
                                       f"({fmt(row.get('runtime_s'), 3)} s)")
            progress.advance(task)

        result = execute_sweep(plan, executor, done)
    finish(console, result, output, json_target, quiet, "level")


def finish(console: Console, result: Result, output: Path, json_target: str | None, quiet: bool, rows: str) -> None:
    """Print the JSON and the table; exit 3 when no row (level or variant) has an evaluable score."""
    if json_target == "-":
        emit(result, None)
    if not quiet:
        render(console, result, output)
    if result.status != STATUS_OK:
        raise NoEvaluableViewsError(f"sweep: no {rows} of the sweep has an evaluable score (see the reasons in the "
                                    "table)")


def truth_list(text: str) -> tuple[float, ...]:
    """``--truth-thresholds`` as metres (bad input on a bad list)."""
    try:
        return parse_thresholds(text)
    except click.BadParameter as exc:
        raise BadInputError(f"--truth-thresholds: {exc.message}") from None


def run_variants(source: Any, params: SweepParameters, settings: VariantSettings, output: Path, force: bool,
                 reevaluate: bool, executor: Any, json_target: str | None, quiet: bool, verbose: bool) -> None:
    """``--mode variants``: one bar per variant, moving through its stages."""
    plan = plan_variants(source, params, settings, output, force, reevaluate, verbose)
    console = console_for(json_target)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=console, transient=True, disable=quiet) as progress:
        tasks = {job.label: progress.add_task(f"{job.label}: waiting", total=len(STAGES)) for job in plan.jobs}

        def on_stage(label: str, stage: str) -> None:
            progress.update(tasks[label], description=f"{label}: {stage}", completed=STAGES.index(stage))

        def done(index: int, outcome: TaskOutcome[Any]) -> None:
            row = outcome.value or {}
            label = row.get("variant") or "?"
            if label in tasks:
                progress.update(tasks[label], description=f"{label}: {row.get('status', 'failed')}",
                                completed=len(STAGES))
            if not quiet:
                progress.console.print(f"variant {label}: {row.get('status', 'failed')} "
                                       f"({fmt(row.get('runtime_s'), 3)} s)")

        result = execute_variants(plan, executor, done, on_stage)
    finish(console, result, output, json_target, quiet, "variant")
