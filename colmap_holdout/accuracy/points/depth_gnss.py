"""The camera GNSS in the depth profile (SPEC "3D points: the depth scale", the camera GNSS part).

The images alone cannot fix the focal-depth trade in a nadir block: stretching every height
about a horizontal plane and scaling the focal length alike leaves every image unchanged.
What a second altitude (or terrain following, or an oblique strip) adds is that the camera
heights then move against their GNSS. So after each refit of the profile the consensus
inliers' camera centres are fitted to their GNSS positions by a least-squares similarity
(no bundle adjustment), and ``gnss_rmse_m(k)^2 = a + b (k - 1) + c (k - 1)^2`` gives the
width of the GNSS optimum (its curvature c against the GNSS accuracy sigma, not the residual
RMS) and its place ``1 - b / (2c)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.accuracy.sim3 import MIN_POINTS, fit_similarity, residual_vectors
from colmap_holdout.errors import BadInputError, NoEvaluableViewsError

#: A GNSS width beyond this (like the combined cap) counts as no constraint.
GNSS_TOLERANCE_LIMIT = 0.2
#: The chi-square rise that sets the width: 4 (2 sigma).
CHI_SQUARE_WIDTH = 4.0


@dataclass(frozen=True)
class GnssAnchor:
    """The delivered model's consensus inliers: their image ids, GNSS positions (ENU metres) and sigma."""

    image_ids: tuple[int, ...]
    enu: NDArray[np.float64]
    sigma_m: float

    @classmethod
    def of(cls, reconstruction: pycolmap.Reconstruction, names: Sequence[str], enu: NDArray[np.float64],
           inliers: Sequence[bool], sigma_m: float | None) -> GnssAnchor | None:
        """The inliers among ``names`` (rows of ``enu``); None without sigma or with fewer than 3 inliers."""
        ids = {reconstruction.image(i).name: i for i in reconstruction.reg_image_ids()}
        keep = [k for k, (name, inlier) in enumerate(zip(names, inliers, strict=True)) if inlier and name in ids]
        if sigma_m is None or not sigma_m > 0 or len(keep) < MIN_POINTS:
            return None
        return cls(tuple(int(ids[names[k]]) for k in keep), np.asarray(enu, dtype=np.float64)[keep], float(sigma_m))

    @property
    def n(self) -> int:
        """The number of cameras in the fits."""
        return len(self.image_ids)

    def rmse_m(self, model: pycolmap.Reconstruction) -> float | None:
        """3D RMS of the least-squares similarity from the model's camera centres to the GNSS (None: no fit)."""
        centres = np.array([model.image(i).projection_center() for i in self.image_ids], dtype=np.float64)
        try:
            vectors = residual_vectors(fit_similarity(centres, self.enu, "depth profile GNSS fit"), centres, self.enu)
        except (BadInputError, NoEvaluableViewsError):
            return None
        return float(math.sqrt(np.mean(np.sum(vectors ** 2, axis=1))))


@dataclass(frozen=True)
class GnssWidth:
    """The quadratic fit of ``gnss_rmse_m(k)^2`` over k = 1 and the factors, and what follows from it."""

    a: float
    b: float
    c: float
    sigma_m: float
    n: int
    factors: tuple[float, ...]

    @classmethod
    def fit(cls, rmse_by_factor: Mapping[float, float | None], sigma_m: float, n: int) -> GnssWidth | None:
        """Least squares through every (k, rmse^2); None when a fit is missing or fewer than 3 factors."""
        if len(rmse_by_factor) < 3 or any(v is None or not math.isfinite(v) for v in rmse_by_factor.values()):
            return None
        dk = np.array([k - 1 for k in rmse_by_factor], dtype=np.float64)
        y = np.array([float(v) ** 2 for v in rmse_by_factor.values() if v is not None], dtype=np.float64)
        design = np.column_stack([np.ones_like(dk), dk, dk ** 2])
        (a, b, c), *_ = np.linalg.lstsq(design, y, rcond=None)
        return cls(float(a), float(b), float(c), sigma_m, n, tuple(sorted(rmse_by_factor)))

    def raw_tolerance(self) -> float | None:
        """``sqrt(4 sigma^2 / (n c))``; None when c <= 0."""
        if not self.c > 0:
            return None
        return math.sqrt(CHI_SQUARE_WIDTH * self.sigma_m ** 2 / (self.n * self.c))

    def tolerance(self) -> float | None:
        """``focal_tolerance_gnss``: None (no constraint) when c <= 0 or the width exceeds 0.2."""
        raw = self.raw_tolerance()
        return raw if raw is not None and raw <= GNSS_TOLERANCE_LIMIT else None

    def optimum(self) -> float | None:
        """``focal_gnss_optimum = 1 - b / (2c)``, wherever c > 0."""
        return 1 - self.b / (2 * self.c) if self.c > 0 else None

    def extrapolated(self) -> bool | None:
        """Whether the optimum lies outside the factors."""
        optimum = self.optimum()
        return None if optimum is None else not (self.factors[0] <= optimum <= self.factors[-1])


def combined_tolerance(parts: Sequence[float | None], cap: float) -> float:
    """``(sum tol^-2)^-1/2`` over the positive parts (None: unbounded, contributes 0), capped only after."""
    curvature = sum(part ** -2 for part in parts if part is not None)
    return min(cap, curvature ** -0.5) if curvature > 0 else cap
