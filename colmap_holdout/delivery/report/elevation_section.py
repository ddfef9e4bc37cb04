"""The report's "Elevation" section (SPEC "Elevation at surveyed points"): every surface tested at the checkpoints.

Per surface of ``summary.elevation``: its verdict and frame, the map of its checkpoints
coloured by dz, the NVA/VVA figures and the warnings (with their codes) beside it, the dz
histogram of the measured points, and the table of every checkpoint's row; then the
products found but not tested. Empty without an elevation test.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape
from typing import Any

from colmap_holdout.delivery.report.badges import badge
from colmap_holdout.delivery.report.elevation_plots import checkpoint_map, dz_histogram

#: The figures' rows: key in ``nva``/``vva`` and label.
FIGURE_ROWS = (("n", "points"), ("rmse_m", "RMSE (m, ASPRS Ed. 2)"), ("mean_m", "bias: mean dz (m)"),
               ("std_m", "std (m)"), ("nmad_m", "NMAD (m)"), ("p95_abs_m", "p95 |dz| (m)"),
               ("max_abs_m", "max |dz| (m)"), ("nva_95_m", "1.96 x RMSE (m, legacy 95%)"),
               ("product_rmse_m", "product RMSE (m)"))
COUNTS = (("n_measured", "measured"), ("n_steep", "steep"), ("n_no_surface", "no surface"),
          ("n_excluded", "excluded"), ("n_control", "control"))
POINT_HEADERS = ("point", "state", "cover", "z survey", "z surface", "dz (m)", "slope %", "used", "reason / note")
NUM = ' class="num"'
FLEX = 'style="display:flex;gap:16px;flex-wrap:wrap;align-items:flex-start"'
SIDE = 'style="flex:1 1 260px;min-width:260px"'


def number(value: Any, digits: int = 3, signed: bool = False) -> str:
    """A figure to the millimetre (escaped), a dash for none."""
    if value is None:
        return "-"
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    shown = float(value) if round(float(value), digits) != 0 else 0.0  # never "-0.000"
    return escape(f"{shown:+.{digits}f}" if signed else f"{shown:.{digits}f}")


def rows_by_entry(entries: Sequence[dict[str, Any]], rows: Sequence[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    """Each entry's ``elevation_points`` rows, in order; surfaces of the same name share their rows in turn."""
    by_name: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by_name.setdefault(str(row.get("surface")), []).append(row)
    shares = {name: sum(str(e.get("surface")) == name for e in entries) for name in by_name}
    taken: dict[str, int] = {}
    out = []
    for entry in entries:
        name = str(entry.get("surface"))
        mine = by_name.get(name, [])
        size = len(mine) // max(shares.get(name, 1), 1)
        start = taken.get(name, 0)
        out.append(mine[start:start + size])
        taken[name] = start + size
    return out


def figures_table(entry: dict[str, Any]) -> str:
    """The NVA and VVA figures side by side, the all-points RMSE, the resolution and the counts."""
    nva, vva = entry.get("nva") or {}, entry.get("vva") or {}
    body = []
    for key, label in FIGURE_ROWS:
        if key == "product_rmse_m" and nva.get(key) is None and vva.get(key) is None:
            continue
        signed = key == "mean_m"
        body.append(f'<tr><td>{escape(label)}</td><td class="num">{number(nva.get(key), signed=signed)}</td>'
                    f'<td class="num">{"" if key == "nva_95_m" else number(vva.get(key), signed=signed)}</td></tr>')
    extra = [("RMSE with the steep points (m)", number(entry.get("rmse_all_m")))]
    if entry.get("coordinate_resolution_m") is not None:
        extra.append(("coordinate resolution (m)", number(entry["coordinate_resolution_m"], 4)))
    body += [f'<tr><td>{escape(label)}</td><td class="num" colspan="2">{value}</td></tr>' for label, value in extra]
    counts = ", ".join(f"{entry.get(key, 0)} {label}" for key, label in COUNTS)
    return (f'<table class="elevation-figures"><thead><tr><th></th><th>NVA</th><th>VVA</th></tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table><p class="small">checkpoints: {escape(counts)}.<br>'
            'legacy 95%: ASPRS 2014 / NSSDA; product RMSE: with the checkpoints\' own accuracy '
            '(--checkpoint-accuracy).</p>')


