"""``colmap-holdout stats``: correlation, meta-analysis, power and discrimination over sweep tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console

from colmap_holdout.commands.common import console_for, echo_written, emit, planned_output
from colmap_holdout.commands.options import PathType, output_options
from colmap_holdout.commands.render import fmt, key_value_table, rows_table
from colmap_holdout.experiments.stats.analysis import (
    DEFAULT_ERROR,
    DEFAULT_SIGNALS,
    HIGHER_IS_BETTER,
    StatsParameters,
    stats_tables,
)
from colmap_holdout.experiments.stats.discrimination import N_BOOTSTRAP
from colmap_holdout.experiments.stats.ranking import TRUTHS, is_variant_table, variant_stats
from colmap_holdout.experiments.stats.table import load_captures
from colmap_holdout.io.result import Result

OUTPUT_NAME = "holdout_stats.json"
CAPTURE_COLUMNS = (("name", "capture"), ("n", "n"), ("n_dropped", "missing"), ("pearson_r", "r"),
                   ("ci", "95% CI (Fisher-z)"), ("spearman_rho", "Spearman"), ("min_detectable_r", "min |r| @80%"))


def interval(values: list[float] | None) -> str:
    """``[lo, hi]`` to two decimals, or a dash."""
    return "-" if values is None else f"[{values[0]:+.2f}, {values[1]:+.2f}]"


def signal_rows(record: dict[str, Any]) -> list[tuple[str, Any]]:
    """The pooled statistics of one signal, for the key-value table."""
    rows: list[tuple[str, Any]] = [
        ("naive pooled r (all rows independent)", f"{fmt(record['naive_r'], 3)} {interval(record['naive_ci'])} "
                                                  f"(n = {record['n_total']})"),
        ("random-effects r (DL, capture as unit)", f"{fmt(record['re_r'], 3)} {interval(record['re_ci'])} "
                                                   f"(k = {record['k']})"),
        ("HKSJ interval", interval(record["hksj_ci"])),
        ("I^2", record["i2"]),
        ("smallest |r| detectable at 80% power (n_total)", record["min_detectable_r"]),
        ("n needed for r = 0.3", record["n_for_r_0_3"]),
        ("pairwise ranking accuracy (within captures)",
         f"{fmt(record['ranking_accuracy'], 3)} ({record['ranking_pairs']} pairs)"),
    ]
    if "auroc" in record:
        rows.append((f"AUROC catastrophic vs acceptable ({record['n_catastrophic']} vs {record['n_acceptable']})",
                     f"{fmt(record['auroc'], 3)} {interval(record['auroc_ci'])}"))
    for key in ("naive_reason", "re_reason", "auroc_reason"):
        if record.get(key):
            rows.append(("note", record[key]))
    return rows


def render(console: Console, result: Result) -> None:
    """Per signal: the per-capture table, then the pooled statistics."""
    for record in result.rows:
        entries = [{**e, "ci": interval(e["pearson_ci"])} for e in record["captures"]]
        title = f"{record['signal']} vs {record['error']} ({record['orientation']})"
        console.print(rows_table(title, entries, CAPTURE_COLUMNS))
        for entry in record["captures"]:
            if entry["reason"]:
                console.print(f"[bold yellow]note:[/bold yellow] {entry['name']}: {entry['reason']}")
        console.print(key_value_table(f"{record['signal']}: pooled", signal_rows(record)))
    console.print("[italic]Correlation over a sweep is harness-confounded (one knob drives the signal and the "
                  "error together); read signs and intervals, not decimals.[/italic]")


RANKING_COLUMNS = (("signal", "signal"), ("orientation", "orientation"), ("ranking_accuracy", "pairwise acc."),
                   ("ranking_pairs", "pairs"), ("right_sign", "right sign"), ("paper", "paper"))


def render_variants(console: Console, result: Result) -> None:
    """The ranking test: one line per signal, then failure separation, saturation and the extreme."""
    s = result.summary
    rows = [{**r, "right_sign": f"{r['n_captures_right_sign']}/{r['n_captures_ranked']}"} for r in result.rows]
    truths = ", ".join(f"{name}: {column}" for name, column in s["truth"].items())
    console.print(rows_table(f"pairwise ranking accuracy within captures (truth: {truths})", rows, RANKING_COLUMNS))
    for record in result.rows:
        per = ", ".join(f"{e['name']} {fmt(e['accuracy'], 3)} ({e['n_pairs']})" for e in record["captures"])
        console.print(f"  {record['signal']}: {per}")
    counted = ", ".join(f"{name} {c['n_rows']}" + (f" ({', '.join(c['variants'])})" if c["variants"] else "")
                        for name, c in s["counted_failures"].items())
    console.print(f"counted as failures (a model with no measured true quality, truth 0.0): {counted}")
    separation = s["failure_separation"]
    failures = ", ".join(f"{f['capture']}/{f['variant']} {f['truth']}={fmt(f['value'])}"
                         for f in separation["failures"]) or "none"
    console.print(f"failure separation: {separation['n_failures']} row(s) with no evaluable hold-out ({failures}); "
                  f"perfect: {fmt(separation['perfect'])}")
    saturation = s["saturation"]
    console.print(f"saturation: {saturation['n_confidence_1']}/{saturation['n_evaluable']} evaluable rows at "
                  "confidence 1.00")
    extreme = saturation["cautionary_extreme"]
    if extreme is not None:
        console.print(f"cautionary extreme: {extreme['capture']}/{extreme['variant']} registers "
                      f"{extreme['n_registered']}/{extreme['n_database_images']} images "
                      f"(rate {fmt(extreme['registration_rate'], 3)}, {extreme['truth']} "
                      f"{fmt(extreme['truth_value'])}) at confidence 1.00")
    for note in result.notes:
        console.print(f"[italic]{note}[/italic]")


@click.command()
@click.argument("tables", nargs=-1, required=True, type=PathType)
@click.option("--x", "signals", multiple=True, metavar="COL",
              help=f"Signal column to correlate with the error (repeatable; default: {', '.join(DEFAULT_SIGNALS)}).")
@click.option("--y", "error", default=DEFAULT_ERROR, show_default=True, metavar="COL",
              help="The true-error column.")
@click.option("--catastrophic", type=click.FloatRange(min=0, min_open=True), metavar="METRES",
              help="Error at or above which a model is catastrophic: adds AUROC with a bootstrap 95% CI.")
@click.option("--higher-is-better", "better", multiple=True, metavar="COL",
              help="Treat this signal as quality-like (low = bad) for AUROC and ranking (repeatable; "
                   f"built in: {', '.join(sorted(HIGHER_IS_BETTER))}).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the AUROC bootstrap.")
@click.option("--bootstrap", "n_bootstrap", type=click.IntRange(min=100), default=N_BOOTSTRAP, show_default=True,
              help="Bootstrap resamples for the AUROC interval.")
@click.option("--truth", type=click.Choice([name for name, _ in TRUTHS]),
              help="Variant tables: the true-quality column (default: true_mAA, else gnss_mAA, else error_m).")
@output_options
def stats(tables: tuple[Path, ...], signals: tuple[str, ...], error: str, catastrophic: float | None,
          better: tuple[str, ...], seed: int, n_bootstrap: int, truth: str | None, output: Path | None,
          json_target: str | None, force: bool, quiet: bool) -> None:
    """Statistics over sweep tables: does a signal track the true error?

    Each TABLE.csv is one capture (named by its file stem), or holds several in a
    'capture' column. Per signal: Pearson r with a Fisher-z 95% CI and Spearman per
    capture; the naive pooled r; a DerSimonian-Laird random-effects pool over captures
    with I^2 and the Hartung-Knapp-Sidik-Jonkman interval; power (smallest |r|
    detectable at 80%, n needed for r = 0.3); pairwise ranking accuracy; and with
    --catastrophic, AUROC with a seeded bootstrap CI. A constant signal (confidence
    saturated at 1.0) has no correlation: it is reported as null with the reason.
    Writes holdout_stats.json beside the first table.

    Variant tables (sweep --mode variants, a 'variant' column) get the paper's
    confound-free ranking test instead: per signal (confidence, median_rot_err_deg,
    mAA_fine, n_registered, reproj_error_px, ba_cov_median_pos_std, mean_track_length)
    the pairwise ranking accuracy within each capture against the true quality (ties
    count one half), pooled with the pair count; the failure separation; the saturation
    count; and the cautionary extreme (lowest registration rate at confidence 1.00).
    A variant with a model but no measured true_mAA / gnss_mAA (its alignment to the
    truth failed) counts as a failure, 0.0; the rows counted so are reported per capture.

    \b
    Examples:
      colmap-holdout stats brighton/sweep.csv temple/sweep.csv
      colmap-holdout stats runs/*.csv --catastrophic 10 --json -
      colmap-holdout stats sweep.csv --x reproj_error_px --x mean_track_length --y oos_error_m
      colmap-holdout stats sweeps/*_variants/sweep.csv
    """
    params = StatsParameters(signals=tuple(dict.fromkeys(signals)) or DEFAULT_SIGNALS, error=error,
                             catastrophic=catastrophic, higher_is_better=HIGHER_IS_BETTER | set(better),
                             seed=seed, n_bootstrap=n_bootstrap)
    destination = planned_output(tables[0].parent / OUTPUT_NAME, output, json_target, force)
    variants = not signals and is_variant_table(load_captures(list(tables)))
    result = variant_stats(list(tables), truth) if variants else stats_tables(list(tables), params)
    emit(result, destination)
    if not quiet:
        console = console_for(json_target)
        (render_variants if variants else render)(console, result)
        echo_written(console, destination, quiet)
