"""Survey statistics of residual vectors (SPEC "Survey-grade accuracy", "Survey statistics").

The figures a surveyor reports for a set of checkpoints (GCPs, or cameras against
GNSS): per-axis bias, sigma and RMSE; RMSE_H, RMSE_V and RMSE_3D (ASPRS Edition 2,
2023); NSSDA 95% (FGDC-STD-007.3-1998); CE90 and LE90, parametric and empirical. Each
residual is the model's position minus the reference position, in ENU metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.sim3 import rms
from colmap_holdout.holdout.metrics import percentile

#: NSSDA's circular-error factor (1.7308 = 2.4477 / sqrt 2) and its vertical factor.
NSSDA_H_FACTOR = 1.7308
NSSDA_ELLIPTICAL_FACTOR = 2.4477
NSSDA_V_FACTOR = 1.9600
#: RMSE_min / RMSE_max range in which NSSDA's circular approximation holds.
NSSDA_RATIO_RANGE = (0.6, 1.0)
CE90_FACTOR = 1.5175
LE90_FACTOR = 1.6449
#: Checkpoint counts below which the standards' minimums are not met.
NSSDA_MIN_POINTS = 20
ASPRS_MIN_POINTS = 30
#: Below this many points the empirical 90th percentiles are the maxima.
EMPIRICAL_MIN_POINTS = 10
AXES = ("e", "n", "u")
DIRECTIONS = {"e": ("east", "west"), "n": ("north", "south"), "u": ("up", "down")}


@dataclass(frozen=True)
class SurveyStatistics:
    """One set of residual vectors summarised as a survey report does."""

    n: int
    mean_e: float | None
    mean_n: float | None
    mean_u: float | None
    std_e: float | None
    std_n: float | None
    std_u: float | None
    rmse_e: float | None
    rmse_n: float | None
    rmse_u: float | None
    rmse_h: float | None
    rmse_v: float | None
    rmse_3d: float | None
    max_h: float | None
    max_v: float | None
    nssda_h95: float | None
    nssda_v95: float | None
    nssda_h_method: str | None
    ce90: float | None
    le90: float | None
    ce90_empirical: float | None
    le90_empirical: float | None
    product_rmse_h: float | None = None
    product_rmse_v: float | None = None
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        return asdict(self)


def nssda_horizontal(rmse_e: float, rmse_n: float, rmse_h: float) -> tuple[float, str]:
    """NSSDA 95% horizontal accuracy and the method used for it."""
    low, high = sorted((rmse_e, rmse_n))
    ratio = low / high if high > 0 else 1.0
    if NSSDA_RATIO_RANGE[0] <= ratio <= NSSDA_RATIO_RANGE[1]:
        return NSSDA_H_FACTOR * rmse_h, "circular"
    return NSSDA_ELLIPTICAL_FACTOR * 0.5 * (rmse_e + rmse_n), "elliptical approximation"


def empirical_90(values: NDArray[np.float64]) -> float | None:
    """The 90th percentile, or the maximum below ten values."""
    if not values.size:
        return None
    if values.size < EMPIRICAL_MIN_POINTS:
        return float(values.max())
    return percentile(values.tolist(), 90)


def survey_warnings(stats: dict[str, Any], vectors: NDArray[np.float64], what: str) -> list[str]:
    """Counts below the standards' minimums, the NSSDA method note, and systematic offsets."""
    n = len(vectors)
    warnings = []
    if n < NSSDA_MIN_POINTS:
        warnings.append(f"{what}: {n} points, below the NSSDA minimum of {NSSDA_MIN_POINTS}")
    if n < ASPRS_MIN_POINTS:
        warnings.append(f"{what}: {n} points, below the ASPRS Edition 2 minimum of {ASPRS_MIN_POINTS}")
    if stats["nssda_h_method"] == "elliptical approximation":
        warnings.append(f"{what}: RMSE_min / RMSE_max is outside 0.6-1.0, so nssda_h95 is the elliptical "
                        "approximation; the standard asks for a rigorous method")
    for axis in AXES:
        mean, rmse = stats[f"mean_{axis}"], stats[f"rmse_{axis}"]
        if mean is not None and rmse is not None and n > 1 and abs(mean) > 2 * rmse / math.sqrt(n):
            direction = DIRECTIONS[axis][0 if mean > 0 else 1]
            warnings.append(f"{what}: systematic offset of {abs(mean):.3g} m {direction} "
                            f"(|mean {axis.upper()}| > 2 RMSE / sqrt(n))")
    return warnings


