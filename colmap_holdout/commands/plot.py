"""``colmap-holdout plot``: PNG figures of sweep tables (signal against true error)."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console

from colmap_holdout.commands.options import PathType
from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.plot import FIGURES, RANK_FILENAME, draw_variant_ranks, plot_tables
from colmap_holdout.experiments.stats.analysis import DEFAULT_ERROR
from colmap_holdout.experiments.stats.ranking import is_variant_table
from colmap_holdout.experiments.stats.table import load_captures


def prepare_folder(folder: Path, force: bool) -> None:
    """Create the output folder if needed; existing figures are replaced only with ``--force``."""
    if folder.exists() and not folder.is_dir():
        raise BadInputError(f"--output is not a folder: {folder}")
    if not folder.exists():
        if not folder.parent.is_dir():
            raise BadInputError(f"output folder's parent does not exist: {folder.parent}")
        folder.mkdir()
    existing = [name for name in [f.filename for f in FIGURES] + [RANK_FILENAME] if (folder / name).exists()]
    if existing and not force:
        raise BadInputError(f"output exists: {folder / existing[0]} (use --force to replace it)")


@click.command()
@click.argument("tables", nargs=-1, required=True, type=PathType)
@click.option("--output", "-o", "output", type=PathType, required=True,
              help="Folder for the PNG files (created if absent).")
@click.option("--error-column", "error", default=DEFAULT_ERROR, show_default=True, metavar="COL",
              help="The true-error column, drawn on the log x-axis.")
@click.option("--force", is_flag=True, help="Replace figures already in --output.")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
def plot(tables: tuple[Path, ...], output: Path, error: str, force: bool, quiet: bool) -> None:
    """Draw the paper's figures from sweep tables: signal against true error.

    Writes OUTPUT/confidence_vs_error.png (confidence against the true error, log
    x-axis: points flat at 1.0 across a wide error range are the saturation) and
    OUTPUT/rot_err_vs_error.png (the continuous median rotation error against the true
    error, both axes log), one colour per capture. A figure whose column the tables
    lack is skipped; rows with a missing or non-positive value are counted on the
    figure, never silently dropped.

    Variant tables (sweep --mode variants) get OUTPUT/variant_ranks.png instead: each
    signal's rank against the true rank within each capture (1 = best; the truth is
    true_mAA, else gnss_mAA, else error_m), one panel per signal.

    \b
    Examples:
      colmap-holdout plot brighton/sweep.csv temple/sweep.csv -o figures/
      colmap-holdout plot sweep.csv --error-column oos_error_m -o figures/ --force
      colmap-holdout plot sweeps/*_variants/sweep.csv -o figures/
    """
    captures = load_captures(list(tables))
    prepare_folder(output, force)
    if is_variant_table(captures):
        drawn = [draw_variant_ranks(captures, output)]
    else:
        drawn = plot_tables(captures, output, error)
    if not quiet:
        console = Console(highlight=False)
        for figure in drawn:
            note = f", {figure.n_left_out} row(s) not shown" if figure.n_left_out else ""
            console.print(f"wrote {click.format_filename(str(figure.path))} ({figure.n_points} points{note})")
