"""The ``stats`` report: every statistic of issue 5 for each signal, over every capture.

For each signal column x (default ``median_rot_err_deg`` and ``confidence``) against the
true error y (default ``error_m``): per-capture Pearson (Fisher-z CI) and Spearman; the
naive pool (all rows as one sample, which treats nested sweep levels as independent);
the DerSimonian-Laird random-effects pool over captures with I^2 and the HKSJ interval;
power; pairwise ranking accuracy within captures; and, given a catastrophic threshold on
y, AUROC with a seeded bootstrap interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.experiments.stats.correlation import MIN_N_CI, Correlation, correlate
from colmap_holdout.experiments.stats.discrimination import N_BOOTSTRAP, auroc_with_ci, ranking_accuracy
from colmap_holdout.experiments.stats.meta import dersimonian_laird, require_statsmodels
from colmap_holdout.experiments.stats.power import min_detectable_r, n_for_r
from colmap_holdout.experiments.stats.table import Capture, load_captures, require_columns
from colmap_holdout.io.result import STATUS_OK, Result

DEFAULT_SIGNALS = ("median_rot_err_deg", "confidence")
DEFAULT_ERROR = "error_m"
#: Signals where a higher value means a better model (oriented downwards for AUROC and ranking).
HIGHER_IS_BETTER = frozenset({"confidence", "mAA_fine", "loc_rate", "registration_rate", "n_registered",
                              "mean_track_length"})
REFERENCE_R = 0.3


@dataclass(frozen=True)
class StatsParameters:
    """What to correlate with what, and how."""

    signals: tuple[str, ...] = DEFAULT_SIGNALS
    error: str = DEFAULT_ERROR
    catastrophic: float | None = None
    higher_is_better: frozenset[str] = field(default=HIGHER_IS_BETTER)
    seed: int = 0
    n_bootstrap: int = N_BOOTSTRAP


@dataclass(frozen=True)
class Sample:
    """One capture's complete (signal, error) pairs."""

    name: str
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    n_dropped: int


def sample(capture: Capture, signal: str, error: str) -> Sample:
    """The rows of a capture where both the signal and the error are present."""
    x, y = capture.numeric(signal), capture.numeric(error)
    keep = np.isfinite(x) & np.isfinite(y)
    return Sample(capture.name, x[keep], y[keep], int((~keep).sum()))


def capture_entry(s: Sample, correlation: Correlation) -> dict[str, Any]:
    """The JSON entry of one capture."""
    return {
        "name": s.name, "n": correlation.n, "n_dropped": s.n_dropped, "pearson_r": correlation.pearson_r,
        "pearson_ci": list(correlation.pearson_ci) if correlation.pearson_ci else None,
        "spearman_rho": correlation.spearman_rho, "min_detectable_r": min_detectable_r(correlation.n),
        "reason": correlation.reason,
    }


