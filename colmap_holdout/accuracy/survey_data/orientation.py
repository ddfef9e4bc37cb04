"""The model's camera rotations against the DJI gimbal record (SPEC "Orientation against the gimbal record").

The record is ``R_ned_from_body = Rz(yaw) Ry(pitch) Rx(roll)`` with the body's forward axis
the optical axis and its right axis the image's x; the model's rotation is the camera's,
taken into NED through the reference similarity. Per image, ``D = R_model R_recorded^T``
(both world-from-camera in NED) and its angle. The bias B is the chordal mean of the D of
the largest set within ``threshold`` of one candidate D; after it, ``B^T D``. An image
beyond the threshold after the bias is an outlier, named with its runs in capture order.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.cameras.shapes import capture_order, outlier_spans
from colmap_holdout.accuracy.survey_data.arrays import Array, percentiles

DEFAULT_THRESHOLD_DEG = 10.0
#: Fewer images with a record than this give no bias.
MIN_RECORDS = 3
NED_FROM_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: Columns: the camera's x (image right), y (image down) and z (optical axis) in the body frame
#: (forward, right, down).
BODY_FROM_CAM = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: Beyond this many degrees an outlier reads as a line flown the other way.
BACKWARDS_DEG = 150.0


def axis_rotations(angles_rad: Array, axis: int) -> Array:
    """(n, 3, 3) right-handed rotations by ``angles_rad`` about the x (0), y (1) or z (2) axis."""
    c, s = np.cos(angles_rad), np.sin(angles_rad)
    out = np.zeros((len(angles_rad), 3, 3))
    i, j = [k for k in range(3) if k != axis]
    out[:, axis, axis] = 1.0
    out[:, i, i], out[:, j, j] = c, c
    sign = 1.0 if axis != 1 else -1.0  # Ry's sine sits below the diagonal
    out[:, j, i], out[:, i, j] = sign * s, -sign * s
    return out


def recorded_rotations(yaw_pitch_roll_deg: Array) -> Array:
    """``R_ned_from_cam`` of each (yaw, pitch, roll) record in degrees."""
    yaw, pitch, roll = np.radians(np.asarray(yaw_pitch_roll_deg, dtype=np.float64).reshape(-1, 3)).T
    body = axis_rotations(yaw, 2) @ axis_rotations(pitch, 1) @ axis_rotations(roll, 0)
    return body @ BODY_FROM_CAM


def model_rotations(cam_from_world: Array, enu_from_model: Array) -> Array:
    """``R_ned_from_cam`` of the model's cameras through the reference similarity's rotation."""
    return NED_FROM_ENU @ enu_from_model @ np.transpose(cam_from_world, (0, 2, 1))


def rotation_angles_deg(rotations: Array) -> Array:
    """The angle of each (n, 3, 3) rotation, in degrees."""
    cosine = (np.trace(rotations, axis1=1, axis2=2) - 1.0) / 2.0
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def chordal_mean(rotations: Array) -> Array:
    """The rotation nearest the mean matrix (its SVD projection)."""
    u, _, vt = np.linalg.svd(rotations.mean(axis=0))
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt


#: Multiply-adds of the pair products per BLAS call: OpenBLAS runs a product of at most 2**18 on one
#: thread, and on a loaded machine its thread hand-off costs more than the product.
PAIR_PRODUCT_SIZE = 1 << 18


def pair_traces(flat: NDArray[np.float32], rows: NDArray[np.int64]) -> Iterator[NDArray[np.float32]]:
    """``trace(Di^T Dj)`` of the given rows against every D, block of rows after block."""
    step = max(1, PAIR_PRODUCT_SIZE // (9 * len(flat)))
    transposed = np.ascontiguousarray(flat.T)
    for start in range(0, len(rows), step):
        yield flat[rows[start:start + step]] @ transposed


def bound_margin_deg(threshold_deg: float) -> float:
    """How far the single-precision test's edge may lie from the threshold, in degrees (with room to spare).

    Its limit sits 1e-6 below ``1 + 2 cos(threshold)``, a float32 trace is good to about
    2e-6, and the trace moves by ``2 sin(angle)`` per radian there.
    """
    return 1e-3 + math.degrees(1e-5 / max(2.0 * math.sin(math.radians(min(threshold_deg, 90.0))), 1e-6))


def within_counts(flat: NDArray[np.float32], differences: Array, limit: np.float32,
                  threshold_deg: float) -> NDArray[np.int64]:
    """For each D, how many D pass ``trace(Di^T Dj) >= limit`` (itself included).

    Each D's angle ``a`` from one pivot (their chordal mean) settles most pairs by the
    triangle inequality: D_j is within the threshold T of D_i when ``a_i + a_j <= T``. In
    order of ``a`` those are a prefix of the columns for every row, shrinking down the rows;
    only the rest are multiplied out, a block of rows at a time.
    """
    angles = rotation_angles_deg(chordal_mean(differences).T @ differences)
    order = np.argsort(angles, kind="stable")
    ordered = angles[order]
    settled = np.searchsorted(ordered, threshold_deg - bound_margin_deg(threshold_deg) - ordered, side="right")
    rows = flat[order]
    transposed = np.ascontiguousarray(rows.T)
    unsettled = len(rows) - settled  # grows down the rows
    counts = np.empty(len(flat), dtype=np.int64)
    start = 0
    while start < len(rows):  # blocks of rows whose products stay within PAIR_PRODUCT_SIZE
        sizes = np.arange(1, len(rows) - start + 1)
        stop = start + max(1, int(np.count_nonzero(9 * sizes * unsettled[start:] <= PAIR_PRODUCT_SIZE)))
        first = int(settled[stop - 1])  # the shortest settled prefix of the block's rows
        block = rows[start:stop] @ transposed[:, first:]
        counts[order[start:stop]] = first + np.count_nonzero(block >= limit, axis=1)
        start = stop
    return counts


def summed_angles(differences: Array, rows: NDArray[np.int64], within: NDArray[np.bool_]) -> Array:
    """Each row's summed angle (double precision) to the D within the threshold of it; its own counts 0."""
    flat = differences.reshape(len(differences), 9)
    angles = np.arccos(np.clip((flat[rows] @ flat.T - 1.0) / 2.0, -1.0, 1.0))
    angles[np.arange(len(rows)), rows] = 0.0
    return np.where(within, angles, 0.0).sum(axis=1)


