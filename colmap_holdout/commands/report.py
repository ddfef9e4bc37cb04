"""``colmap-holdout report``: a check as a self-contained HTML page."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console

from colmap_holdout.commands import common
from colmap_holdout.commands.check import check_options, check_parameters
from colmap_holdout.commands.options import PathType, elevation_values, workspace_options
from colmap_holdout.delivery.batch import Target, reusable_document
from colmap_holdout.delivery.check import OUTPUT_NAME as CHECK_NAME
from colmap_holdout.delivery.check import check_workspace
from colmap_holdout.delivery.report.html import OUTPUT_NAME, render_report
from colmap_holdout.delivery.tolerance import GsdMultiple
from colmap_holdout.io.output import resolve_output, write_text_atomic


@click.command()
@workspace_options
@check_options
@click.option("--output", "-o", "output", type=PathType,
              help=f"Write the page here instead of WORKSPACE/{OUTPUT_NAME} (never overwrites without --force).")
@click.option("--force", is_flag=True, help="Replace an existing --output file.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def report(workspace: Path | None, input_path: Path | None, database_path: Path | None, image_path: Path | None,
           sample: bool, min_registration: float, tolerance: float | GsdMultiple | None, orientation_threshold: float,
           gnss_source: str | None, gnss_file: Path | None, crs: str | None, gcps: Path | None,
           checkpoints: tuple[str, ...], gcp_height_unit: str | None, model_frame: str | None,
           checkpoint_accuracy: tuple[float, float] | None, gnss_accuracy: float | None,
           inlier_threshold: float | None, reference_surface: Path | None, surface_crs: str | None,
           surface_radius: float, depth_factors: tuple[float, ...], depth_epsilon: float,
           no_depth_profile: bool, fraction: float, seed: int,
           holdout: tuple[str, ...], holdout_list: Path | None, output: Path | None, force: bool,
           quiet: bool, **elevation: Any) -> None:
    """Write the check of a workspace as one self-contained HTML page.

    The page needs no network and runs no script: CSS and SVG plots are inline. It shows
    the verdict and its four findings beside the caveat, the per-view hold-out errors,
    the camera positions coloured by GNSS residual (in-sample and out-of-sample marked
    apart), and the per-view and per-image tables. A WORKSPACE/holdout_check.json with the
    same parameters and matching input hashes is reused; otherwise the check runs (and
    its JSON is not written). Writes WORKSPACE/holdout_report.html.

    \b
    Examples:
      colmap-holdout report --sample
      colmap-holdout report project/ --tolerance 0.05 --output delivery.html

    Exit codes: 0 written (whatever the verdict: it is on the page), 2 bad input.
    """
    params = check_parameters(min_registration, tolerance, gnss_source, gnss_file, crs, gcps, model_frame,
                              checkpoint_accuracy, fraction, seed, holdout, holdout_list, gnss_accuracy,
                              inlier_threshold, reference_surface, surface_crs, surface_radius, depth_factors,
                              depth_epsilon, no_depth_profile, checkpoints, gcp_height_unit, orientation_threshold,
                              elevation_values(elevation))
    loaded = common.load_from_options(workspace, input_path, database_path, image_path, sample)
    folder = common.output_folder(loaded, sample)
    destination = resolve_output(folder / OUTPUT_NAME, output, force)
    target = Target(loaded.root if input_path is None else None, folder / CHECK_NAME, input_path,
                    loaded.database_path, loaded.image_path)
    document = reusable_document(target, params)
    if document is None:
        document = check_workspace(loaded, params).to_dict()
    write_text_atomic(destination, render_report(document))
    if not quiet:
        console = Console(highlight=False)
        s = document["summary"]
        shown = s.get("tolerance_label") or f"{s['tolerance_m']:g} m"
        console.print(f"check verdict: {s['verdict']} ({s['headline']}); tolerance {shown}")
        console.print(f"wrote {click.format_filename(str(destination))}")
