"""PNG figures of sweep tables, like the paper's Fig. (sparsity): signal against true error.

(a) ``confidence`` against the true error on a log x-axis: a flat line of points at
1.0 across a wide error range is the saturation. (b) The continuous
``median_rot_err_deg`` against the true error, both axes log. One colour per capture.
matplotlib is an optional extra (``colmap-holdout[plot]``); figures are drawn with the
Agg canvas directly (no pyplot, no global backend switch) and written atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.durable import write_atomic
from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.stats.analysis import DEFAULT_ERROR
from colmap_holdout.experiments.stats.table import Capture, require_columns
from colmap_holdout.meta import install_hint

DPI = 150
SIZE_IN = (6.4, 4.4)


@dataclass(frozen=True)
class Figure:
    """One figure: the signal on y, whether y is log-scaled, and the file name."""

    signal: str
    filename: str
    title: str
    log_y: bool


FIGURES = (
    Figure("confidence", "confidence_vs_error.png", "Hold-out confidence vs true error", log_y=False),
    Figure("median_rot_err_deg", "rot_err_vs_error.png", "Median hold-out rotation error vs true error", log_y=True),
)


@dataclass(frozen=True)
class Drawn:
    """A written figure and the points it could not show (missing, or not positive on a log axis)."""

    path: Path
    n_points: int
    n_left_out: int


def series(capture: Capture, figure: Figure, error: str) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """The points of one capture that the figure's axes can show, and how many it cannot."""
    x, y = capture.numeric(error), capture.numeric(figure.signal)
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0)
    if figure.log_y:
        keep &= y > 0
    return x[keep], y[keep], int((~keep).sum())


def new_figure(size_in: tuple[float, float]) -> Any:
    """A matplotlib figure on the Agg canvas (no pyplot); bad input without the ``plot`` extra."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure as MplFigure
    except ImportError:
        raise BadInputError(f"plot needs matplotlib (the 'plot' extra): {install_hint('plot')}") from None
    fig = MplFigure(figsize=size_in)
    FigureCanvasAgg(fig)
    return fig


def save_atomic(fig: Any, path: Path) -> None:
    """Render a figure to a PNG at ``path``, atomically and durably (``io/output.py``)."""
    write_atomic(path, lambda handle: fig.savefig(handle, format="png", dpi=DPI))


def draw(captures: Sequence[Capture], figure: Figure, folder: Path, error: str = DEFAULT_ERROR) -> Drawn:
    """Draw one figure of every capture into ``folder``."""
    fig = new_figure(SIZE_IN)
    ax = fig.add_subplot()
    shown = left_out = 0
    for index, capture in enumerate(captures):
        x, y, dropped = series(capture, figure, error)
        left_out += dropped
        shown += x.size
        order = np.argsort(x)
        ax.plot(x[order], y[order], marker="o", linestyle="-", linewidth=0.8, alpha=0.85,
                color=f"C{index % 10}", label=f"{capture.name} (n={x.size})")
    if shown == 0:
        raise BadInputError(f"nothing to plot for {figure.signal}: no row has a positive {error} "
                            f"and a {'positive' if figure.log_y else 'finite'} {figure.signal}")
    ax.set_xscale("log")
    if figure.log_y:
        ax.set_yscale("log")
    else:
        ax.set_ylim(-0.03, 1.05)
    ax.set_xlabel(f"true error: {error} (log scale)")
    ax.set_ylabel(figure.signal + (" (log scale)" if figure.log_y else ""))
    ax.set_title(figure.title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if left_out:
        ax.annotate(f"{left_out} row(s) not shown (missing or non-positive)", xy=(0.01, 0.01),
                    xycoords="axes fraction", fontsize=7, color="0.4")
    fig.tight_layout()
    path = folder / figure.filename
    save_atomic(fig, path)
    return Drawn(path, shown, left_out)


def plot_tables(captures: Sequence[Capture], folder: Path, error: str = DEFAULT_ERROR,
                figures: Sequence[Figure] = FIGURES) -> list[Drawn]:
    """Every figure whose signal column the tables have (bad input if they have none)."""
    wanted = [f for f in figures if all(c.has(f.signal) for c in captures)]
    if not wanted:
        raise BadInputError(f"the tables have none of the plotted columns: {', '.join(f.signal for f in figures)}")
    require_columns(captures, [error])
    return [draw(captures, figure, folder, error) for figure in wanted]


RANK_FILENAME = "variant_ranks.png"


def within_ranks(values: NDArray[np.float64], higher_is_better: bool) -> NDArray[np.float64]:
    """Ranks within one capture, 1 = best, ties at their mean rank (NaN stays NaN)."""
    from scipy.stats import rankdata

    ranks = np.full(values.shape, np.nan)
    keep = np.isfinite(values)
    if keep.any():
        ranks[keep] = rankdata(-values[keep] if higher_is_better else values[keep], method="average")
    return ranks


def draw_variant_ranks(captures: Sequence[Capture], folder: Path) -> Drawn:
    """Each signal's rank against the true rank per capture (variant tables): the ranking test, drawn.

    One panel per signal of :data:`colmap_holdout.experiments.stats.ranking.SIGNALS`; points
    on the diagonal are variants the signal ranks as the truth does.
    """
    from colmap_holdout.experiments.stats.ranking import SIGNALS, column, truth_of

    truths = [truth_of(c) for c in captures]
    if all(t is None for t in truths):
        raise BadInputError("nothing to plot: no capture has a true quality (true_mAA, gnss_mAA or error_m)")
    fig = new_figure((12.0, 6.4))
    axes = fig.subplots(2, 4).ravel()
    shown = left_out = 0
    most = max(c.n_rows for c in captures)
    for ax, (signal, higher) in zip(axes, SIGNALS, strict=False):
        for index, (capture, truth) in enumerate(zip(captures, truths, strict=True)):
            if truth is None:
                left_out += capture.n_rows
                continue
            x = within_ranks(truth.quality, True)
            y = within_ranks(column(capture, signal), higher)
            keep = np.isfinite(x) & np.isfinite(y)
            left_out += int((~keep).sum())
            shown += int(keep.sum())
            ax.plot(x[keep], y[keep], marker="o", linestyle="", alpha=0.8, color=f"C{index % 10}",
                    label=f"{capture.name} ({truth.column})")
        ax.plot([1, most], [1, most], color="0.6", linewidth=0.8, linestyle="--")
        ax.set_title(f"{signal} ({'higher' if higher else 'lower'} is better)", fontsize=8)
        ax.set_xlim(0.5, most + 0.5)
        ax.set_ylim(most + 0.5, 0.5)
        ax.set_xlabel("true rank (1 = best)", fontsize=7)
        ax.set_ylabel("signal rank", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    axes[-1].axis("off")
    axes[-1].legend(handles, labels, fontsize=7, loc="center")
    if left_out:
        axes[-1].annotate(f"{left_out} point(s) not shown (missing signal or truth)", xy=(0.0, 0.05),
                          xycoords="axes fraction", fontsize=7, color="0.4")
    fig.suptitle("Variant ranking: signal rank against true rank within each capture", fontsize=10)
    fig.tight_layout()
    path = folder / RANK_FILENAME
    save_atomic(fig, path)
    return Drawn(path, shown, left_out)
