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

__all__ = ["fmt", "key_value_table", "print_elevation_tables", "print_survey_tables", "rows_table", "verdict_panel"]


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


#: The columns of an elevation table: row key and header.
ELEVATION_COLUMNS = (("name", "point"), ("state", "state"), ("z_survey", "z survey"), ("z_surface", "z surface"),
                     ("dz_m", "dz m"), ("slope", "slope %"), ("n_used", "used"), ("reason", "note"))


def shared_note(rows: Sequence[dict[str, Any]]) -> str | None:
    """The note every row of a surface carries (e.g. heights compared as given), printed once under its table."""
    notes = {row.get("note") for row in rows}
    return notes.pop() if len(notes) == 1 and rows else None


def metres(value: Any) -> str:
    """A height or dz in metres to the mm, a dash when absent."""
    return "-" if value is None else f"{value:.3f}"


def elevation_cells(row: dict[str, Any], shared: str | None = None) -> list[str]:
    """One checkpoint's cells: heights to the mm, the slope in percent, the reason or its own note."""
    from rich.markup import escape

    slope = row.get("slope")
    own_note = row.get("note") if row.get("note") != shared else None
    note = row.get("reason") or own_note or ("vegetated (VVA)" if row.get("vegetated") else "")
    return [escape(str(row["name"])), row["state"], metres(row.get("z_survey")), metres(row.get("z_surface")),
            metres(row.get("dz_m")), "" if slope is None else f"{100 * slope:.1f}", str(row.get("n_used") or ""),
            escape(note)]


def elevation_figures(entry: dict[str, Any]) -> list[str]:
    """The NVA and VVA figures of one surface in lines."""
    lines = []
    for block, title in ((entry["nva"], "NVA"), (entry["vva"], "VVA")):
        if not block["n"]:
            lines.append(f"{title}: no measured point")
            continue
        figures = (f"{title} over {block['n']}: RMSE {fmt(block['rmse_m'], 3)} m, bias {block['mean_m']:+.3f} m, "
                   f"std {fmt(block['std_m'], 3)} m, NMAD {fmt(block['nmad_m'], 3)} m, p95 |dz| "
                   f"{fmt(block['p95_abs_m'], 3)} m, max |dz| {fmt(block['max_abs_m'], 3)} m")
        if block.get("nva_95_m") is not None:
            figures += f"; 1.96 x RMSE {fmt(block['nva_95_m'], 3)} m (legacy ASPRS 2014 / NSSDA 95%)"
        if block.get("product_rmse_m") is not None:
            figures += f"; product RMSE {fmt(block['product_rmse_m'], 3)} m (with the checkpoints' own accuracy)"
        lines.append(figures)
    if entry.get("rmse_all_m") is not None:
        lines.append(f"RMSE with the steep points: {fmt(entry['rmse_all_m'], 3)} m")
    if entry.get("coordinate_resolution_m") is not None:
        lines.append(f"coordinate resolution: {fmt(entry['coordinate_resolution_m'], 4)} m")
    return lines


def print_elevation_tables(console: Console, summary: dict[str, Any]) -> None:
    """A table per surface of the elevation test (``summary.elevation``), its figures and warnings."""
    from rich.markup import escape
    from rich.table import Table

    points = summary.get("elevation_points") or []
    for entry in summary.get("elevation") or []:
        table = Table(title=f"elevation at surveyed points: {entry['surface']} ({entry['kind']}): {entry['verdict']} "
                            f"- {entry['verdict_reason']}", title_justify="left")
        for key, header in ELEVATION_COLUMNS:
            table.add_column(header, justify="left" if key in ("name", "state", "reason") else "right",
                             overflow="fold", no_wrap=key not in ("name", "reason"))
        rows = [r for r in points if r["surface"] == entry["surface"]]
        shared = shared_note(rows)
        for row in rows:
            table.add_row(*elevation_cells(row, shared))
        console.print(table)
        console.print(f"frame: {escape(entry['frame'])}")
        if shared:
            console.print(f"every point: {escape(shared)}")
        for line in elevation_figures(entry):
            console.print(escape(line))
        for code, warning in zip(entry["warning_codes"], entry["warnings"], strict=True):
            console.print(f"[yellow]warning ({code}):[/yellow] {escape(warning)}")
    for untested in summary.get("products_untested") or []:
        console.print(f"[yellow]{escape(untested['product'])}: not tested ({escape(untested['reason'])})[/yellow]")
