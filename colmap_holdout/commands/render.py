"""Rendering results on the terminal with rich. No computation happens here.

rich is imported by the functions that draw (0.03 s that ``--quiet`` and ``--json -`` runs
do not pay).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from colmap_holdout.io.formatting import fmt
from colmap_holdout.meta import CAVEAT

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table

__all__ = ["fmt", "key_value_table", "rows_table", "verdict_panel"]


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
