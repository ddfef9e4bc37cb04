"""``stats`` on variant tables (``sweep --mode variants``): the paper's confound-free ranking test.

Per signal, the pairwise ranking accuracy within each capture against the true quality,
pooled over captures with the pair count: over every pair of variants of the same capture
whose true quality differs, does the signal order it the same way? A tie in the signal
counts one half, so a constant (saturated) signal scores exactly 0.5. Rows where the
signal or the truth is missing are left out of that signal's pairs.

The true quality of a capture is ``true_mAA`` when the capture has it (higher is better),
else ``gnss_mAA`` (higher is better), else ``error_m`` (GNSS RMSE, lower is better, and
blind to completeness: say so when you report it).

A row with a model whose completeness-counting truth (``true_mAA``, ``gnss_mAA``) was not
measured, because its alignment to the truth failed or it had too few images, counts as a
failure: 0.0, the worst value, whether the table left the cell empty (a table written
before this rule) or the sweep filled it and said so in ``truth_reason``. The count of
such rows is reported per capture. ``error_m`` (lower is better) is never filled: a
missing error there stays out, since no value could stand for a failure without
favouring it.

Also: the failure separation (the true quality of the rows with no evaluable hold-out),
the saturation count (rows at confidence 1.00), and the cautionary extreme (the row
with the lowest registration rate among those at confidence 1.00).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.stats.discrimination import ranking_accuracy
from colmap_holdout.experiments.stats.table import Capture, load_captures
from colmap_holdout.experiments.true_quality import COMPLETE_TRUTHS, has_model, is_counted_failure
from colmap_holdout.io.result import STATUS_OK, Result

#: Signal columns and whether a higher value should mean a better model.
SIGNALS: tuple[tuple[str, bool], ...] = (
    ("confidence", True),
    ("median_rot_err_deg", False),
    ("mAA_fine", True),
    ("n_registered", True),
    ("reproj_error_px", False),
    ("ba_cov_median_pos_std", False),
    ("mean_track_length", True),
)
#: Truth columns in order of preference, and whether higher is better.
TRUTHS: tuple[tuple[str, bool], ...] = (("true_mAA", True), ("gnss_mAA", True), ("error_m", False))
VARIANT_COLUMN = "variant"
#: The paper's pooled pairwise accuracies (section "Natural pipeline variation").
PAPER = {"confidence": 0.511, "median_rot_err_deg": 0.660, "n_registered": 0.757}
SATURATED = 1.0 - 1e-9


def is_variant_table(captures: Sequence[Capture]) -> bool:
    """True when every capture is a variant sweep (a ``variant`` column with a name in every row)."""
    return bool(captures) and all(c.has(VARIANT_COLUMN) and all(text(c, VARIANT_COLUMN)) for c in captures)


def text(capture: Capture, column: str) -> list[str]:
    """A column's cells as stripped text (empty when the table lacks it)."""
    if not capture.has(column):
        return ["" for _ in capture.cells]
    index = capture.header.index(column)
    return [cells[index].strip() for cells in capture.cells]


def column(capture: Capture, name: str) -> NDArray[np.float64]:
    """A numeric column, all NaN when the table lacks it."""
    return capture.numeric(name) if capture.has(name) else np.full(capture.n_rows, np.nan)


@dataclass(frozen=True)
class Truth:
    """One capture's true quality: the column used, oriented so that higher is better."""

    column: str
    higher_is_better: bool
    values: NDArray[np.float64]

    @property
    def quality(self) -> NDArray[np.float64]:
        """Higher is better, whatever the column."""
        return self.values if self.higher_is_better else -self.values


def truth_of(capture: Capture, wanted: str | None = None) -> Truth | None:
    """The capture's truth column (the first of :data:`TRUTHS` it has values in), or None.

    Rows counted as failures (:func:`counted_failures`) hold 0.0 in it.
    """
    for name, higher in TRUTHS:
        if wanted is not None and name != wanted:
            continue
        values = column(capture, name)
        if np.isfinite(values).any():
            return Truth(name, higher, np.where(counted_failures(capture, name), 0.0, values))
    return None


def counted_failures(capture: Capture, truth: str) -> NDArray[np.bool_]:
    """The rows with a model whose completeness-counting ``truth`` was not measured (all False for ``error_m``).

    Its cell is empty, or the sweep filled it with 0.0 and marked it in ``truth_reason``.
    """
    if truth not in COMPLETE_TRUTHS:
        return np.zeros(capture.n_rows, dtype=bool)
    registered = column(capture, "n_registered")
    missing = ~np.isfinite(column(capture, truth))
    marked = np.array([is_counted_failure(reason, truth) for reason in text(capture, "truth_reason")], dtype=bool)
    return np.array([has_model(n) for n in registered], dtype=bool) & (missing | marked)


def failure_counts(captures: Sequence[Capture], truths: Sequence[Truth | None]) -> dict[str, dict[str, Any]]:
    """Per capture: how many rows, and which variants, were counted as failures for lack of a measured truth."""
    counts: dict[str, dict[str, Any]] = {}
    for capture, truth in zip(captures, truths, strict=True):
        rows = counted_failures(capture, truth.column) if truth is not None else np.zeros(capture.n_rows, bool)
        names = text(capture, VARIANT_COLUMN)
        counts[capture.name] = {"n_rows": int(rows.sum()), "variants": [names[i] for i in np.flatnonzero(rows)]}
    return counts


