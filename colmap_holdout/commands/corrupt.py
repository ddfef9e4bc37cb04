"""``colmap-holdout corrupt``: D2 match corruption, a copy with shuffled inliers in some pairs."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console

from colmap_holdout.commands.render import key_value_table
from colmap_holdout.commands.subsample import degrade_input_options, new_workspace_options, written
from colmap_holdout.harness.degrade import CORRUPT_RECORD, Source, corrupt_workspace
from colmap_holdout.io.result import Result


def render(console: Console, result: Result, output: Path) -> None:
    """How much was corrupted."""
    s = result.summary
    console.print(key_value_table("corrupt (D2 match corruption)", [
        ("fraction / seed", f"{s['fraction']} / {s['seed']}"),
        ("verified pairs (P)", s["n_verified_pairs"]),
        ("pairs corrupted", f"{s['n_chosen']} (round({s['fraction']} x {s['n_verified_pairs']}))"),
        ("inliers in corrupted pairs", f"{s['n_inliers_chosen']} of {s['n_inlier_matches']}"),
        ("inliers moved by the shuffle", s["n_inliers_moved"]),
    ]))
    written(console, output, CORRUPT_RECORD)


@click.command()
@degrade_input_options
@click.option("--fraction", type=float, required=True, help="Share of the verified pairs to corrupt (0 to 1).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the pair choice and the shuffles.")
@new_workspace_options
def corrupt(workspace: Path | None, database_path: Path | None, fraction: float, seed: int, output: Path,
            force: bool, quiet: bool) -> None:
    """D2 match corruption: copy the database and shuffle the inliers of some verified pairs.

    Of the P verified two-view geometries (inlier count > 0), round(fraction x P) are
    chosen (seeded); in each, the second column of the inlier matches is randomly
    permuted. The pairs stay verified, so the mapper still trusts them, but their
    correspondences are now wrong. OUTPUT holds database.db and holdout_corrupt.json
    (parameters, counts, chosen pair ids). The input is only read.

    \b
    Examples:
      colmap-holdout corrupt project/ --fraction 0.5 --seed 1 -o project_f05
      colmap-holdout corrupt project/ --fraction 0.8 -o d2_f08 && colmap-holdout remap d2_f08 -o d2_f08_mapped
    """
    result = corrupt_workspace(Source.resolve(workspace, database_path), output, fraction, seed, force)
    if not quiet:
        render(Console(highlight=False), result, output)