def survey_statistics(vectors: Sequence[Sequence[float]] | NDArray[np.float64],
                      checkpoint_accuracy: tuple[float, float] | None = None,
                      what: str = "checkpoints") -> SurveyStatistics:
    """Survey statistics of (n, 3) ENU residual vectors in metres.

    ``checkpoint_accuracy`` is (H, V), the survey RMSE of the checkpoints themselves: with
    it, the ASPRS product accuracy ``sqrt(rmse^2 + H^2)`` (and likewise for V) is added.
    """
    array = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    n = len(array)
    stats: dict[str, Any] = {"n": n}
    for index, axis in enumerate(AXES):
        column = array[:, index]
        stats[f"mean_{axis}"] = float(column.mean()) if n else None
        stats[f"std_{axis}"] = float(column.std(ddof=1)) if n > 1 else None
        stats[f"rmse_{axis}"] = rms(column)
    horizontal = np.linalg.norm(array[:, :2], axis=1)
    vertical = np.abs(array[:, 2])
    if n:
        rmse_h = math.hypot(stats["rmse_e"], stats["rmse_n"])
        rmse_v = stats["rmse_u"]
        nssda_h, method = nssda_horizontal(stats["rmse_e"], stats["rmse_n"], rmse_h)
        stats.update(rmse_h=rmse_h, rmse_v=rmse_v, rmse_3d=math.hypot(rmse_h, rmse_v),
                     max_h=float(horizontal.max()), max_v=float(vertical.max()),
                     nssda_h95=nssda_h, nssda_v95=NSSDA_V_FACTOR * rmse_v, nssda_h_method=method,
                     ce90=CE90_FACTOR * rmse_h, le90=LE90_FACTOR * rmse_v)
    else:
        stats.update(dict.fromkeys(("rmse_h", "rmse_v", "rmse_3d", "max_h", "max_v", "nssda_h95", "nssda_v95",
                                    "nssda_h_method", "ce90", "le90")))
    stats["ce90_empirical"] = empirical_90(horizontal)
    stats["le90_empirical"] = empirical_90(vertical)
    if checkpoint_accuracy is not None and n:
        stats["product_rmse_h"] = math.hypot(stats["rmse_h"], checkpoint_accuracy[0])
        stats["product_rmse_v"] = math.hypot(stats["rmse_v"], checkpoint_accuracy[1])
    return SurveyStatistics(**stats, warnings=survey_warnings(stats, array, what) if n else
                            [f"{what}: no points"])


#: How each ``survey_*`` summary block reads in a report (others fall back to their key).
SURVEY_TITLES = {
    "survey_gcp": "GCP checkpoints, after the fitted similarity (shape)",
    "survey_gcp_delivered": "GCP checkpoints, as delivered (no fit)",
    "survey_gcp_cv": "GCP cross-validation (each GCP out of sample, under the fit on the others)",
    "survey_delivered": "cameras against GNSS, as delivered (no fit)",
    "survey_consensus": "cameras against GNSS, consensus inliers (after the fitted similarity)",
    "survey_cv": "cameras against GNSS, cross-validated (each image out of sample)",
    "survey_surface": "3D points against the reference surface (dz only: the E, N and horizontal rows are zero)",
}
#: The axis rows of a survey table: label, then the block's mean / sigma / RMSE keys.
SURVEY_AXES = (("X / E error", "e"), ("Y / N error", "n"), ("Z / U error", "u"))


def survey_blocks(summary: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    """Every ``survey_*`` block of a summary as (key, title, block), known ones first."""
    keys = [key for key in SURVEY_TITLES if isinstance(summary.get(key), dict)]
    keys += sorted(key for key in summary if key.startswith("survey_") and key not in SURVEY_TITLES
                   and isinstance(summary[key], dict))
    return [(key, SURVEY_TITLES.get(key, key.removeprefix("survey_").replace("_", " ")), summary[key])
            for key in keys]


def metres(value: Any) -> str:
    """A survey figure in metres to the tenth of a millimetre, as survey reports print them; None is a dash."""
    if value is None:
        return "-"
    text = f"{value:.4f}"
    return "0.0000" if text == "-0.0000" else text


def survey_axis_rows(block: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """(axis, mean (bias), sigma, RMS) per axis, in metres, as text."""
    return [(label, metres(block.get(f"mean_{axis}")), metres(block.get(f"std_{axis}")),
             metres(block.get(f"rmse_{axis}"))) for label, axis in SURVEY_AXES]


def survey_figure_rows(block: dict[str, Any]) -> list[tuple[str, Any]]:
    """The combined figures as (label, value): ASPRS RMSEs, NSSDA 95%, CE90/LE90, product accuracy, n."""
    def pair(*values: Any) -> str:
        return " / ".join(metres(v) for v in values)

    rows: list[tuple[str, Any]] = [
        ("n checkpoints", block.get("n")),
        ("RMSE_H / RMSE_V / RMSE_3D (m, ASPRS Ed. 2)",
         pair(block.get("rmse_h"), block.get("rmse_v"), block.get("rmse_3d"))),
        (f"NSSDA 95% horizontal / vertical (m, {block.get('nssda_h_method') or '-'})",
         pair(block.get("nssda_h95"), block.get("nssda_v95"))),
        ("CE90 / LE90 parametric (m)", pair(block.get("ce90"), block.get("le90"))),
        ("CE90 / LE90 empirical (m)", pair(block.get("ce90_empirical"), block.get("le90_empirical"))),
        ("max horizontal / vertical (m)", pair(block.get("max_h"), block.get("max_v"))),
    ]
    if block.get("product_rmse_h") is not None:
        rows.append(("product RMSE_H / RMSE_V (m, with checkpoint accuracy)",
                     pair(block.get("product_rmse_h"), block.get("product_rmse_v"))))
    return rows
