"""The shape of the camera residuals: what the disagreement with GNSS looks like (SPEC, same section).

Over the consensus residuals (model minus GNSS, ENU metres) of every image with GNSS, in
capture order:

- **runs**: maximal sequences of 3 or more consecutive outliers; a run is ``smooth`` when
  its residual magnitudes change monotonically and no step between consecutive residual
  vectors exceeds half the range of those magnitudes (for a run of 3, the range) (drift,
  a converging fix, a bend);
- **time correlation**: ``residual_autocorr_enu``, the lag-1 autocorrelation of the inliers'
  residual components;
- **timing offset**: ``along_m = -speed * dt`` through the origin over the inliers, the
  velocity being the central difference of the neighbours' GNSS positions;
- **dome**: the inliers' vertical residual ``u = a + b * rho^2`` about the centroid of their
  GNSS positions; ``dome_m = b * max(rho)^2``.

:func:`residual_shapes` is a pure function on arrays; it never changes a fit or a verdict.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.cameras.consensus import Consensus
from colmap_holdout.accuracy.gnss.capture_time import CaptureTimes

Array = NDArray[np.float64]

#: A run is this many consecutive outliers or more.
MIN_RUN = 3
#: The timing offset and the dome need this many inliers.
MIN_SHAPE_INLIERS = 8
#: A timing offset or a dome is significant beyond this many standard errors.
SIGNIFICANT_T = 3.0
ORDER_TIME = "capture_time"
ORDER_NAME = "name"
SMOOTH_RUN_MEANING = ("the signature of a GNSS fix drifting or still converging after start-up, or of a model "
                      "bent at that part of the flight; GCPs or a barometric altitude tell them apart")


@dataclass(frozen=True)
class Run:
    """Consecutive outliers in capture order: positions ``start`` to ``stop - 1`` of the order."""

    names: tuple[str, ...]
    start: int
    residual_m: tuple[float, float]
    residual_v_m: tuple[float, float]
    smooth: bool

    def to_dict(self) -> dict[str, Any]:
        """The run as JSON: first and last names, count, residuals (total, vertical) at either end."""
        return {"first": self.names[0], "last": self.names[-1], "count": len(self.names), "names": list(self.names),
                "first_order": self.start, "residual_first_m": self.residual_m[0],
                "residual_last_m": self.residual_m[1], "residual_v_first_m": self.residual_v_m[0],
                "residual_v_last_m": self.residual_v_m[1], "smooth": self.smooth}


@dataclass(frozen=True)
class LineFit:
    """A least-squares slope (through the origin, or with an intercept) and its standard error."""

    slope: float | None
    se: float | None
    n: int
    reason: str | None = None

    @property
    def t(self) -> float | None:
        """slope / se (infinite for an exact non-zero slope; None without a fit)."""
        if self.slope is None or self.se is None:
            return None
        if self.se > 0:
            return self.slope / self.se
        return 0.0 if self.slope == 0 else math.copysign(math.inf, self.slope)

    @property
    def significant(self) -> bool:
        """``|slope| > 3 se``; never without a fit."""
        t = self.t
        return t is not None and abs(t) > SIGNIFICANT_T


@dataclass(frozen=True)
class ResidualShapes:
    """Every shape, the capture order it was read in, and the per-image figures behind the drawings."""

    order: list[int]
    order_from: str
    order_note: str | None
    runs: list[Run]
    autocorr_enu: list[float | None] | None
    timing: LineFit
    dome: LineFit
    dome_rho_max_m: float | None
    speed_median_m_s: float | None
    along_m: Array = field(repr=False)
    speed_m_s: Array = field(repr=False)
    rho_m: Array = field(repr=False)

    @property
    def dome_m(self) -> float | None:
        """``b * max(rho)^2``: the block's edge above its centre relative to GNSS (metres)."""
        if self.dome.slope is None or self.dome_rho_max_m is None:
            return None
        return self.dome.slope * self.dome_rho_max_m ** 2

    @property
    def antenna_offset_m(self) -> float | None:
        """The lever arm along the airframe that leaves the same shape at the median speed (metres)."""
        if self.timing.slope is None or self.speed_median_m_s is None:
            return None
        return self.timing.slope * self.speed_median_m_s

    def summary(self) -> dict[str, Any]:
        """The ``shapes`` block of align's summary (SPEC's names)."""
        return {
            "order_from": self.order_from, "order_note": self.order_note,
            "runs": [run.to_dict() for run in self.runs], "n_runs": len(self.runs),
            "n_smooth_runs": sum(run.smooth for run in self.runs),
            "residual_autocorr_enu": self.autocorr_enu,
            "timing_offset_s": self.timing.slope, "timing_offset_se_s": self.timing.se,
            "timing_offset_significant": self.timing.significant, "n_timing": self.timing.n,
            "timing_reason": self.timing.reason, "speed_median_m_s": self.speed_median_m_s,
            "antenna_offset_m": self.antenna_offset_m,
            "dome_m": self.dome_m, "dome_t": self.dome.t, "dome_significant": self.dome.significant,
            "n_dome": self.dome.n, "dome_reason": self.dome.reason, "dome_rho_max_m": self.dome_rho_max_m,
        }

    def rows(self) -> list[dict[str, Any]]:
        """Per image (input order): its place in capture order, ``along_m``, ``speed_m_s`` and ``rho_m``."""
        place = np.empty(len(self.order), dtype=int)
        place[np.asarray(self.order, dtype=int)] = np.arange(len(self.order))
        columns = [finite_or_none(values) for values in (self.along_m, self.speed_m_s, self.rho_m)]
        return [{"capture_order": p, "along_m": a, "speed_m_s": v, "rho_m": r}
                for p, a, v, r in zip(place.tolist(), *columns, strict=True)]


