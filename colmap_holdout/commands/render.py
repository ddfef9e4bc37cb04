"""Rendering results on the terminal with rich. No computation happens here.

rich is imported by the functions that draw (0.03 s that ``--quiet`` and ``--json -`` runs
do not pay).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from colmap_holdout.accuracy.survey import survey_axis_rows, survey_blocks, survey_figure_rows
from colmap_holdout.io.formatting import fmt
from colmap_holdout.meta import CAVEAT

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

__all__ = ["fmt", "input_lines", "key_value_table", "print_inputs", "print_survey_tables", "rows_table",
           "verdict_panel"]


def key_value_table(title: str, rows: Sequence[tuple[str, Any]]) -> Table:
    """A two-column table of named values."""
    from rich.table import Table

    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("field", style="bold")
    table.add_column("value")
    for key, value in rows:
        table.add_row(key, fmt(value))
    return table


def rows_table(title: str, rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str]]) -> Table:
    """A table of result rows: ``columns`` pairs each row key with its header."""
    from rich.table import Table

    table = Table(title=title, title_justify="left")
    for key, header in columns:
        if key in ("name", "reason"):
            table.add_column(header, justify="left", overflow="fold", min_width=12 if key == "name" else None)
        else:
            table.add_column(header, justify="right", no_wrap=True)
    for row in rows:
        table.add_row(*(fmt(row.get(key)) for key, _ in columns))
    return table


def verdict_panel(console: Console, headline: str, style: str, lines: Sequence[str]) -> None:
    """A verdict, its explanation, and the caveat, always together."""
    from rich.panel import Panel

    body = "\n".join([*lines, "", f"[italic]{CAVEAT}[/italic]"])
    console.print(Panel(body, title=headline, title_align="left", border_style=style))


def survey_axis_table(block: dict[str, Any]) -> Table:
    """Per-axis error of a set of checkpoints, as a survey report lays it out (Pix4D, Metashape)."""
    from rich.table import Table

    table = Table()
    table.add_column("", style="bold")
    for header in ("mean (bias) m", "sigma m", "RMS m"):
        table.add_column(header, justify="right", no_wrap=True)
    for label, mean, sigma, rms in survey_axis_rows(block):
        table.add_row(label, mean, sigma, rms)
    return table


def print_survey_tables(console: Console, summary: dict[str, Any]) -> None:
    """Every ``survey_*`` block of a summary: the axis table, the combined figures, the warnings."""
    from rich.markup import escape

    for key, title, block in survey_blocks(summary):
        console.print(f"[bold]survey statistics: {escape(title)}[/bold]")
        console.print(survey_axis_table(block))
        console.print(key_value_table("", survey_figure_rows(block, key)))
        for warning in block.get("warnings", []):
            console.print(f"[yellow]warning:[/yellow] {escape(warning)}")


#: The ``inputs`` keys that name a file or folder, with their role (SPEC "Survey control": found, not given).
INPUT_ROLES = (("model", "model"), ("database", "database"), ("image_path", "images folder"),
               ("gnss_file", "GNSS file"), ("gcps", "GCPs"), ("checkpoints", "checkpoints"),
               ("reference_surface", "reference surface"), ("products", "product"), ("reference", "reference model"))
DELIVERED_GCPS = "ground_control_points.json"


def input_lines(inputs: dict[str, Any], parameters: dict[str, Any], summary: dict[str, Any]) -> list[str]:
    """Every file the result used, one line each with its role; a GCP file found, not given, says so."""
    lines = []
    project = {"odm": "the ODM project's own (in-sample: ODM fitted the model to it)",
               "opensfm": "the OpenSfM dataset's own"}.get(str(inputs.get("format")), "")
    kinds = {entry["path"]: entry for entry in summary.get("checkpoint_files") or []}
    for key, role in INPUT_ROLES:
        values = inputs.get(key)
        for value in values if isinstance(values, list) else [values] if values else []:
            found = f" (found, not given: {project})" if key == "gcps" and not parameters.get("gcps") else ""
            kind = kinds.get(value)
            read = f" ({kind['kind']}, {kind['n']} points)" if kind else ""
            lines.append(f"{role}: {value}{read}{found}")
    delivered = [name for name in inputs.get("files") or [] if name.endswith(DELIVERED_GCPS)]
    if not inputs.get("gcps") and delivered and summary.get("gcp_reference"):
        owner = project or "the delivery's own"
        lines.append(f"GCPs: {delivered[0]} ({owner})")
    return lines


def print_inputs(console: Console, inputs: dict[str, Any], parameters: dict[str, Any],
                 summary: dict[str, Any]) -> None:
    """The ``inputs:`` block: one line per file used, with its role."""
    from rich.markup import escape

    console.print("[bold]inputs:[/bold]")
    for line in input_lines(inputs, parameters, summary):
        console.print(f"  {escape(line)}")