def robust_bias(differences: Array, threshold_deg: float) -> tuple[Array, NDArray[np.bool_]]:
    """B and the images it is the mean of: the candidate D with the most D within the threshold of it.

    Ties go to the smaller summed angle, then to the first. ``trace(Di^T Dj) = 1 + 2
    cos(angle)``, so matrix products compare the pairs (those :func:`within_counts` cannot
    settle beforehand); in single precision (an angle to about 1e-6 rad near 10 degrees),
    which halves the work. Tied candidates with the same images within the threshold give
    the same B, so their summed angles are only computed when those sets differ.
    """
    flat = differences.reshape(len(differences), 9).astype(np.float32)
    limit = np.float32(1.0 + 2.0 * math.cos(math.radians(threshold_deg)) - 1e-6)
    counts = within_counts(flat, differences, limit, threshold_deg)
    tied = np.flatnonzero(counts == counts.max())
    best = int(tied[0])
    if len(tied) > 1 and counts[best] < len(flat):
        within = np.concatenate(list(pair_traces(flat, tied))) >= limit
        if not np.all(within == within[0]):
            best = int(tied[int(np.argmin(summed_angles(differences, tied, within)))])
    kept = next(pair_traces(flat, np.array([best])))[0] >= limit
    return chordal_mean(differences[kept]), kept


def heading_deg(rotation: Array) -> float:
    """The twist of a NED rotation about the down axis, in degrees (positive clockwise seen from above)."""
    return math.degrees(2.0 * math.atan2(rotation[1, 0] - rotation[0, 1], 1.0 + float(np.trace(rotation))))


@dataclass(frozen=True)
class OrientationRun:
    """Orientation outliers consecutive in capture order."""

    names: tuple[str, ...]
    error_deg: float
    after_bias_deg: float

    def to_dict(self) -> dict[str, Any]:
        """First, last, count, names and the median error, before and after the bias."""
        return {"first": self.names[0], "last": self.names[-1], "count": len(self.names), "names": list(self.names),
                "error_deg": self.error_deg, "error_after_bias_deg": self.after_bias_deg}