def finite_or_none(values: Array) -> list[float | None]:
    """Floats for JSON, None for NaN."""
    return [value if math.isfinite(value) else None for value in values.tolist()]


def capture_order(names: Sequence[str], times: Sequence[float | None] | None) -> tuple[list[int], str, str | None]:
    """Indices in capture time order (ties by name), or in name order when any time is missing, and a note."""
    by_name = np.argsort(np.asarray(names, dtype=str), kind="stable")
    if times is None:
        return by_name.tolist(), ORDER_NAME, "no capture times: images ordered by name"
    seconds = np.array([math.nan if t is None else t for t in times], dtype=np.float64)
    missing = sorted(names[i] for i in np.flatnonzero(~np.isfinite(seconds)).tolist())
    if missing:
        return by_name.tolist(), ORDER_NAME, (f"{len(missing)} of {len(names)} images have no capture time "
                                              f"({', '.join(missing[:3])}): images ordered by name")
    rank = np.empty(len(names), dtype=int)
    rank[by_name] = np.arange(len(names))
    return np.lexsort((rank, seconds)).tolist(), ORDER_TIME, None


def is_smooth(vectors: Array) -> bool:
    """Magnitudes monotonic along the run, and no step between consecutive vectors above half their range.

    For a run of 3 no step may exceed the range: an evenly drifting fix's two steps are
    exactly half of it, the boundary itself.
    """
    norms = np.linalg.norm(vectors, axis=1)
    steps = np.diff(norms)
    if not (np.all(steps >= 0) or np.all(steps <= 0)):
        return False
    jumps = np.linalg.norm(np.diff(vectors, axis=0), axis=1)
    share = 1.0 if len(vectors) == MIN_RUN else 0.5
    return bool(np.all(jumps <= share * (norms.max() - norms.min())))