def warnings_list(entry: dict[str, Any]) -> str:
    """The surface's warnings, each with its code; its notes."""
    warnings = "".join(f"<li><code>{escape(str(code))}</code> {escape(str(text))}</li>" for code, text in
                       zip(entry.get("warning_codes") or [], entry.get("warnings") or [], strict=False))
    notes = "".join(f"<li>{escape(str(note))}</li>" for note in entry.get("notes") or [])
    return ((f'<div class="small">warnings:</div><ul class="small elevation-warnings">{warnings}</ul>'
             if warnings else '<p class="small">no warning</p>')
            + (f'<ul class="small">{notes}</ul>' if notes else ""))


def point_cells(row: dict[str, Any]) -> list[tuple[str, bool]]:
    """One checkpoint's cells (escaped) and whether each is numeric."""
    slope = row.get("slope")
    why = "; ".join(str(text) for text in (row.get("reason"), row.get("note")) if text)
    return [(escape(str(row.get("name"))), False), (escape(str(row.get("state"))), False),
            ("VVA" if row.get("vegetated") else "NVA", False), (number(row.get("z_survey")), True),
            (number(row.get("z_surface")), True), (number(row.get("dz_m"), signed=True), True),
            ("-" if slope is None else escape(f"{100 * float(slope):.1f}"), True),
            (escape(str(row["n_used"])) if row.get("n_used") is not None else "-", True), (escape(why), False)]


def point_table(rows: Sequence[dict[str, Any]], table_id: str) -> str:
    """Every checkpoint's row on one surface."""
    head = "".join(f"<th>{escape(header)}</th>" for header in POINT_HEADERS)
    body = []
    for row in rows:
        cells = "".join(f"<td{NUM if numeric else ''}>{text}</td>" for text, numeric in point_cells(row))
        body.append(f'<tr class="state-{escape(str(row.get("state")))}">{cells}</tr>')
    return (f'<table id="{escape(table_id)}" class="elevation-points"><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table>')


def surface_block(index: int, entry: dict[str, Any], rows: Sequence[dict[str, Any]]) -> str:
    """One surface: heading and verdict, frame and file, the map beside the figures, the histogram, the table."""
    path = f"; file {escape(str(entry['path']))}" if entry.get("path") else ""
    return (f'<h3 id="elevation-{index}">{escape(str(entry.get("surface")))} ({escape(str(entry.get("kind")))}) '
            f'{badge(str(entry.get("verdict")))}</h3>'
            f'<p>{escape(str(entry.get("verdict_reason") or ""))}</p>'
            f'<p class="small">frame: {escape(str(entry.get("frame")))}{path}</p>'
            f'<div {FLEX}>{checkpoint_map(entry, rows, f"elevation-map-{index}")}'
            f'<div {SIDE}>{figures_table(entry)}{warnings_list(entry)}</div></div>'
            + f'<div style="margin:10px 0">{dz_histogram(rows, f"elevation-histogram-{index}")}</div>'
            + point_table(rows, f"elevation-points-{index}"))


def elevation_section(summary: dict[str, Any]) -> str:
    """The "Elevation" section of a check's summary; empty when there was no elevation test."""
    entries = summary.get("elevation") or []
    untested = summary.get("products_untested") or []
    if not entries and not untested:
        return ""
    out = ['<h2 id="elevation">Elevation at surveyed points</h2>',
           '<p class="small">Each checkpoint against each surface: dz = surface minus survey height. NVA over the '
           'measured non-vegetated points and VVA over the vegetated ones, as ASPRS Edition 2 (2023) reports them; '
           'a steep point shows its dz but counts only in the RMSE with the steep points. Each surface is judged on '
           'its NVA RMSE against the vertical tolerance.</p>']
    if summary.get("products_verdict"):
        out.append(f'<p id="products-verdict">Products: {badge(str(summary["products_verdict"]))}</p>')
    for index, (entry, rows) in enumerate(zip(entries, rows_by_entry(entries, summary.get("elevation_points") or []),
                                              strict=True)):
        out.append(surface_block(index, entry, rows))
    if untested:
        items = "".join(f"<li>{escape(str(u.get('product')))}: {escape(str(u.get('reason')))}</li>" for u in untested)
        out.append(f'<h3 id="products-untested">Products not tested</h3><ul>{items}</ul>')
    return "".join(out)