def signal_ranking(captures: Sequence[Capture], truths: Sequence[Truth | None], signal: str,
                   higher: bool) -> dict[str, Any]:
    """The pairwise ranking accuracy of one signal, per capture and pooled."""
    groups = []
    entries: list[dict[str, Any]] = []
    for capture, truth in zip(captures, truths, strict=True):
        if truth is None:
            entries.append({"name": capture.name, "accuracy": None, "n_pairs": 0, "n_rows": 0})
            continue
        x = column(capture, signal)
        keep = np.isfinite(x) & np.isfinite(truth.values)
        oriented = -x[keep] if higher else x[keep]
        group = (oriented, -truth.quality[keep])
        groups.append(group)
        one = ranking_accuracy([group])
        entries.append({"name": capture.name, "accuracy": one.accuracy, "n_pairs": one.n_pairs,
                        "n_rows": int(keep.sum())})
    pooled = ranking_accuracy(groups)
    right = [e for e in entries if e["accuracy"] is not None]
    return {"signal": signal, "orientation": "higher is better" if higher else "lower is better",
            "ranking_accuracy": pooled.accuracy, "ranking_pairs": pooled.n_pairs,
            "n_captures_right_sign": sum(e["accuracy"] > 0.5 for e in right), "n_captures_ranked": len(right),
            "paper": PAPER.get(signal), "captures": entries}


def failure_separation(captures: Sequence[Capture], truths: Sequence[Truth | None]) -> dict[str, Any]:
    """The true quality of rows with no evaluable hold-out against that of the evaluable rows."""
    failures: list[dict[str, Any]] = []
    separated: list[bool] = []
    for capture, truth in zip(captures, truths, strict=True):
        confidence = column(capture, "confidence")
        failed = ~np.isfinite(confidence)
        if truth is None or not failed.any():
            continue
        names = text(capture, VARIANT_COLUMN)
        statuses = text(capture, "status")
        for i in np.flatnonzero(failed):
            value = truth.values[i]
            failures.append({"capture": capture.name, "variant": names[i], "status": statuses[i],
                             "truth": truth.column, "value": float(value) if np.isfinite(value) else None})
        worst_failure = truth.quality[failed]
        best_evaluable = truth.quality[~failed]
        if np.isfinite(worst_failure).all() and np.isfinite(best_evaluable).any():
            separated.append(bool(worst_failure.max() <= np.nanmin(best_evaluable)))
    return {"n_failures": len(failures), "failures": failures,
            "perfect": all(separated) if separated else None,
            "n_captures_checked": len(separated)}


def saturation(captures: Sequence[Capture], truths: Sequence[Truth | None]) -> dict[str, Any]:
    """Rows at confidence 1.00 and the one among them with the lowest registration rate."""
    evaluable = 0
    saturated = 0
    extreme: dict[str, Any] | None = None
    for capture, truth in zip(captures, truths, strict=True):
        confidence = column(capture, "confidence")
        rate = column(capture, "registration_rate")
        registered = column(capture, "n_registered")
        total = column(capture, "n_database_images")
        names = text(capture, VARIANT_COLUMN)
        evaluable += int(np.isfinite(confidence).sum())
        for i in np.flatnonzero(np.isfinite(confidence) & (confidence >= SATURATED)):
            saturated += 1
            if np.isfinite(rate[i]) and (extreme is None or rate[i] < extreme["registration_rate"]):
                value = truth.values[i] if truth is not None else np.nan
                extreme = {"capture": capture.name, "variant": names[i], "registration_rate": float(rate[i]),
                           "n_registered": int(registered[i]) if np.isfinite(registered[i]) else None,
                           "n_database_images": int(total[i]) if np.isfinite(total[i]) else None,
                           "truth": truth.column if truth is not None else None,
                           "truth_value": float(value) if np.isfinite(value) else None}
    return {"n_evaluable": evaluable, "n_confidence_1": saturated, "cautionary_extreme": extreme}


def variant_stats(paths: Sequence[Path], truth: str | None = None) -> Result:
    """The ranking test over variant sweep tables."""
    captures = load_captures(paths)
    if not is_variant_table(captures):
        raise BadInputError("not a variant table: every row needs a 'variant' (sweep --mode variants)")
    if truth is not None and truth not in dict(TRUTHS):
        raise BadInputError(f"--truth {truth!r}: choose from {', '.join(dict(TRUTHS))}")
    truths = [truth_of(c, truth) for c in captures]
    records = [signal_ranking(captures, truths, signal, higher) for signal, higher in SIGNALS]
    notes = [f"{c.name}: no true quality ({', '.join(dict(TRUTHS))} all empty): left out"
             for c, t in zip(captures, truths, strict=True) if t is None]
    if any(t is not None and t.column == "error_m" for t in truths):
        notes.append("error_m (RMSE of the registered cameras, lower is better) is blind to completeness: a "
                     "variant that registers fewer images is not charged for them")
    summary: dict[str, Any] = {
        "kind": "variants", "n_captures": len(captures), "captures": [c.name for c in captures],
        "n_rows": sum(c.n_rows for c in captures),
        "truth": {c.name: (t.column if t is not None else None) for c, t in zip(captures, truths, strict=True)},
        "headline": {r["signal"]: {"ranking_accuracy": r["ranking_accuracy"], "ranking_pairs": r["ranking_pairs"],
                                   "paper": r["paper"]} for r in records},
        "counted_failures": failure_counts(captures, truths),
        "failure_separation": failure_separation(captures, truths),
        "saturation": saturation(captures, truths),
    }
    return Result(command="stats", inputs={"tables": [str(p) for p in paths]},
                  parameters={"kind": "variants", "truth": truth, "signals": [s for s, _ in SIGNALS]},
                  status=STATUS_OK, summary=summary, rows_key="signals", rows=records, notes=notes)
