"""``colmap-holdout check``: completeness, internal consistency and external accuracy, per workspace."""

from __future__ import annotations

from dataclasses import astuple
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from colmap_holdout.accuracy.cameras.consensus import OUTLIER_MEANING
from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.gnss import SOURCES
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.points.depth import DEFAULT_DEPTH_EPSILON, DEFAULT_DEPTH_FACTORS
from colmap_holdout.accuracy.points.surface import DEFAULT_RADIUS_M
from colmap_holdout.accuracy.survey_data.orientation import DEFAULT_THRESHOLD_DEG
from colmap_holdout.commands import common
from colmap_holdout.commands.elevation_tables import print_elevation_tables
from colmap_holdout.commands.options import (
    PathType,
    compose,
    consensus_options,
    dask_timeout_option,
    depth_options,
    elevation_options,
    elevation_values,
    gcp_options,
    output_options,
    split_options,
    surface_options,
    survey_options,
)
from colmap_holdout.commands.render import fmt, print_inputs, print_survey_tables, verdict_panel
from colmap_holdout.commands.tolerance import Tolerance
from colmap_holdout.delivery.batch import (
    BatchRow,
    CheckJob,
    Target,
    batch_result,
    expand_workspaces,
    failure_message,
    replace_stale_result,
    reusable_document,
    run_batch,
    verdict_counts,
    worst_verdict,
    write_summary_csv,
)
from colmap_holdout.delivery.check import (
    DEFAULT_MIN_REGISTRATION,
    DEFAULT_TOLERANCE_M,
    GCP_FILE_NAME,
    OUTPUT_NAME,
    CheckParameters,
    check_workspace,
)
from colmap_holdout.delivery.findings.finding import FAIL, PASS, UNVERIFIED
from colmap_holdout.delivery.tolerance import GsdMultiple
from colmap_holdout.errors import BadInputError, CheckFailedError, UnverifiedError
from colmap_holdout.io.output import resolve_output, to_json, write_json_atomic
from colmap_holdout.io.parallel import Executor, make_executor
from colmap_holdout.io.workspace import load_workspace, output_root
from colmap_holdout.meta import CAVEAT
from colmap_holdout.sample import sample_workspace

if TYPE_CHECKING:
    from rich.console import Console

STYLES = {PASS: "green", FAIL: "red", UNVERIFIED: "yellow", "WARNING": "yellow", "ERROR": "red"}
SUMMARY_COLUMNS = (
    ("workspace", "workspace"), ("verdict", "verdict"), ("completeness", "complete"),
    ("internal_consistency", "internal"), ("external_accuracy", "external"), ("points_3d", "3D points"),
    ("registration_rate", "reg."), ("confidence", "conf."), ("cv_rmse_m", "CV m"), ("n_outliers", "outl."),
    ("depth_uncertainty_m", "depth +-m"),
)

#: The options that decide a check's verdicts; ``report`` takes them too.
check_options = compose(
    click.option("--min-registration", "min_registration", type=click.FloatRange(0, 1),
                 default=DEFAULT_MIN_REGISTRATION, show_default=True,
                 help="Completeness fails below this registration rate (scored model / database images)."),
    click.option("--tolerance", "tolerance", type=Tolerance(), metavar="METRES|Ngsd",
                 help=f"External accuracy passes when no image is a consensus outlier and the cross-validation "
                      f"GNSS RMSE (and the GCP RMSE; both as delivered with --model-frame) are within this many "
                      f"metres, or N times the median GSD with Ngsd (3gsd) [default: {DEFAULT_TOLERANCE_M:g}; set "
                      f"it to the delivery's spec]."),
    click.option("--orientation-threshold", "orientation_threshold", type=click.FloatRange(min=0, min_open=True),
                 default=DEFAULT_THRESHOLD_DEG, show_default=True, metavar="DEG",
                 help="An image farther than this from the DJI gimbal record after the robust bias is an "
                      "orientation outlier (a warning, never a verdict)."),
    click.option("--gnss-source", "gnss_source", type=click.Choice(SOURCES),
                 help="Use only this GNSS source (default: pose_priors, then EXIF/XMP, then --gnss FILE)."),
    click.option("--gnss", "gnss_file", type=PathType, help="Text file of positions, as for `align`."),
    click.option("--crs", help="CRS of the --gnss file's x y z, e.g. EPSG:32615."),
    click.option("--gcps", type=PathType,
                 help=f"OpenDroneMap gcp_list.txt (default: an ODM project's or OpenSfM dataset's own "
                      f"{GCP_FILE_NAME}; a COLMAP workspace uses only the files given)."),
    gcp_options,
    elevation_options,
    click.option("--vertical-tolerance", "vertical_tolerance", type=Tolerance(), metavar="METRES|Ngsd",
                 help="The NVA limit of the elevation test: the 3D points' and each product's RMSE at surveyed "
                      "check heights [default: --tolerance]."),
    consensus_options,
    survey_options,
    surface_options,
    depth_options,
    split_options,
)