def outlier_spans(outliers: NDArray[np.bool_], order: Sequence[int]) -> list[tuple[int, int]]:
    """Every maximal sequence of at least :data:`MIN_RUN` outliers consecutive in ``order``: (start, stop) places."""
    spans: list[tuple[int, int]] = []
    flags = [*outliers[np.asarray(order, dtype=int)].tolist(), False]
    start = None
    for place, flag in enumerate(flags):
        if flag and start is None:
            start = place
        elif not flag and start is not None:
            if place - start >= MIN_RUN:
                spans.append((start, place))
            start = None
    return spans


def find_runs(names: Sequence[str], vectors: Array, outliers: NDArray[np.bool_], order: Sequence[int]) -> list[Run]:
    """Every maximal sequence of at least :data:`MIN_RUN` outliers consecutive in ``order``."""
    runs: list[Run] = []
    for start, stop in outlier_spans(outliers, order):
        members = list(order[start:stop])
        run_vectors = vectors[members]
        norms = np.linalg.norm(run_vectors, axis=1)
        runs.append(Run(tuple(names[i] for i in members), start, (float(norms[0]), float(norms[-1])),
                        (float(run_vectors[0, 2]), float(run_vectors[-1, 2])), is_smooth(run_vectors)))
    return runs


def lag1_autocorr(values: Array) -> float | None:
    """Lag-1 autocorrelation of a series about its mean; None below 3 values or for a constant series."""
    if len(values) < 3:
        return None
    centred = values - values.mean()
    energy = float(centred @ centred)
    return float(centred[:-1] @ centred[1:]) / energy if energy > 0 else None


def velocities(enu: Array, times: Array, order: Sequence[int]) -> Array:
    """Per image (input order): the central difference of its capture-order neighbours' GNSS positions.

    NaN at either end of the flight and where the neighbours share a time.
    """
    result = np.full(enu.shape, np.nan)
    ordered = np.asarray(order, dtype=int)
    if len(ordered) < 3:
        return result
    before, after = ordered[:-2], ordered[2:]
    span = times[after] - times[before]
    ok = span > 0
    result[ordered[1:-1][ok]] = (enu[after[ok]] - enu[before[ok]]) / span[ok, None]
    return result


def slope_through_origin(x: Array, y: Array) -> LineFit:
    """``y = k x`` by least squares, with the standard error of k."""
    n = len(x)
    sxx = float(x @ x)
    if n < 2 or sxx <= 0:
        return LineFit(None, None, n, "no spread in the regressor")
    k = float(x @ y) / sxx
    rest = y - k * x
    return LineFit(k, math.sqrt(float(rest @ rest) / (n - 1) / sxx), n)


def slope_with_intercept(x: Array, y: Array) -> LineFit:
    """``y = a + b x`` by least squares, with the standard error of b."""
    n = len(x)
    centred = x - x.mean()
    sxx = float(centred @ centred)
    if n < 3 or sxx <= 0:
        return LineFit(None, None, n, "no spread in the regressor")
    b = float(centred @ (y - y.mean())) / sxx
    rest = (y - y.mean()) - b * centred
    return LineFit(b, math.sqrt(float(rest @ rest) / (n - 2) / sxx), n)


