"""The consensus fit: which cameras agree with their GNSS positions (SPEC "Survey-grade accuracy").

A least-squares similarity bends toward a far-off camera (leverage), so that camera's own
residual looks small and every other camera looks wrong. The consensus fit instead takes
the LO-RANSAC similarity (``pycolmap.estimate_sim3d_robust``, seeded) from the camera
centres to the GNSS positions with the inlier threshold ``T = 5 * sigma``, then refits by
least squares on the inliers and re-takes the inliers under the refit until the set is
stable (at most :data:`MAX_ROUNDS` rounds). An outlier is a camera more than T from its
GNSS position under that fit: the camera or its GNSS tag is wrong, and the tool cannot
tell which.

sigma is the per-axis GNSS accuracy of the capture: by default the median over the
images of ``max(RtkStdLat, RtkStdLon, RtkStdHgt)`` where DJI XMP gives it, else the
class figure (RTK fixed 0.05 m, RTK float 0.5 m, consumer or unknown 5 m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.accuracy.gnss.positions import RTK_FIXED, GnssFix
from colmap_holdout.accuracy.sim3 import (
    MIN_POINTS,
    ResidualStats,
    Similarity,
    fit_similarity,
    residual_fields,
    residual_vectors,
)
from colmap_holdout.errors import BadInputError, NoEvaluableViewsError

Array = NDArray[np.float64]

#: The inlier threshold is this many sigma.
THRESHOLD_SIGMAS = 5.0
#: Refit-and-re-take rounds after LO-RANSAC, at most.
MAX_ROUNDS = 5
#: DJI ``RtkFlag`` of an RTK float solution.
RTK_FLOAT = 34
#: Per-axis sigma (metres) by GNSS class, when the image gives no RTK standard deviation.
CLASS_SIGMA_M = {"rtk_fixed": 0.05, "rtk_float": 0.5, "consumer_or_unknown": 5.0}
OUTLIER_MEANING = "the camera or its GNSS tag is wrong (the tool cannot tell which)"


@dataclass(frozen=True)
class ConsensusOptions:
    """The user's choices: ``--gnss-accuracy`` (sigma), ``--inlier-threshold`` (T) and the seed."""

    gnss_accuracy_m: float | None = None
    inlier_threshold_m: float | None = None
    seed: int = 42


@dataclass(frozen=True)
class GnssSigma:
    """sigma, T, and how each was chosen."""

    sigma_m: float
    sigma_from: str
    threshold_m: float
    threshold_from: str
    classes: dict[str, int]


def image_sigma(fix: GnssFix) -> tuple[str, float]:
    """One image's GNSS class and per-axis sigma: its largest RTK std, else its class figure."""
    stds = [s for s in (fix.std_m or ()) if s is not None and math.isfinite(s) and s > 0]
    if stds:
        return "rtk_std", max(stds)
    if fix.rtk_flag == RTK_FIXED:
        return "rtk_fixed", CLASS_SIGMA_M["rtk_fixed"]
    if fix.rtk_flag == RTK_FLOAT:
        return "rtk_float", CLASS_SIGMA_M["rtk_float"]
    return "consumer_or_unknown", CLASS_SIGMA_M["consumer_or_unknown"]


def choose_sigma(fixes: Sequence[GnssFix], options: ConsensusOptions) -> GnssSigma:
    """sigma from ``--gnss-accuracy`` or the images' GNSS classes, T from ``--inlier-threshold`` or 5 sigma."""
    per_image = [image_sigma(fix) for fix in fixes]
    classes = {name: sum(kind == name for kind, _ in per_image) for name in ("rtk_std", *CLASS_SIGMA_M)}
    if options.gnss_accuracy_m is not None:
        sigma, sigma_from = options.gnss_accuracy_m, "--gnss-accuracy"
    else:
        sigma = float(np.median([value for _, value in per_image])) if per_image else CLASS_SIGMA_M[
            "consumer_or_unknown"]
        counts = ", ".join(f"{n} {name.replace('_', ' ')}" for name, n in classes.items() if n)
        sigma_from = f"median over {len(per_image)} images by GNSS class: {counts}"
    if options.inlier_threshold_m is not None:
        threshold, threshold_from = options.inlier_threshold_m, "--inlier-threshold"
    else:
        threshold, threshold_from = THRESHOLD_SIGMAS * sigma, f"{THRESHOLD_SIGMAS:g} x gnss_sigma_m"
    return GnssSigma(float(sigma), sigma_from, float(threshold), threshold_from, classes)


@dataclass(frozen=True)
class Consensus:
    """The final least-squares fit on the inliers, every point's residual under it, and the inlier set.

    ``similarity`` is None (and ``reason`` says why) when there is no consensus: fewer than
    3 points agree within the threshold, or the inliers cannot fix a similarity. That is
    never a pass: there is no consensus figure.
    """

    similarity: Similarity | None
    vectors: Array | None
    inliers: NDArray[np.bool_]
    threshold_m: float
    rounds: int
    stable: bool
    reason: str | None = None

    @property
    def residuals(self) -> Array | None:
        """Per-point residual norms (metres) under the final fit."""
        return None if self.vectors is None else np.linalg.norm(self.vectors, axis=1)

    @property
    def stats(self) -> ResidualStats:
        """Statistics of the inliers' residuals (empty without a consensus)."""
        if self.vectors is None:
            return ResidualStats.of(np.empty((0, 3)))
        return ResidualStats.of(self.vectors[self.inliers])