def check_parameters(min_registration: float, tolerance: float | GsdMultiple | None, gnss_source: str | None,
                     gnss_file: Path | None, crs: str | None, gcps: Path | None, model_frame: str | None,
                     checkpoint_accuracy: tuple[float, float] | None, fraction: float, seed: int,
                     holdout: tuple[str, ...], holdout_list: Path | None, gnss_accuracy: float | None = None,
                     inlier_threshold: float | None = None, reference_surface: Path | None = None,
                     surface_crs: str | None = None, surface_radius: float = DEFAULT_RADIUS_M,
                     depth_factors: tuple[float, ...] = DEFAULT_DEPTH_FACTORS,
                     depth_epsilon: float = DEFAULT_DEPTH_EPSILON, no_depth_profile: bool = False,
                     checkpoints: tuple[str, ...] = (), gcp_height_unit: str | None = None,
                     orientation_threshold: float = DEFAULT_THRESHOLD_DEG,
                     elevation: ElevationOptions | None = None) -> CheckParameters:
    """The parameters the options name."""
    options = ReferenceOptions(gnss_source=gnss_source, gnss_file=gnss_file.absolute() if gnss_file else None,
                               crs=crs, gcps=gcps.absolute() if gcps else None, checkpoints=checkpoints,
                               gcp_height_unit=gcp_height_unit, model_frame=model_frame,
                               checkpoint_accuracy=checkpoint_accuracy, gnss_accuracy_m=gnss_accuracy,
                               inlier_threshold_m=inlier_threshold,
                               reference_surface=reference_surface.absolute() if reference_surface else None,
                               surface_crs=surface_crs, surface_radius_m=surface_radius, depth_factors=depth_factors,
                               depth_epsilon=depth_epsilon, depth_profile=not no_depth_profile,
                               orientation_threshold_deg=orientation_threshold,
                               elevation=elevation or ElevationOptions())
    return CheckParameters(min_registration=min_registration,
                           tolerance_m=tolerance if isinstance(tolerance, float) else DEFAULT_TOLERANCE_M,
                           tolerance_given=tolerance is not None,
                           tolerance_gsd=tolerance.multiple if isinstance(tolerance, GsdMultiple) else None,
                           options=options, fraction=fraction, seed=seed,
                           holdout=common.explicit_holdout(holdout, holdout_list))


def finding_lines(document: dict[str, Any]) -> list[str]:
    """Every finding with its verdict and evidence, then the warnings (rich markup, inputs escaped)."""
    from rich.markup import escape

    lines: list[str] = []
    for finding in document["findings"]:
        style = STYLES.get(finding["verdict"], "white")
        lines.append(f"[bold]{escape(finding['title'])}:[/bold] [{style}]{finding['verdict']}[/{style}] - "
                     f"{escape(finding['headline'])}")
        lines += [f"  {escape(line)}" for line in finding["lines"]]
    warnings = document["summary"]["warnings"]
    if warnings:
        lines += ["", "[bold]warnings:[/bold]"] + [f"  {escape(w)}" for w in warnings]
    return lines


