"""The elevation test on the terminal: a table per surface, its NVA/VVA figures and warnings (rich).

No computation happens here; rich is imported by the function that draws.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from colmap_holdout.io.formatting import fmt

if TYPE_CHECKING:
    from rich.console import Console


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
    for note in summary.get("elevation_notes") or []:
        console.print(f"[yellow]{escape(note)}[/yellow]")
    for untested in summary.get("products_untested") or []:
        console.print(f"[yellow]{escape(untested['product'])}: not tested ({escape(untested['reason'])})[/yellow]")
