"""The control similarity (SPEC "Survey control"): control GCPs fix the frame, leave-one-out finds their outliers.

The fit is the least-squares similarity (Umeyama, :func:`fit_similarity`) from the
triangulated control points to their survey in ENU metres. Each control point's
leave-one-out residual is its error under the fit on the others: a point is an outlier
when that residual exceeds both ``3 * median`` of the leave-one-out residuals and
``4.5 * H`` (H the per-axis checkpoint accuracy, else 0.05 m): a 3D error of per-axis
sigma H passes 4.03 H once in a thousand, and the leave-one-out fit adds its own error
(3 H, the rule before, was passed by 3% of good points). The worst outlier is dropped and
the test repeated while one remains and at least 4 points would stay.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.sim3 import MIN_POINTS, Similarity, fit_similarity
from colmap_holdout.errors import BadInputError

Array = NDArray[np.float64]

#: H of the outlier rule when no ``--checkpoint-accuracy`` is given (metres).
DEFAULT_H_M = 0.05
#: The outlier rule's multiple of the median leave-one-out residual.
OUTLIER_FACTOR = 3.0
#: The outlier rule's multiple of the per-axis accuracy H: above the 99.9th percentile of a 3D error (4.03 H).
OUTLIER_H_FACTOR = 4.5
#: Points that must stay after dropping an outlier; also what the leave-one-out needs.
MIN_LOO = 4
#: The leave-one-out RMSE over that with X and Y swapped beyond which the columns are swapped.
SWAP_RATIO = 10.0


def fit_or_reason(source: Array, target: Array, what: str) -> tuple[Similarity | None, str | None]:
    """The similarity, or None and why not (too few points, collinear): never bad input, a missing figure."""
    if len(source) < MIN_POINTS:
        return None, f"{what} needs at least {MIN_POINTS} points, got {len(source)}"
    try:
        return fit_similarity(source, target, what), None
    except BadInputError as exc:
        return None, str(exc)


def leave_one_out(source: Array, target: Array) -> Array | None:
    """(n, 3) residuals, each under the fit on the others; None with fewer than 4 points or a degenerate subset.

    All n fits at once: Umeyama's closed form on the sums of the others (each fold's means
    and cross-covariance are the totals less one point, after centring on the overall
    means), with one batched SVD. It is the least-squares similarity that
    :func:`fit_similarity` gives, about 50 times faster for 50 points.
    """
    source = np.asarray(source, dtype=np.float64).reshape(-1, 3)
    target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    n = len(source)
    if n < MIN_LOO or not (np.all(np.isfinite(source)) and np.all(np.isfinite(target))):
        return None
    src = source - source.mean(axis=0)
    tgt = target - target.mean(axis=0)
    mu_s = (src.sum(axis=0) - src) / (n - 1)  # (n, 3): each fold's mean, without point i
    mu_t = (tgt.sum(axis=0) - tgt) / (n - 1)
    outer_ts = np.einsum("ij,ik->ijk", tgt, src)
    outer_ss = np.einsum("ij,ik->ijk", src, src)
    cross = (outer_ts.sum(axis=0) - outer_ts) / (n - 1) - np.einsum("ij,ik->ijk", mu_t, mu_s)
    spread = (outer_ss.sum(axis=0) - outer_ss) / (n - 1) - np.einsum("ij,ik->ijk", mu_s, mu_s)
    eigen = np.linalg.eigvalsh(spread)  # ascending: a fold is collinear when the middle one (nearly) vanishes
    if not np.all(eigen[:, 2] > 0) or np.any(eigen[:, 1] <= 1e-12 * eigen[:, 2]):
        return None
    u, d, vt = np.linalg.svd(cross)
    sign = np.sign(np.linalg.det(u) * np.linalg.det(vt))
    sign[sign == 0] = 1.0
    flip = np.ones((n, 3))
    flip[:, 2] = sign
    rotations = np.einsum("nij,nj,njk->nik", u, flip, vt)
    scales = np.sum(d * flip, axis=1) / np.trace(spread, axis1=1, axis2=2)
    mapped = scales[:, None] * np.einsum("nij,nj->ni", rotations, src - mu_s) + mu_t
    vectors = mapped - tgt
    return vectors if np.all(np.isfinite(vectors)) else None


def loo_rmse(source: Array, target: Array) -> float | None:
    """The 3D RMS of the leave-one-out residuals (None when there are none)."""
    vectors = leave_one_out(source, target)
    return None if vectors is None else float(np.sqrt(np.mean(np.sum(vectors ** 2, axis=1))))


def find_outliers(source: Array, target: Array, h_m: float) -> tuple[list[int], dict[int, Array]]:
    """Indices of the control outliers, worst first, and each one's leave-one-out residual when it was dropped."""
    remaining = list(range(len(source)))
    dropped: list[int] = []
    residuals: dict[int, Array] = {}
    while len(remaining) - 1 >= MIN_LOO:
        vectors = leave_one_out(source[remaining], target[remaining])
        if vectors is None:
            break
        norms = np.linalg.norm(vectors, axis=1)
        limit = max(OUTLIER_FACTOR * float(np.median(norms)), OUTLIER_H_FACTOR * h_m)
        worst = int(np.argmax(norms))
        if not norms[worst] > limit:
            break
        index = remaining.pop(worst)
        dropped.append(index)
        residuals[index] = vectors[worst]
    return dropped, residuals


@dataclass(frozen=True)
class ControlFit:
    """The control similarity on the kept control points; the outliers by index, with their residuals."""

    similarity: Similarity | None
    reason: str | None
    kept: list[int]
    outliers: list[int]
    outlier_residuals: dict[int, Array]


def control_fit(source: Array, target: Array, h_m: float | None) -> ControlFit:
    """Outliers by leave-one-out, then the least-squares fit on the rest (None with the reason when impossible)."""
    source = np.asarray(source, dtype=np.float64).reshape(-1, 3)
    target = np.asarray(target, dtype=np.float64).reshape(-1, 3)
    outliers, residuals = find_outliers(source, target, DEFAULT_H_M if h_m is None else h_m)
    kept = [i for i in range(len(source)) if i not in outliers]
    similarity, reason = fit_or_reason(source[kept], target[kept], "the control similarity")
    return ControlFit(similarity, reason, kept, outliers, residuals)


def columns_swapped(source: Array, target: Array, swapped: Array | None) -> bool:
    """True when the leave-one-out RMSE is more than 10 times that of the same fit with X and Y swapped."""
    if swapped is None:
        return False
    plain = loo_rmse(source, target)
    other = loo_rmse(source, swapped)
    return plain is not None and other is not None and plain > SWAP_RATIO * other