def timing_fit(vectors: Array, velocity: Array, inliers: NDArray[np.bool_],
               has_times: bool) -> tuple[LineFit, Array, Array]:
    """``along_m = -speed * dt`` over the inliers with a velocity; also every image's along_m and speed.

    Without capture times there is no velocity: no fit, and NaN for every along_m and speed.
    """
    if not has_times:
        unknown = np.full(len(vectors), np.nan)
        return LineFit(None, None, 0, "no capture times: the velocity needs them"), unknown, unknown.copy()
    speed = np.linalg.norm(velocity, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        along = np.einsum("ij,ij->i", vectors, velocity) / speed
    along[~(speed > 0)] = np.nan
    usable = inliers & np.isfinite(along)
    n = int(usable.sum())
    if n < MIN_SHAPE_INLIERS:
        return LineFit(None, None, n, f"{n} inliers with a velocity: the timing offset needs "
                                      f"{MIN_SHAPE_INLIERS}"), along, speed
    fit = slope_through_origin(-speed[usable], along[usable])
    return fit, along, speed


def dome_fit(vectors: Array, enu: Array, inliers: NDArray[np.bool_]) -> tuple[LineFit, float | None, Array]:
    """``u = a + b rho^2`` over the inliers; also ``max(rho)`` and every image's rho about the inliers' centroid."""
    n = int(inliers.sum())
    if n < MIN_SHAPE_INLIERS:
        return (LineFit(None, None, n, f"{n} inliers: the dome needs {MIN_SHAPE_INLIERS}"), None,
                np.full(len(enu), np.nan))
    centroid = enu[inliers, :2].mean(axis=0)
    rho = np.linalg.norm(enu[:, :2] - centroid, axis=1)
    fit = slope_with_intercept(rho[inliers] ** 2, vectors[inliers, 2])
    return fit, float(rho[inliers].max()), rho


def residual_shapes(names: Sequence[str], vectors: Array, enu: Array, times: Sequence[float | None] | None,
                    outliers: NDArray[np.bool_]) -> ResidualShapes:
    """Every shape of the residual vectors (model minus GNSS, ENU m) of the images with GNSS positions ``enu``."""
    vectors = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    enu = np.asarray(enu, dtype=np.float64).reshape(-1, 3)
    outliers = np.asarray(outliers, dtype=np.bool_).reshape(len(vectors))
    inliers = ~outliers
    order, order_from, note = capture_order(names, times)
    has_times = order_from == ORDER_TIME
    seconds = np.array(times if has_times else range(len(names)), dtype=np.float64)
    ordered = np.asarray(order, dtype=int)
    ordered_inliers = ordered[inliers[ordered]]
    autocorr = [lag1_autocorr(vectors[ordered_inliers, axis]) for axis in range(3)] if len(ordered_inliers) else None
    timing, along, speed = timing_fit(vectors, velocities(enu, seconds, order), inliers, has_times)
    dome, rho_max, rho = dome_fit(vectors, enu, inliers)
    used = inliers & np.isfinite(along)
    speed_median = float(np.median(speed[used])) if has_times and used.any() else None
    return ResidualShapes(order, order_from, note, find_runs(names, vectors, outliers, order), autocorr, timing,
                          dome, rho_max, speed_median, along, speed, rho)


def consensus_shapes(consensus: Consensus, names: Sequence[str], enu: Array,
                     times: CaptureTimes) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The ``shapes`` summary block and per-image rows of a consensus fit (a reason instead without one)."""
    if consensus.vectors is None:
        empty = {"capture_order": None, "capture_time_s": None, "along_m": None, "speed_m_s": None, "rho_m": None}
        return {"reason": "no consensus fit"}, [dict(empty) for _ in names]
    shapes = residual_shapes(names, consensus.vectors, enu, times.of(names), ~consensus.inliers)
    ordered_by_time = shapes.order_from == ORDER_TIME
    block = {**shapes.summary(), "times_from": times.source if ordered_by_time else None}
    rows = [{**row, "capture_time_s": times.by_name.get(name) if ordered_by_time else None}
            for name, row in zip(names, shapes.rows(), strict=True)]
    return block, rows


def run_line(run: dict[str, Any]) -> str:
    """One run in words; a smooth one with what it is the signature of."""
    ends = (f"residual {run['residual_first_m']:.1f} m to {run['residual_last_m']:.1f} m (vertical "
            f"{run['residual_v_first_m']:+.1f} m to {run['residual_v_last_m']:+.1f} m)")
    if run["smooth"]:
        return (f"a smooth run of {run['count']} outliers in capture order, {run['first']} to {run['last']}, "
                f"{ends}: {SMOOTH_RUN_MEANING}")
    return f"a run of {run['count']} outliers in capture order, {run['first']} to {run['last']}, {ends}"


def timing_line(shapes: dict[str, Any]) -> str:
    """The significant timing offset in words, with the lever arm that would look the same."""
    dt, se, arm = shapes["timing_offset_s"], shapes["timing_offset_se_s"], shapes["antenna_offset_m"]
    verb = "lag" if dt > 0 else "lead"
    place = "ahead of" if arm > 0 else "behind"
    return (f"the GNSS tags {verb} the exposures by {abs(dt):.2f} ± {se:.2f} s (or the antenna sits "
            f"{abs(arm):.1f} m {place} the camera along the airframe)")


def dome_line(shapes: dict[str, Any]) -> str:
    """The significant dome in words."""
    dome = shapes["dome_m"]
    return (f"the block is {'dome' if dome > 0 else 'bowl'}-shaped: its edge sits {abs(dome):.1f} m "
            f"{'above' if dome > 0 else 'below'} GNSS relative to its centre (dome_t {shapes['dome_t']:.1f}; "
            "a mis-estimated radial distortion leaves this shape)")


def smooth_run_parts(summary: dict[str, Any]) -> tuple[list[str], list[tuple[str, float]]]:
    """An align summary's outliers as the smooth runs in words, and the other outliers (name, residual)."""
    runs = [run for run in (summary.get("shapes") or {}).get("runs", []) if run["smooth"]]
    in_runs = {name for run in runs for name in run["names"]}
    alone = [(name, value) for name, value in zip(summary["outliers"], summary["outlier_residuals_m"], strict=True)
             if name not in in_runs]
    return [run_line(run) for run in runs], alone


def shape_warnings(shapes: dict[str, Any] | None) -> list[str]:
    """The significant timing offset and dome, each as one warning line (none without a shapes block)."""
    if not shapes or shapes.get("reason"):
        return []
    lines = []
    if shapes.get("timing_offset_significant"):
        lines.append(timing_line(shapes))
    if shapes.get("dome_significant"):
        lines.append(dome_line(shapes))
    return lines


def figure_line(name: str, figure: str | None, significant: bool, reason: str | None) -> str:
    """``name figure: significant`` (or not), or ``name: none (reason)`` without a figure."""
    if figure is None:
        return f"{name}: none ({reason})"
    return f"{name} {figure}: {'significant' if significant else 'not significant'}"


def shape_lines(shapes: dict[str, Any] | None) -> list[str]:
    """Every shape figure in words (for align's reading): order, runs, autocorrelation, timing, dome."""
    if not shapes:
        return []
    if shapes.get("reason"):
        return [f"residual shapes: none ({shapes['reason']})"]
    order = "capture time" if shapes["order_from"] == ORDER_TIME else f"name ({shapes['order_note']})"
    lines = [f"residual shapes, in order of {order}:"]
    lines += [run_line(run) for run in shapes["runs"] if not run["smooth"]]  # smooth ones head the outliers
    autocorr = shapes.get("residual_autocorr_enu")
    if autocorr:
        lines.append("lag-1 autocorrelation of the inliers' residuals (E, N, U): "
                     + ", ".join("-" if value is None else f"{value:+.2f}" for value in autocorr))
    timing = dome = None
    if shapes["timing_offset_s"] is not None:
        timing = (f"{shapes['timing_offset_s']:+.3f} ± {shapes['timing_offset_se_s']:.3f} s over "
                  f"{shapes['n_timing']} inliers (median speed {shapes['speed_median_m_s']:.1f} m/s)")
    if shapes["dome_m"] is not None:
        dome = (f"{shapes['dome_m']:+.2f} m at {shapes['dome_rho_max_m']:.0f} m from the centre "
                f"(dome_t {shapes['dome_t']:+.1f}) over {shapes['n_dome']} inliers")
    lines.append(figure_line("timing offset", timing, shapes["timing_offset_significant"], shapes["timing_reason"]))
    lines.append(figure_line("dome", dome, shapes["dome_significant"], shapes["dome_reason"]))
    return lines + shape_warnings(shapes)
