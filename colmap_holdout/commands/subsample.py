"""``colmap-holdout subsample``: D1 sparsity, a pruned copy of the database (every k-th image)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
from rich.console import Console

from colmap_holdout.commands.options import PathType, compose
from colmap_holdout.commands.render import key_value_table
from colmap_holdout.harness.degrade import SUBSAMPLE_RECORD, Source, subsample_workspace
from colmap_holdout.io.result import Result

#: The input of the degradation commands: a workspace folder or a bare database.
degrade_input_options = compose(
    click.argument("workspace", required=False, type=PathType),
    click.option("--database_path", "database_path", type=PathType,
                 help="The COLMAP database to read (default: WORKSPACE/database.db). It is never modified."),
)

#: The output of every command that creates a new workspace folder.
new_workspace_options: Callable[[Any], Any] = compose(
    click.option("--output", "-o", "output", type=PathType, required=True,
                 help="The new workspace folder to create (it appears only when complete)."),
    click.option("--force", is_flag=True, help="Replace an existing --output folder."),
    click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors."),
)


def written(console: Console, folder: Path, record: str) -> None:
    """Where the new workspace went."""
    console.print(f"wrote {click.format_filename(str(folder))}/ (database.db, {record})")


def render(console: Console, result: Result, output: Path) -> None:
    """What was kept, table by table."""
    s = result.summary
    rows: list[tuple[str, Any]] = [
        ("every / offset", f"{s['every']} / {s['offset']}"),
        ("images kept", f"{s['n_images_kept']} of {s['n_images_input']}"),
        ("verified pairs kept", f"{s['n_verified_pairs_kept']} of {s['n_verified_pairs_input']}"),
    ]
    rows += [(f"rows: {table}", f"{c['output']} of {c['input']}") for table, c in s["rows_by_table"].items()]
    console.print(key_value_table("subsample (D1 sparsity)", rows))
    for note in result.notes:
        console.print(f"[bold yellow]note:[/bold yellow] {note}")
    written(console, output, SUBSAMPLE_RECORD)


@click.command()
@degrade_input_options
@click.option("--every", type=int, required=True, help="Keep every k-th image in name order (k >= 1).")
@click.option("--offset", type=int, default=0, show_default=True, help="Index of the first kept image (< --every).")
@new_workspace_options
def subsample(workspace: Path | None, database_path: Path | None, every: int, offset: int, output: Path,
              force: bool, quiet: bool) -> None:
    """D1 sparsity: copy the database keeping every k-th image (sorted names).

    The new workspace OUTPUT holds database.db with the kept images and every row that
    belongs to them (keypoints, descriptors, matches, two-view geometries, pose priors,
    frames), and holdout_subsample.json recording what was kept. The input is only read.
    Map it with `colmap-holdout remap OUTPUT -o MAPPED`.

    \b
    Examples:
      colmap-holdout subsample project/ --every 2 -o project_every2
      colmap-holdout subsample --database_path project/database.db --every 3 --offset 1 -o d1_k3
    """
    result = subsample_workspace(Source.resolve(workspace, database_path), output, every, offset, force)
    if not quiet:
        render(Console(highlight=False), result, output)
