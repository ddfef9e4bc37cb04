"""``colmap-holdout score``: the track-leakage-free hold-out (v1)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from colmap_holdout.commands.common import (
    console_for,
    echo_written,
    emit,
    explicit_holdout,
    load_from_options,
    output_folder,
    planned_output,
    recording_errors,
    with_progress,
)
from colmap_holdout.commands.options import output_options, parse_thresholds, split_options, workspace_options
from colmap_holdout.commands.render import fmt, key_value_table, rows_table, verdict_panel
from colmap_holdout.errors import GateNotMetError, NoEvaluableViewsError
from colmap_holdout.holdout.relocalize import DEFAULT_MAX_ERROR_PX
from colmap_holdout.holdout.score import ScoreParameters, score_workspace
from colmap_holdout.io.result import STATUS_OK, Result

if TYPE_CHECKING:
    from rich.console import Console

OUTPUT_NAME = "holdout_score.json"
FEW_VIEWS = 5
VIEW_COLUMNS = (
    ("name", "view"), ("n_trusted", "trusted"), ("n_inliers", "inliers"), ("rot_err_deg", "rot°"),
    ("dir_err_deg", "dir°"), ("err_deg", "err°"), ("centre_offset", "offset"), ("reason", "reason"),
)


def reading(summary: dict[str, Any]) -> tuple[str, str, list[str]]:
    """The honest headline for a score: internally consistent, never 'accurate'."""
    confidence = summary["confidence"]
    lines = [
        f"confidence (mAA at {', '.join(summary['mAA_by_threshold'] or {})} deg): {confidence:.3f}"
        if confidence is not None else "confidence: none (no held-out view could be evaluated)",
        f"held-out views localised: {summary['n_localized']}/{summary['n_held_out']}",
    ]
    if summary["registration_rate"] is not None:
        lines.append(f"registration rate: {summary['registration_rate']:.3f} "
                     f"({summary['n_registered']}/{summary['n_database_images']} images)")
    if summary["n_models"] > 1:
        lines.append(f"the workspace holds {summary['n_models']} models: the delivery is fragmented")
    if summary["n_held_out"] < FEW_VIEWS:
        lines.append(f"only {summary['n_held_out']} held-out view(s): too few for a stable score "
                     "(a perfect score on so few is near-tautological)")
    lines.append("accuracy needs an external reference: run `colmap-holdout align` (GNSS, ground truth, GCPs)")
    if confidence is None:
        return "NO SCORE", "red", lines
    if confidence >= 1.0 and summary["loc_rate"] >= 1.0:
        return "INTERNALLY CONSISTENT (not a certificate of accuracy)", "green", lines
    lines.append("some held-out views disagree with the model or failed: a fragmentation warning")
    return "FRAGMENTATION WARNING", "yellow", lines


def render(console: Console, result: Result) -> None:
    """Summary table, per-view table, and the verdict with its caveat."""
    s = result.summary
    console.print(key_value_table("hold-out score (v1, track-leakage-free)", [
        ("confidence", s["confidence"]), ("mAA fine (0.03/0.1/0.3 deg)", s["mAA_fine"]),
        ("localisation rate", s["loc_rate"]), ("registered images", s["n_registered"]),
        ("held out", s["n_held_out"]), ("trusted 3D points", s["n_trusted_points"]),
        ("median / p90 rot_err (deg)", f"{fmt(s['median_rot_err_deg'])} / {fmt(s['p90_rot_err_deg'])}"),
        ("median / p90 dir_err (deg)", f"{fmt(s['median_dir_err_deg'])} / {fmt(s['p90_dir_err_deg'])}"),
        ("median centre offset (model units, rel. extent)",
         f"{fmt(s['median_centre_offset'])} ({fmt(s['median_centre_offset_rel'])})"),
        ("registration rate", s["registration_rate"]), ("models", s["n_models"]),
        ("scored model", s["scored_model"]),
    ]))
    failed = any(row["reason"] for row in result.rows)
    columns = VIEW_COLUMNS if failed else VIEW_COLUMNS[:-1]
    console.print(rows_table("held-out views", result.rows, columns))
    for note in result.notes:
        console.print(f"[bold red]note:[/bold red] {note}")
    if "gate" in s:
        gate = s["gate"]
        console.print(f"gate --min-confidence {gate['min_confidence']}: "
                      f"{'met' if gate['passed'] else 'NOT met'} ({gate['note']})")
    headline, style, lines = reading(s)
    verdict_panel(console, headline, style, lines)


@click.command()
@workspace_options
@split_options
@click.option("--tau", type=click.IntRange(min=1), default=2, show_default=True,
              help="A 3D point is trusted when at least tau retained images observe it.")
@click.option("--thresholds", default="1,3,5", show_default=True, help="mAA thresholds in degrees.")
@click.option("--max-error", "max_error", type=click.FloatRange(min=0, min_open=True),
              default=DEFAULT_MAX_ERROR_PX, show_default=True, help="RANSAC max reprojection error (px).")
@click.option("--no-barrier", "no_barrier", is_flag=True,
              help="Leaked ablation: use every point the view observes (vacuous, for demonstrations).")
@click.option("--min-confidence", "min_confidence", type=click.FloatRange(0, 1),
              help="Exit 4 when the confidence is below this (a candidate gate, not validated).")
@click.option("--threads", type=click.IntRange(min=-1), default=1, show_default=True,
              help="Threads for re-localisation (-1: all cores); the result does not depend on it.")
@output_options
def score(workspace: Path | None, input_path: Path | None, database_path: Path | None,
          image_path: Path | None, sample: bool, fraction: float, seed: int, holdout: tuple[str, ...],
          holdout_list: Path | None, tau: int, thresholds: str, max_error: float, no_barrier: bool,
          min_confidence: float | None, threads: int, output: Path | None, json_target: str | None, force: bool,
          quiet: bool) -> None:
    """Score a reconstruction by the track-leakage-free hold-out (v1).

    Withholds a seeded share of the registered images, re-localises each by PnP against
    only the 3D points that at least TAU retained images observe, and reports mAA of the
    disagreement with the stored poses. Writes WORKSPACE/holdout_score.json.

    \b
    Examples:
      colmap-holdout score --sample
      colmap-holdout score project/ --seed 7 --fraction 0.2
      colmap-holdout score --input_path project/sparse/0 --database_path project/database.db --json -

    Exit codes: 0 evaluated, 2 bad input, 3 no evaluable view, 4 --min-confidence not met.
    A passing score means internally consistent, not accurate.
    """
    params = ScoreParameters(
        fraction=fraction, seed=seed, tau=tau, thresholds=parse_thresholds(thresholds),
        barrier=not no_barrier, max_error_px=max_error, holdout=explicit_holdout(holdout, holdout_list),
        min_confidence=min_confidence,
    )
    loaded = load_from_options(workspace, input_path, database_path, image_path, sample)
    destination = planned_output(output_folder(loaded, sample) / OUTPUT_NAME, output, json_target, force)
    console = None if quiet else console_for(json_target)
    with recording_errors(destination, "score", loaded, params.to_dict()):
        threads = (os.cpu_count() or 1) if threads == -1 else threads
        result = with_progress(console, lambda progress: score_workspace(loaded, params, progress, threads))
    emit(result, destination)
    if console is not None:
        render(console, result)
        echo_written(console, destination, quiet)
    if result.status != STATUS_OK:
        raise NoEvaluableViewsError("score: no held-out view could be evaluated: there is no score (never a pass)")
    gate = result.summary.get("gate")
    if gate is not None and not gate["passed"]:
        raise GateNotMetError(f"score: confidence {result.summary['confidence']:.3f} is below --min-confidence "
                              f"{min_confidence} (the gate is not validated)")