@dataclass(frozen=True)
class Orientation:
    """Per image (the order of ``names``): the error, the error after the bias, outliers; the bias and the runs."""

    names: list[str]
    error_deg: Array
    after_bias_deg: Array
    bias: Array
    n_bias: int
    threshold_deg: float
    runs: list[OrientationRun] = field(default_factory=list)
    order_from: str | None = None

    @property
    def outliers(self) -> NDArray[np.bool_]:
        """Beyond the threshold after the bias."""
        return self.after_bias_deg > self.threshold_deg

    def summary(self) -> dict[str, Any]:
        """The ``orientation_*`` summary fields."""
        before = percentiles(self.error_deg, (50, 90, 100))
        after = percentiles(self.after_bias_deg, (50, 90, 100))
        outliers = [n for n, flag in zip(self.names, self.outliers.tolist(), strict=True) if flag]
        return {
            "n_orientation": len(self.names), "orientation_threshold_deg": self.threshold_deg,
            "orientation_error_median_deg": before[0], "orientation_error_p90_deg": before[1],
            "orientation_error_max_deg": before[2],
            "orientation_bias_deg": float(rotation_angles_deg(self.bias[None])[0]),
            "orientation_heading_bias_deg": heading_deg(self.bias), "orientation_n_bias": self.n_bias,
            "orientation_error_after_bias_median_deg": after[0], "orientation_error_after_bias_p90_deg": after[1],
            "orientation_error_after_bias_max_deg": after[2],
            "n_orientation_outliers": len(outliers), "orientation_outliers": outliers,
            "orientation_outlier_errors_deg": [float(e) for e in self.error_deg[self.outliers]],
            "orientation_runs": [run.to_dict() for run in self.runs], "orientation_order_from": self.order_from,
        }

    def rows(self) -> dict[str, dict[str, Any]]:
        """Per image: ``orientation_error_deg``, ``orientation_error_after_bias_deg``, ``orientation_outlier``."""
        return {name: {"orientation_error_deg": float(e), "orientation_error_after_bias_deg": float(a),
                       "orientation_outlier": bool(a > self.threshold_deg)}
                for name, e, a in zip(self.names, self.error_deg, self.after_bias_deg, strict=True)}


def orientation_against_record(names: Sequence[str], model_ned: Array, recorded_ned: Array,
                               threshold_deg: float = DEFAULT_THRESHOLD_DEG,
                               times: Sequence[float | None] | None = None) -> Orientation:
    """Errors, robust bias, errors after it and the outlier runs of images with both rotations (NED)."""
    differences = model_ned @ np.transpose(recorded_ned, (0, 2, 1))
    bias, kept = robust_bias(differences, threshold_deg)
    before = rotation_angles_deg(differences)
    after = rotation_angles_deg(bias.T @ differences)
    order, order_from, _ = capture_order(list(names), times)
    runs = []
    for start, stop in outlier_spans(after > threshold_deg, order):
        members = order[start:stop]
        runs.append(OrientationRun(tuple(names[i] for i in members), float(np.median(before[members])),
                                   float(np.median(after[members]))))
    return Orientation(list(names), before, after, bias, int(kept.sum()), threshold_deg, runs, order_from)


def disagreement_meaning(error_deg: float) -> str:
    """What an orientation outlier of this size most likely is."""
    if error_deg >= BACKWARDS_DEG:
        return "a line flown backwards, or the record is wrong"
    return "the camera's rotation in the model, or its gimbal record, is wrong"


def outlier_lines(summary: dict[str, Any]) -> list[str]:
    """The orientation outliers in words (their error before the bias): each run as one line, then each other one."""
    if not summary.get("n_orientation_outliers"):
        return []
    lines, in_runs = [], set()
    for run in summary["orientation_runs"]:
        in_runs.update(run["names"])
        lines.append(f"{run['first']}-{run['last']} ({run['count']} consecutive) disagree with the gimbal record by "
                     f"{run['error_deg']:.0f} degrees: {disagreement_meaning(run['error_deg'])}")
    for name, error in zip(summary["orientation_outliers"], summary["orientation_outlier_errors_deg"], strict=True):
        if name not in in_runs:
            lines.append(f"{name} disagrees with the gimbal record by {error:.0f} degrees: "
                         f"{disagreement_meaning(error)}")
    return lines
