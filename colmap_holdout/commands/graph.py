"""``colmap-holdout graph``: the match-graph profile of a database."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console

from colmap_holdout.commands.common import console_for, echo_written, emit, planned_output
from colmap_holdout.commands.options import output_options
from colmap_holdout.commands.render import key_value_table, rows_table
from colmap_holdout.commands.subsample import degrade_input_options
from colmap_holdout.experiments.graph import DEFAULT_MIN_INLIERS, graph_database
from colmap_holdout.harness.degrade import Source
from colmap_holdout.io.result import Result

OUTPUT_NAME = "holdout_graph.json"
#: Above this many images, only the weakest-connected ones are listed on the terminal.
MAX_LISTED = 30
IMAGE_COLUMNS = (("name", "image"), ("degree", "degree"), ("inliers", "inliers"), ("component", "component"),
                 ("articulation_point", "cut vertex"))


def listed(names: list[Any], limit: int = 8) -> str:
    """A short, comma-separated list (with the count of the rest)."""
    text = ", ".join(" - ".join(n) if isinstance(n, list) else str(n) for n in names[:limit])
    return (text + f" (+{len(names) - limit} more)" if len(names) > limit else text) or "none"


def render(console: Console, result: Result) -> None:
    """The profile, then the per-image degrees (the weakest first when there are many)."""
    s = result.summary
    console.print(key_value_table(f"match graph (edges: >= {result.parameters['min_inliers']} inliers)", [
        ("images / verified pairs", f"{s['n_images']} / {s['n_pairs']}"),
        ("density", s["density"]),
        ("Fiedler value (whole graph / largest component)",
         f"{_g(s['fiedler_value'])} / {_g(s['fiedler_value_largest_component'])}"),
        ("connected components (sizes)", f"{s['n_components']} ({listed(s['component_sizes'])})"),
        ("isolated images", s["n_isolated"]),
        ("articulation points", f"{s['n_articulation_points']}: {listed(s['articulation_points'])}"),
        ("bridges", f"{s['n_bridges']}: {listed(s['bridges'])}"),
        ("median / mean verified matches per pair",
         f"{_g(s['median_inliers_per_pair'])} / {_g(s['mean_inliers_per_pair'])}"),
        ("median degree", s["median_degree"]),
    ]))
    rows = result.rows
    title = "images"
    if len(rows) > MAX_LISTED:
        rows = sorted(rows, key=lambda r: (r["degree"], r["inliers"], r["name"]))[:MAX_LISTED // 2]
        title = f"the {len(rows)} weakest-connected of {len(result.rows)} images (all are in the JSON)"
    console.print(rows_table(title, rows, IMAGE_COLUMNS))
    for note in result.notes:
        console.print(f"[bold yellow]note:[/bold yellow] {note}")
    console.print("[italic]A profile, not a verdict: in the paper the densest graph was the one that fragmented; "
                  "weak median matches per pair was the candidate predictor.[/italic]")


def _g(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


@click.command()
@degrade_input_options
@click.option("--min-inliers", "min_inliers", type=click.IntRange(min=1), default=DEFAULT_MIN_INLIERS,
              show_default=True, help="Inlier matches a verified pair needs to count as an edge "
                                      "(COLMAP's mapper ignores pairs below 15).")
@output_options
def graph(workspace: Path | None, database_path: Path | None, min_inliers: int, output: Path | None,
          json_target: str | None, force: bool, quiet: bool) -> None:
    """Profile the match graph: density, Fiedler value, articulation points, bridges.

    Nodes are the database's images; an edge is a verified two-view geometry with at
    least --min-inliers inlier matches. Reports density, the Fiedler value (algebraic
    connectivity), articulation points (images whose loss disconnects the graph),
    bridges (pairs whose loss does), the median verified matches per pair, the
    connected components, and each image's degree. Writes WORKSPACE/holdout_graph.json
    (or beside --database_path). The database is only read.

    \b
    Examples:
      colmap-holdout graph project/
      colmap-holdout graph --database_path project/database.db --min-inliers 15 --json -
    """
    source = Source.resolve(workspace, database_path)
    folder = workspace if workspace is not None else source.database.parent
    destination = planned_output(folder / OUTPUT_NAME, output, json_target, force)
    result = graph_database(source.database, min_inliers, inputs=source.inputs())
    emit(result, destination)
    if not quiet:
        console = console_for(json_target)
        render(console, result)
        echo_written(console, destination, quiet)
