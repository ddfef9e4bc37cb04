"""Seven-parameter similarity fits (Umeyama, via pycolmap) and residual statistics.

The fit is ``pycolmap.estimate_sim3d`` (COLMAP's ``SimilarityTransformEstimator``: the
closed-form least-squares Umeyama solution, no RANSAC). The robust refit drops the
worst 20% of points by residual and fits again on the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError, NoEvaluableViewsError
from colmap_holdout.holdout.metrics import percentile

Array = NDArray[np.float64]

MIN_POINTS = 3
ROBUST_DROP_FRACTION = 0.20


@dataclass(frozen=True)
class Similarity:
    """``y = scale * R x + t``."""

    scale: float
    rotation: Array
    translation: Array

    def apply(self, points: Array) -> Array:
        """Transform (n, 3) points."""
        return self.scale * np.asarray(points, dtype=np.float64) @ self.rotation.T + self.translation

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON."""
        return {"scale": self.scale, "rotation": self.rotation.tolist(), "translation": self.translation.tolist()}


def as_points(points: Array, what: str) -> Array:
    """An (n, 3) float array of finite values, or bad input."""
    array = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(array)):
        raise BadInputError(f"{what}: non-finite coordinates")
    return array


def fit_similarity(source: Array, target: Array, what: str = "similarity fit") -> Similarity:
    """Least-squares similarity ``target ~ S(source)``; needs 3 non-collinear point pairs."""
    src = as_points(source, what)
    tgt = as_points(target, what)
    if len(src) != len(tgt):
        raise ValueError("source and target differ in length")
    if len(src) < MIN_POINTS:
        raise BadInputError(f"{what}: a similarity needs at least {MIN_POINTS} common points, got {len(src)}")
    spread = np.linalg.svd(src - src.mean(axis=0), compute_uv=False)
    if not spread[0] > 0 or spread[1] <= 1e-9 * spread[0]:
        raise BadInputError(f"{what}: the points are coincident or collinear; the similarity is undetermined")
    sim = pycolmap.estimate_sim3d(src, tgt)
    if sim is None and len(src) == MIN_POINTS:
        return fit_three_off_origin(src, tgt, what)
    if sim is None:
        raise BadInputError(f"{what}: the similarity estimate failed (degenerate points)")
    return Similarity(float(sim.scale), np.asarray(sim.rotation.matrix(), dtype=np.float64),
                      np.asarray(sim.translation, dtype=np.float64).reshape(3))


def fit_three_off_origin(src: Array, tgt: Array, what: str) -> Similarity:
    """The fit of exactly three pairs, moved off the origin first.

    COLMAP's estimator returns nothing for three points whose plane holds the origin (as
    when the median GNSS position, the local frame's origin, is one of them). Shifting
    each set along its plane's normal and shifting back gives the same least-squares fit.
    """
    def shift(points: Array) -> Array:
        normal = np.linalg.svd(points - points.mean(axis=0))[2][2]
        return normal * (1.0 + float(np.abs(points).max()))
    a, b = shift(src), shift(tgt)
    sim = pycolmap.estimate_sim3d(src + a, tgt + b)
    if sim is None:
        raise BadInputError(f"{what}: the similarity estimate failed (degenerate points)")
    rotation = np.asarray(sim.rotation.matrix(), dtype=np.float64)
    translation = np.asarray(sim.translation, dtype=np.float64).reshape(3) + float(sim.scale) * rotation @ a - b
    return Similarity(float(sim.scale), rotation, translation)


def residual_vectors(similarity: Similarity, source: Array, target: Array) -> Array:
    """``S(source) - target`` per point, (n, 3). Non-finite residuals fail closed: never a fit."""
    residuals = similarity.apply(source) - np.asarray(target, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(residuals)):
        raise NoEvaluableViewsError("the similarity fit gave non-finite residuals: there is no accuracy figure")
    return residuals


