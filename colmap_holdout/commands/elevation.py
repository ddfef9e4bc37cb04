"""``colmap-holdout elevation``: delivered products alone at surveyed check heights (no SfM model)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from colmap_holdout.commands import common
from colmap_holdout.commands.elevation_tables import print_elevation_tables
from colmap_holdout.commands.options import (
    PathType,
    checkpoint_accuracy_value,
    checkpoints_value,
    elevation_options,
    elevation_values,
    output_options,
)
from colmap_holdout.commands.render import verdict_panel
from colmap_holdout.commands.tolerance import Tolerance
from colmap_holdout.delivery.elevation import (
    OUTPUT_NAME,
    REPORT_NAME,
    ElevationParameters,
    control_report,
    elevation_products,
)
from colmap_holdout.delivery.findings.finding import FAIL, PASS, UNVERIFIED
from colmap_holdout.delivery.tolerance import GsdMultiple
from colmap_holdout.errors import BadInputError, CheckFailedError, UnverifiedError
from colmap_holdout.io.output import write_text_atomic

STYLES = {PASS: "green", FAIL: "red", UNVERIFIED: "yellow"}


@click.command()
@click.argument("product_files", nargs=-1, type=PathType)
@click.option("--checkpoints", "checkpoints", metavar="FILE", multiple=True, callback=checkpoints_value,
              help="Surveyed check heights (repeatable): a survey point file (name, easting, northing, height[, "
                   "code]) or a gcp_list.txt, whose coordinates alone are used.")
@click.option("--vertical-tolerance", "vertical_tolerance", type=Tolerance(), metavar="METRES",
              help="The NVA limit: each product's RMSE at the checkpoints (required; there is no GSD here).")
@click.option("--gcp-height-unit", "gcp_height_unit", type=click.Choice(["m", "ft", "us-ft"]),
              help="Unit of the checkpoint heights [default: the CRS's vertical unit].")
@click.option("--checkpoint-accuracy", "checkpoint_accuracy", metavar="H,V", callback=checkpoint_accuracy_value,
              help="Survey RMSE (m) of the checkpoints themselves: adds product_rmse_m = sqrt(rmse^2 + V^2).")
@elevation_options
@output_options
def elevation(product_files: tuple[Path, ...], checkpoints: tuple[str, ...],
              vertical_tolerance: float | GsdMultiple | None, gcp_height_unit: str | None,
              checkpoint_accuracy: tuple[float, float] | None, output: Path | None, json_target: str | None,
              force: bool, quiet: bool, **flags: Any) -> None:
    """Test delivered products (dense clouds, DSMs) alone at surveyed check heights.

    For a delivery that is its products (Pix4D, Metashape, DJI Terra, lidar): each PRODUCT
    (PLY, LAS/LAZ, an Entwine ept.json, a GeoTIFF DSM/DTM) is tested at the --checkpoints in
    its own CRS: the cloud's Delaunay triangle (on ground class 2 where classified) or the
    grid's bilinear height, against each check height. Each checkpoint gets a state
    (excluded, no_surface with its reason, steep, measured) and each product its NVA/VVA
    figures (ASPRS Edition 2: RMSE, bias, NMAD, p95; the legacy 1.96 x RMSE) and a verdict:
    PASS within --vertical-tolerance with 3 or more measured points, FAIL beyond.

    Writes holdout_elevation.json (or -o) and the control report holdout_elevation.csv
    beside it, one row per checkpoint and product.

    \b
    Examples:
      colmap-holdout elevation dsm.tif --checkpoints rtk_shots.csv --vertical-tolerance 0.1
      colmap-holdout elevation cloud.laz dtm.tif --checkpoints shots.txt --checkpoint-crs EPSG:6347 \\
          --vertical-tolerance 0.05 --exclude cp17

    Exit codes: 0 PASS, 1 FAIL, 2 bad input, 5 UNVERIFIED (the Products rule).
    """
    if vertical_tolerance is None:
        raise BadInputError("elevation needs --vertical-tolerance METRES (the delivery's vertical specification)")
    if isinstance(vertical_tolerance, GsdMultiple):
        raise BadInputError(f"--vertical-tolerance {vertical_tolerance.multiple:g}gsd: elevation has no model, so no "
                            "GSD; give metres")
    options = elevation_values({**flags, "products": (*product_files, *flags["products"]), "vertical_tolerance": None})
    params = ElevationParameters(checkpoints, options.products, vertical_tolerance, options, gcp_height_unit,
                                 checkpoint_accuracy)
    destination = common.planned_output(Path.cwd() / OUTPUT_NAME, output, json_target, force)
    report = destination.with_name(REPORT_NAME) if destination is not None else None
    if report is not None and report.exists() and not force:
        raise BadInputError(f"output exists: {report} (use --force to replace it)")
    result = elevation_products(params)
    common.emit(result, destination)
    if report is not None:
        write_text_atomic(report, control_report(result.rows))
    verdict = result.summary["verdict"]
    if not quiet:
        console = common.console_for(json_target)
        print_elevation_tables(console, result.summary)
        lines = [f"{entry['surface']}: {entry['verdict']} - {entry['verdict_reason']}"
                 for entry in result.summary["elevation"]]
        verdict_panel(console, f"ELEVATION: {verdict} (vertical tolerance {vertical_tolerance:g} m)",
                      STYLES[verdict], lines)
        common.echo_written(console, destination, quiet)
        if report is not None:
            console.print(f"wrote {click.format_filename(str(report))}")
    message = f"elevation: {verdict} (" + "; ".join(
        f"{e['surface']} {e['verdict']}" for e in result.summary["elevation"]) + ")"
    if verdict == FAIL:
        raise CheckFailedError(message)
    if verdict == UNVERIFIED:
        raise UnverifiedError(message)