def random_effects(entries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The DL pool over the captures whose r and CI are defined, and why others are left out."""
    usable = [e for e in entries if e["pearson_ci"] is not None]
    excluded = [{"name": e["name"], "reason": e["reason"]} for e in entries if e["pearson_ci"] is None]
    block: dict[str, Any] = {"k": len(usable), "excluded": excluded, "re_r": None, "re_ci": None, "i2": None,
                             "tau2": None, "q": None, "hksj_ci": None, "re_reason": None}
    if len(usable) < 2:
        block["re_reason"] = (f"{len(usable)} capture(s) with a defined r and n >= {MIN_N_CI}: "
                              "a random-effects pool needs at least 2")
        return block
    pool = dersimonian_laird([e["pearson_r"] for e in usable], [e["n"] for e in usable])
    block.update({"re_r": pool.re_r, "re_ci": list(pool.re_ci), "i2": pool.i2, "tau2": pool.tau2, "q": pool.q,
                  "hksj_ci": list(pool.hksj_ci)})
    if pool.k <= 5:
        block["re_reason"] = f"k = {pool.k}: DerSimonian-Laird tau^2 and I^2 are unstable at k <= 5 (read HKSJ)"
    return block


def discrimination(samples: Sequence[Sample], oriented: Sequence[NDArray[np.float64]],
                   params: StatsParameters) -> dict[str, Any]:
    """AUROC for error >= the catastrophic threshold, over every row of every capture."""
    assert params.catastrophic is not None
    scores = np.concatenate(oriented)
    labels = np.concatenate([s.y >= params.catastrophic for s in samples])
    result = auroc_with_ci(scores, labels, seed=params.seed, n_resamples=params.n_bootstrap)
    reason = result.reason
    if result.auroc is not None and np.ptp(scores) == 0:
        reason = "the signal is constant: it cannot separate anything (AUROC 0.5 = blind)"
    return {"auroc": result.auroc, "auroc_ci": list(result.auroc_ci) if result.auroc_ci else None,
            "n_catastrophic": result.n_catastrophic, "n_acceptable": result.n_acceptable, "auroc_reason": reason}


def analyse_signal(captures: Sequence[Capture], signal: str, params: StatsParameters) -> dict[str, Any]:
    """Every statistic for one signal against the error column."""
    samples = [sample(c, signal, params.error) for c in captures]
    entries = [capture_entry(s, correlate(s.x, s.y, signal, params.error)) for s in samples]
    naive = correlate(np.concatenate([s.x for s in samples]), np.concatenate([s.y for s in samples]),
                      signal, params.error)
    direction = -1.0 if signal in params.higher_is_better else 1.0
    oriented = [direction * s.x for s in samples]
    ranking = ranking_accuracy(list(zip(oriented, [s.y for s in samples], strict=True)))
    record: dict[str, Any] = {
        "signal": signal, "error": params.error,
        "orientation": "lower is worse" if direction < 0 else "higher is worse",
        "captures": entries, "n_total": naive.n, "naive_r": naive.pearson_r,
        "naive_ci": list(naive.pearson_ci) if naive.pearson_ci else None, "naive_spearman_rho": naive.spearman_rho,
        "naive_reason": naive.reason,
        **random_effects(entries),
        "min_detectable_r": min_detectable_r(naive.n), "n_for_r_0_3": n_for_r(REFERENCE_R),
        "ranking_accuracy": ranking.accuracy, "ranking_pairs": ranking.n_pairs,
    }
    if params.catastrophic is not None:
        record.update(discrimination(samples, oriented, params))
    return record


def degenerate_notes(records: Sequence[dict[str, Any]]) -> list[str]:
    """Plain statements of every undefined statistic (the saturation case above all)."""
    notes = []
    for record in records:
        for entry in record["captures"]:
            if entry["pearson_r"] is None:
                notes.append(f"{record['signal']} in {entry['name']}: {entry['reason']}")
        if record["naive_r"] is None:
            notes.append(f"{record['signal']} pooled: {record['naive_reason']}")
    return notes


def stats_tables(paths: Sequence[Path], params: StatsParameters) -> Result:
    """The ``stats`` result for sweep tables (one capture each, or a ``capture`` column)."""
    require_statsmodels("stats")
    captures = load_captures(paths)
    require_columns(captures, [*params.signals, params.error])
    records = [analyse_signal(captures, signal, params) for signal in params.signals]
    summary: dict[str, Any] = {
        "error": params.error, "signals": list(params.signals), "n_captures": len(captures),
        "captures": [c.name for c in captures], "n_rows": sum(c.n_rows for c in captures),
        "catastrophic_m": params.catastrophic,
        "headline": {r["signal"]: {k: r.get(k) for k in ("naive_r", "re_r", "hksj_ci", "auroc", "ranking_accuracy")}
                     for r in records},
    }
    parameters = {k: v for k, v in asdict(params).items() if k != "higher_is_better"}
    parameters["higher_is_better"] = sorted(params.higher_is_better & set(params.signals))
    return Result(command="stats", inputs={"tables": [str(p) for p in paths]}, parameters=parameters,
                  status=STATUS_OK, summary=summary, rows_key="signals", rows=records,
                  notes=degenerate_notes(records))