def size_fields(name: str, vector: Array | None) -> dict[str, float | None]:
    """3D, horizontal and vertical size of one ENU vector (metres): ``{name}_m``, ``{name}_h_m``, ``{name}_v_m``."""
    keys = (f"{name}_m", f"{name}_h_m", f"{name}_v_m")
    if vector is None:
        return dict.fromkeys(keys)
    return dict(zip(keys, (float(np.linalg.norm(vector)), float(np.linalg.norm(vector[:2])), float(vector[2])),
                    strict=True))


def residual_fields(vector: Array | None, prefix: str = "") -> dict[str, float | None]:
    """One ENU residual's sizes, keyed ``{prefix}residual_m``, ``{prefix}residual_h_m``, ``{prefix}residual_v_m``."""
    return size_fields(f"{prefix}residual", vector)


def vector_fields(name: str, vector: Array) -> dict[str, Any]:
    """:func:`size_fields` and the vector itself (``{name}_enu_m``)."""
    return {**size_fields(name, vector), f"{name}_enu_m": np.asarray(vector).tolist()}


def rms(values: Array) -> float | None:
    """Root mean square of a 1-D array; None when empty."""
    values = np.asarray(values, dtype=np.float64)
    return float(math.sqrt(np.mean(values ** 2))) if values.size else None


@dataclass(frozen=True)
class ResidualStats:
    """RMSE, median, p90 and max of 3D residuals, with the horizontal/vertical RMSE split.

    The residual vectors are in a frame whose third axis is up (ENU), so the horizontal
    part is the first two components and the vertical part the third.
    """

    n: int
    rmse: float | None
    median: float | None
    p90: float | None
    max: float | None
    rmse_h: float | None
    rmse_v: float | None

    @classmethod
    def of(cls, vectors: Array) -> ResidualStats:
        """Statistics of (n, 3) residual vectors."""
        vectors = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
        norms = np.linalg.norm(vectors, axis=1)
        return cls(
            n=len(vectors),
            rmse=rms(norms),
            median=percentile(norms.tolist(), 50),
            p90=percentile(norms.tolist(), 90),
            max=float(norms.max()) if len(norms) else None,
            rmse_h=rms(np.linalg.norm(vectors[:, :2], axis=1)),
            rmse_v=rms(vectors[:, 2]),
        )


def stats_fields(stats: ResidualStats, prefix: str = "") -> dict[str, Any]:
    """``rmse_m``, ``median_m``, ``p90_m``, ``max_m``, ``rmse_h_m``, ``rmse_v_m`` (each after ``prefix``)."""
    return {f"{prefix}rmse_m": stats.rmse, f"{prefix}median_m": stats.median, f"{prefix}p90_m": stats.p90,
            f"{prefix}max_m": stats.max, f"{prefix}rmse_h_m": stats.rmse_h, f"{prefix}rmse_v_m": stats.rmse_v}


def robust_keep_count(n: int, drop_fraction: float = ROBUST_DROP_FRACTION) -> int:
    """Points kept by the robust refit: ``n - round(drop_fraction * n)``, at least 3."""
    return max(MIN_POINTS, n - round(drop_fraction * n))


@dataclass(frozen=True)
class RobustRefit:
    """The refit on the best-fitting points and its residuals on them."""

    similarity: Similarity
    kept: NDArray[np.bool_]
    stats: ResidualStats


def robust_refit(source: Array, target: Array, first: Similarity,
                 drop_fraction: float = ROBUST_DROP_FRACTION) -> RobustRefit:
    """Drop the points with the largest residuals under ``first``, refit, and report the rest."""
    src = np.asarray(source, dtype=np.float64).reshape(-1, 3)
    tgt = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    norms = np.linalg.norm(residual_vectors(first, src, tgt), axis=1)
    order = np.argsort(norms, kind="stable")
    kept = np.zeros(len(src), dtype=bool)
    kept[order[: robust_keep_count(len(src), drop_fraction)]] = True
    refit = fit_similarity(src[kept], tgt[kept], "robust refit")
    return RobustRefit(refit, kept, ResidualStats.of(residual_vectors(refit, src[kept], tgt[kept])))