def render_document(console: Console, document: dict[str, Any]) -> None:
    """The survey tables of the external evidence, then the verdict panel: the verdict, the findings, the caveat."""
    from rich.markup import escape

    align_summary = (document.get("align") or {}).get("summary", {})
    print_survey_tables(console, align_summary)
    print_elevation_tables(console, document["summary"])
    print_inputs(console, document["inputs"], document["parameters"], align_summary)
    for note in document["summary"].get("delivery_notes") or []:
        console.print(f"  note: {escape(note)}")
    s = document["summary"]
    title = f"CHECK: {s['verdict']} (tolerance {s.get('tolerance_label') or format(s['tolerance_m'], 'g') + ' m'})"
    verdict_panel(console, title, STYLES[s["verdict"]], [f"[bold]{escape(s['headline'])}[/bold]", ""]
                  + finding_lines(document))


def render_batch(console: Console, rows: list[BatchRow]) -> None:
    """The summary table (worst first), the counts, and the caveat."""
    from rich.markup import escape
    from rich.table import Table

    table = Table(title="check: one row per workspace, worst verdict first", title_justify="left")
    for key, header in SUMMARY_COLUMNS:
        numeric = key in ("registration_rate", "confidence", "cv_rmse_m", "n_outliers", "depth_uncertainty_m")
        table.add_column(header, justify="right" if numeric else "left", overflow="fold",
                         no_wrap=key != "workspace")
    for row in rows:
        data = row.to_dict()
        cells = [escape(fmt(data[key], 3)) for key, _ in SUMMARY_COLUMNS]
        cells[1] = f"[{STYLES[row.verdict]}]{row.verdict}[/{STYLES[row.verdict]}]"
        table.add_row(*cells)
    console.print(table)
    for row in rows:
        if row.error:
            console.print(f"[red]{escape(row.workspace)}: {escape(row.error)}[/red]")
        if row.outliers:
            console.print(f"[red]{escape(row.workspace)}: outlier(s) {escape(', '.join(row.outliers))}: "
                          f"{OUTLIER_MEANING}[/red]")
    counts = ", ".join(f"{n} {verdict}" for verdict, n in verdict_counts(rows).items())
    console.print(f"[bold]batch verdict: {worst_verdict(rows)}[/bold] ({counts})")
    console.print(f"[italic]{CAVEAT}[/italic]")


def raise_for(verdict: str, message: str) -> None:
    """Exit codes by verdict: FAIL (and a broken workspace in a batch) 1, UNVERIFIED 5, PASS 0."""
    if verdict == FAIL:
        raise CheckFailedError(message)
    if verdict == UNVERIFIED:
        raise UnverifiedError(message)


def run_single(target: Target, params: CheckParameters, skip_done: bool, json_target: str | None,
               quiet: bool) -> None:
    """One workspace: errors propagate (exit 2), the full panel, exit by verdict."""
    console = None if quiet else common.console_for(json_target)
    document = reusable_document(target, params) if skip_done else None
    reused = document is not None
    if document is None:
        try:
            workspace = load_workspace(target.workspace, input_path=target.input_path,
                                       database_path=target.database_path, image_path=target.image_path)
            result = common.with_progress(console, lambda progress: check_workspace(workspace, params, progress))
        except Exception as exc:
            replace_stale_result(target, params, failure_message(exc))
            raise
        document = result.to_dict()
        if target.destination is None:
            common.emit(result, None)
        else:
            write_json_atomic(target.destination, document)
    elif json_target == "-":
        click.echo(to_json(document), nl=False)
    if console is not None:
        render_document(console, document)
        if reused:
            console.print(f"reused {target.destination} (--skip-done: parameters and input hashes match)")
        else:
            common.echo_written(console, target.destination, quiet)
    verdict = document["summary"]["verdict"]
    raise_for(verdict, f"check: {verdict} ({document['summary']['headline']})")


