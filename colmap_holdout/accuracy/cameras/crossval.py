"""Every image out of sample: seeded K-fold cross-validation of the consensus fit (SPEC "Survey-grade accuracy").

``K = min(10, n)``. The images are sorted by ``sha256(f"{seed}:{name}")`` (the hold-out
split's key) and the image at rank r is in fold ``r mod K``. Each fold's images are
measured by a consensus fit on the other folds, so every image gets one out-of-sample
residual. A fold whose training images reach no consensus leaves no CV figure at all
(fail closed): dropping its images could drop exactly the bad ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.cameras.consensus import consensus_fit
from colmap_holdout.accuracy.sim3 import ResidualStats, residual_fields, residual_vectors, stats_fields
from colmap_holdout.holdout.split import split_key

Array = NDArray[np.float64]

MAX_FOLDS = 10


def fold_of(names: Sequence[str], seed: int) -> NDArray[np.int64]:
    """Each image's fold: its rank in hash order, modulo ``K = min(10, n)``."""
    n = len(names)
    folds = np.zeros(n, dtype=np.int64)
    k = min(MAX_FOLDS, n)
    if k == 0:
        return folds
    order = sorted(range(n), key=lambda i: split_key(seed, names[i]))
    folds[order] = np.arange(n) % k
    return folds


@dataclass(frozen=True)
class CrossValidation:
    """Per image: its fold and its out-of-sample residual vector (None for every image when a fold failed)."""

    folds: NDArray[np.int64]
    n_folds: int
    vectors: Array | None
    reason: str | None = None

    @property
    def residuals(self) -> Array | None:
        """Per-image CV residual norms (metres)."""
        return None if self.vectors is None else np.linalg.norm(self.vectors, axis=1)


def cross_validate(source: Array, target: Array, names: Sequence[str], threshold_m: float,
                   seed: int) -> CrossValidation:
    """Each fold's residuals under the consensus fit on the other folds."""
    src = np.asarray(source, dtype=np.float64).reshape(-1, 3)
    tgt = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    folds = fold_of(names, seed)
    k = min(MAX_FOLDS, len(names))
    if k == 0:
        return CrossValidation(folds, 0, None, "no image with GNSS")
    vectors = np.empty_like(src)
    for fold in range(k):
        test = folds == fold
        consensus = consensus_fit(src[~test], tgt[~test], threshold_m, seed)
        if consensus.similarity is None:
            return CrossValidation(folds, k, None, f"fold {fold + 1} of {k} ({int(test.sum())} images): "
                                   f"{consensus.reason}")
        vectors[test] = residual_vectors(consensus.similarity, src[test], tgt[test])
    return CrossValidation(folds, k, vectors)


def cv_summary(cv: CrossValidation, inliers: NDArray[np.bool_] | None) -> dict[str, Any]:
    """``cv_*`` over the consensus inliers, ``cv_rmse_all_m`` over every image, and ``n_cv``."""
    empty = np.empty((0, 3))
    vectors = cv.vectors if cv.vectors is not None else empty
    kept = vectors[inliers] if cv.vectors is not None and inliers is not None else empty
    stats = ResidualStats.of(kept)
    every = ResidualStats.of(vectors)
    return {**stats_fields(stats, "cv_"), "cv_rmse_all_m": every.rmse,
            "n_cv": stats.n, "n_cv_all": every.n, "cv_folds": cv.n_folds, "cv_reason": cv.reason}


def cv_rows(cv: CrossValidation) -> list[dict[str, Any]]:
    """Per image: ``cv_residual_m`` (with its horizontal and vertical parts) and ``cv_fold``."""
    vectors = cv.vectors if cv.vectors is not None else [None] * len(cv.folds)
    return [{**residual_fields(v, "cv_"), "cv_fold": int(f)} for v, f in zip(vectors, cv.folds, strict=True)]