def no_consensus(n: int, threshold_m: float, rounds: int, reason: str) -> Consensus:
    """The fail-closed result: no fit, no inlier."""
    return Consensus(None, None, np.zeros(n, dtype=bool), threshold_m, rounds, False, reason)


def ransac_options(threshold_m: float, seed: int) -> pycolmap.RANSACOptions:
    """LO-RANSAC options: max error T (metres in the GNSS frame), seeded."""
    options = pycolmap.RANSACOptions()
    options.max_error = threshold_m
    options.random_seed = seed
    return options


def consensus_fit(source: Array, target: Array, threshold_m: float, seed: int) -> Consensus:
    """LO-RANSAC similarity ``target ~ S(source)``, then least-squares refits on the inliers until stable."""
    src = np.asarray(source, dtype=np.float64).reshape(-1, 3)
    tgt = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    n = len(src)
    if n < MIN_POINTS:
        return no_consensus(n, threshold_m, 0, f"{n} images with GNSS: a similarity needs at least {MIN_POINTS}")
    # pycolmap 4.2.1 returns {"tgt_from_src", "num_inliers", "inlier_mask"} (its stub says Sim3d), or None.
    estimate: Any = pycolmap.estimate_sim3d_robust(src, tgt, ransac_options(threshold_m, seed))
    if estimate is None:
        return no_consensus(n, threshold_m, 0, f"LO-RANSAC found no similarity within {threshold_m:.3g} m")
    inliers: NDArray[np.bool_] = np.asarray(estimate["inlier_mask"], dtype=np.bool_).reshape(n)
    for rounds in range(1, MAX_ROUNDS + 1):
        if inliers.sum() < MIN_POINTS:
            return no_consensus(n, threshold_m, rounds, f"only {int(inliers.sum())} of {n} images agree with "
                                f"their GNSS position within {threshold_m:.3g} m: a similarity needs "
                                f"{MIN_POINTS} (no consensus figure)")
        try:
            similarity = fit_similarity(src[inliers], tgt[inliers], "consensus refit")
            vectors = residual_vectors(similarity, src, tgt)
        except (BadInputError, NoEvaluableViewsError) as exc:
            return no_consensus(n, threshold_m, rounds, f"the inliers do not fix a similarity: {exc}")
        retaken = np.linalg.norm(vectors, axis=1) <= threshold_m
        if np.array_equal(retaken, inliers):
            return Consensus(similarity, vectors, inliers, threshold_m, rounds, True)
        if rounds < MAX_ROUNDS:
            inliers = retaken
    # Not settled after MAX_ROUNDS: the last fit, with the inliers it re-takes.
    if retaken.sum() < MIN_POINTS:
        return no_consensus(n, threshold_m, MAX_ROUNDS, f"the inlier set collapsed to {int(retaken.sum())} "
                            "images under the refit (no consensus figure)")
    return Consensus(similarity, vectors, retaken, threshold_m, MAX_ROUNDS, False)


def consensus_summary(consensus: Consensus, names: Sequence[str], sigma: GnssSigma) -> dict[str, Any]:
    """The summary fields: consensus RMSE (3D, horizontal, vertical), threshold, sigma and the outliers."""
    stats = consensus.stats
    residuals = consensus.residuals
    outliers: list[tuple[str, float]] = []
    if residuals is not None:
        outliers = sorted(((names[int(i)], float(residuals[i])) for i in np.flatnonzero(~consensus.inliers)),
                          key=lambda item: (-item[1], item[0]))
    found = consensus.similarity is not None
    return {
        "consensus_rmse_m": stats.rmse, "consensus_rmse_h_m": stats.rmse_h, "consensus_rmse_v_m": stats.rmse_v,
        "consensus_median_m": stats.median, "consensus_max_m": stats.max,
        "consensus_scale": consensus.similarity.scale if consensus.similarity else None,
        "consensus_rounds": consensus.rounds, "consensus_stable": consensus.stable,
        "consensus_reason": consensus.reason,
        "inlier_threshold_m": sigma.threshold_m, "inlier_threshold_from": sigma.threshold_from,
        "gnss_sigma_m": sigma.sigma_m, "gnss_sigma_from": sigma.sigma_from, "gnss_classes": sigma.classes,
        "n_inliers": int(consensus.inliers.sum()) if found else None,
        "n_outliers": len(outliers) if found else None,
        "outliers": [name for name, _ in outliers],
        "outlier_residuals_m": [value for _, value in outliers],
    }


def consensus_rows(consensus: Consensus) -> list[dict[str, Any]]:
    """Per point: ``consensus_residual_m`` (with its horizontal and vertical parts) and ``outlier``."""
    if consensus.vectors is None:
        return [{**residual_fields(None, "consensus_"), "outlier": None} for _ in consensus.inliers]
    return [{**residual_fields(v, "consensus_"), "outlier": not bool(inlier)}
            for v, inlier in zip(consensus.vectors, consensus.inliers, strict=True)]


def outlier_note(summary: dict[str, Any]) -> str | None:
    """The note naming the outliers, worst first, and what they mean."""
    if not summary["outliers"]:
        return None
    named = ", ".join(f"{name} ({value:.2f} m)" for name, value in
                      zip(summary["outliers"], summary["outlier_residuals_m"], strict=True))
    return (f"{len(summary['outliers'])} outlier(s) beyond {summary['inlier_threshold_m']:.3g} m under the "
            f"consensus fit: {named}; for each, {OUTLIER_MEANING}")