def run_many(jobs: list[CheckJob], executor: Executor, summary: Path | None, json_target: str | None,
             quiet: bool) -> None:
    """Many workspaces: a progress bar, the summary table and CSV, exit by the worst verdict."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = common.console_for(json_target)
    columns = (TextColumn("checking workspaces ({task.fields[where]})"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    with Progress(*columns, console=console, transient=True, disable=quiet) as progress:
        task = progress.add_task("check", total=len(jobs), where=executor.description)
        rows = run_batch(jobs, executor, lambda index, outcome: progress.advance(task))
    params = jobs[0].params
    if summary is not None:
        write_summary_csv(summary, rows)
    if json_target == "-":
        common.emit(batch_result(rows, params, [job.target.label for job in jobs], executor.description), None)
    if not quiet:
        render_batch(console, rows)
        if summary is not None:
            console.print(f"wrote {click.format_filename(str(summary))}")
    verdict = worst_verdict(rows)
    counts = ", ".join(f"{n} {v}" for v, n in verdict_counts(rows).items())
    raise_for(verdict, f"check: {verdict} over {len(rows)} workspaces ({counts})")


def targets_from_options(workspaces: tuple[Path, ...], from_file: Path | None, sample: bool,
                         input_path: Path | None, database_path: Path | None, image_path: Path | None,
                         output: Path | None, json_target: str | None, force: bool) -> list[Target]:
    """The workspaces to check and where each one's JSON goes."""
    if sample:
        if workspaces or from_file or input_path:
            raise BadInputError("--sample cannot be combined with WORKSPACE, --from-file or --input_path")
        destination = common.planned_output(Path.cwd() / OUTPUT_NAME, output, json_target, force)
        return [Target(sample_workspace(), destination, None, database_path, image_path)]
    if input_path is not None:
        if workspaces or from_file:
            raise BadInputError("--input_path names one model: it cannot be combined with WORKSPACE or --from-file")
        root = output_root(input_path)
        destination = common.planned_output(root / OUTPUT_NAME, output, json_target, force)
        return [Target(None, destination, input_path, database_path, image_path)]
    paths = expand_workspaces(workspaces, from_file)
    if not paths:
        raise BadInputError("give one or more WORKSPACE folders (or a glob, --from-file, --sample)")
    if len(paths) == 1:
        destination = common.planned_output(paths[0] / OUTPUT_NAME, output, json_target, force)
        return [Target(paths[0], destination, None, database_path, image_path)]
    if output is not None or database_path is not None or image_path is not None:
        raise BadInputError("--output, --database_path and --image_path apply to a single workspace")
    return [Target(path, path / OUTPUT_NAME) for path in paths]


@click.command()
@click.argument("workspaces", nargs=-1, type=PathType)
@click.option("--from-file", "from_file", type=PathType,
              help="File of workspace folders, one per line (# comments; relative to the file's folder).")
@click.option("--sample", is_flag=True, help="Check the sample workspace bundled with the package.")
@click.option("--input_path", "input_path", type=PathType, help="A model folder instead of WORKSPACE (one only).")
@click.option("--database_path", "database_path", type=PathType, help="The database (one workspace only).")
@click.option("--image_path", "image_path", type=PathType, help="The images folder (one workspace only).")
@check_options
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Check this many workspaces at once, in worker processes.")
@click.option("--dask-scheduler", "dask_scheduler", metavar="ADDRESS",
              help="Send the workspaces to this Dask scheduler (tcp://host:8786; needs the dask extra).")
@dask_timeout_option
@click.option("--summary", type=PathType, help="Write the summary table to this CSV file.")
@click.option("--skip-done", "skip_done", is_flag=True,
              help="Reuse a workspace's holdout_check.json when its parameters and input hashes still match.")
