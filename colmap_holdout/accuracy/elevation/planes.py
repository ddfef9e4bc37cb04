"""Least-squares planes through points around a checkpoint, in coordinates relative to it.

A plane ``z = a dx + b dy + c`` fitted to points at offsets (dx, dy) from the checkpoint
has its height at the checkpoint in ``c`` and its slope (rise over run) in ``hypot(a, b)``.
Offsets keep the fit well conditioned at UTM magnitudes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.points.surface import NMAD_FACTOR

Array = NDArray[np.float64]

#: SPEC: residuals more than 3 x 1.4826 x MAD from their median are trimmed once.
TRIM_SIGMAS = 3.0
#: The robust plane needs this many points before the trim, and keeps its first fit when fewer remain.
MIN_PLANE_POINTS = 5


@dataclass(frozen=True)
class Plane:
    """``z = a dx + b dy + c`` about the checkpoint, and the number of points it was fitted to."""

    a: float
    b: float
    c: float
    n_used: int

    @property
    def gradient(self) -> float:
        """Rise over run in the units of the offsets and heights."""
        return math.hypot(self.a, self.b)

    def residuals(self, offsets: Array, z: Array) -> Array:
        """``z`` minus the plane at each offset."""
        return np.asarray(z - (self.a * offsets[:, 0] + self.b * offsets[:, 1] + self.c), dtype=np.float64)


def fit_plane(offsets: Array, z: Array) -> Plane | None:
    """The least-squares plane through (dx, dy, z); None for fewer than 3 points or points on a line."""
    if len(z) < 3:
        return None
    design = np.column_stack([offsets[:, 0], offsets[:, 1], np.ones(len(z))])
    (a, b, c), _, rank, _ = np.linalg.lstsq(design, z, rcond=None)
    if rank < 3:
        return None
    return Plane(float(a), float(b), float(c), len(z))


def robust_plane(offsets: Array, z: Array) -> Plane | None:
    """SPEC's 3D-points plane: fitted, then refit once without the residuals beyond 3 x NMAD of their median.

    None with fewer than :data:`MIN_PLANE_POINTS` points (or points on a line); the first
    fit stands when fewer than that many remain after the trim.
    """
    if len(z) < MIN_PLANE_POINTS:
        return None
    first = fit_plane(offsets, z)
    if first is None:
        return None
    residuals = first.residuals(offsets, z)
    deviation = np.abs(residuals - np.median(residuals))
    keep = deviation <= TRIM_SIGMAS * NMAD_FACTOR * np.median(deviation)
    if keep.all() or int(keep.sum()) < MIN_PLANE_POINTS:
        return first
    return fit_plane(offsets[keep], z[keep]) or first