@output_options
def check(workspaces: tuple[Path, ...], from_file: Path | None, sample: bool, input_path: Path | None,
          database_path: Path | None, image_path: Path | None, min_registration: float,
          tolerance: float | GsdMultiple | None, orientation_threshold: float,
          gnss_source: str | None, gnss_file: Path | None, crs: str | None, gcps: Path | None,
          checkpoints: tuple[str, ...], gcp_height_unit: str | None, model_frame: str | None,
          checkpoint_accuracy: tuple[float, float] | None, gnss_accuracy: float | None,
          inlier_threshold: float | None, reference_surface: Path | None, surface_crs: str | None,
          surface_radius: float, depth_factors: tuple[float, ...], depth_epsilon: float,
          no_depth_profile: bool, fraction: float,
          seed: int, holdout: tuple[str, ...], holdout_list: Path | None, workers: int, dask_scheduler: str | None,
          dask_timeout: float, summary: Path | None, skip_done: bool, output: Path | None, json_target: str | None,
          force: bool, quiet: bool, **elevation: Any) -> None:
    """Five findings per delivery: completeness, internal consistency, external accuracy, 3D points, products.

    \b
    Completeness        FAIL below --min-registration or when sparse/ holds several models.
    Internal            the hold-out score: no score FAILs; below 1.0 or a failed view is a
                        fragmentation warning; a pass means internally consistent, not accurate.
    External accuracy   FAIL when any camera is a consensus outlier (named, with its
                        residual: the camera or its GNSS tag is wrong); otherwise the
                        cross-validation GNSS RMSE over every inlier (and the GCP RMSE)
                        against --tolerance: PASS within, FAIL beyond, UNVERIFIED with no
                        external reference. With --model-frame: the RMSEs as delivered
                        (no fit) instead. Where the GCPs fix the frame (--model-frame,
                        named --checkpoints, or no camera GNSS): the checkpoints, else the
                        GCP cross-validation; a control outlier FAILs, named.
    3D points           GCP checkpoints, surveyed check heights (--checkpoints FILE) or
                        --reference-surface decide (FAIL beyond the tolerance, else
                        PASS); without them PASS only when the depth profile fixes the
                        depth within --tolerance, else UNVERIFIED (not assessed with
                        --no-depth-profile).
    Products            when the delivery holds a dense cloud or a DSM/DTM, or --product
                        names one: each product's NVA RMSE at the checkpoints against
                        --vertical-tolerance; a product with no checkpoint to test it
                        is UNVERIFIED (--no-products leaves them out).
    Overall             FAIL if any finding fails, else UNVERIFIED if any is unverified, else PASS.

    Writes WORKSPACE/holdout_check.json. Several workspaces (paths, globs, --from-file)
    give a summary table sorted by verdict; a broken workspace is one error row.

    \b
    Examples:
      colmap-holdout check --sample --tolerance 1.0
      colmap-holdout check project/ --gcps project/gcp_list.txt --tolerance 0.05
      colmap-holdout check aligned/ --model-frame ecef --tolerance 0.1
      colmap-holdout check utm/ --model-frame EPSG:32615 --gcps checkpoints.txt --tolerance 0.05
      colmap-holdout check project/ --gcps gcp_list.txt --checkpoints gcp03,gcp07 --tolerance 0.05
      colmap-holdout check project/ --reference-surface lidar.laz --tolerance 0.5
      colmap-holdout check odm_project/ --checkpoints rtk_shots.csv --vertical-tolerance 0.1
      colmap-holdout check 'deliveries/*' --workers 2 --summary summary.csv --skip-done
      colmap-holdout check --from-file list.txt --dask-scheduler tcp://10.0.0.5:8786

    Exit codes: 0 PASS, 1 FAIL, 2 bad input, 5 UNVERIFIED. Several workspaces: the worst
    verdict, where a workspace that could not be checked counts as FAIL (1).
    """
    params = check_parameters(min_registration, tolerance, gnss_source, gnss_file, crs, gcps, model_frame,
                              checkpoint_accuracy, fraction, seed, holdout, holdout_list, gnss_accuracy,
                              inlier_threshold, reference_surface, surface_crs, surface_radius, depth_factors,
                              depth_epsilon, no_depth_profile, checkpoints, gcp_height_unit, orientation_threshold,
                              elevation_values(elevation))
    targets = targets_from_options(workspaces, from_file, sample, input_path, database_path, image_path, output,
                                   json_target, force)
    summary_path = resolve_output(summary, summary, force) if summary is not None else None
    if len(targets) == 1 and dask_scheduler is None and summary_path is None:
        run_single(targets[0], params, skip_done, json_target, quiet)
        return
    if dask_scheduler is not None:  # the workers may run elsewhere: give them absolute paths
        targets = [Target(*(path.absolute() if path is not None else None for path in astuple(t)))
                   for t in targets]
    run_many([CheckJob(t, params, skip_done) for t in targets], make_executor(workers, dask_scheduler, dask_timeout),
             summary_path, json_target, quiet)
