"""Comparison with a ground-truth COLMAP model (``align --reference``).

Images are matched by name. A similarity is fitted from the model's camera centres to the
reference's (least squares, :func:`colmap_holdout.accuracy.sim3.fit_similarity`); then each image's
rotation error (degrees) and centre error (reference units) are measured, and a
camera-centre mAA is taken over distance thresholds.

Thresholds: IMC sets metric thresholds per scene, spanning about two orders of magnitude
of the scene's size. Without ``--ref-thresholds`` they are derived the same way here: the
fractions :data:`EXTENT_FRACTIONS` of the reference extent (the diagonal of the bounding box
of the reference camera centres). Unlike IMC, the alignment is one least-squares fit on
all common cameras, not a RANSAC per threshold, and no minimal-sample cameras are deducted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.accuracy.sim3 import MIN_POINTS, Similarity, fit_similarity
from colmap_holdout.errors import BadInputError
from colmap_holdout.holdout.geometry import bounding_box_diagonal, camera_centre, rotation_error_deg, rotation_matrix
from colmap_holdout.holdout.metrics import accuracy_by_threshold, mean_average_accuracy, percentile, threshold_key
from colmap_holdout.io.workspace import registered_images, registered_names

Array = np.ndarray

#: Thresholds as fractions of the reference extent when none are given.
EXTENT_FRACTIONS: tuple[float, ...] = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1)


@dataclass(frozen=True)
class PosedImages:
    """Camera centres and world-to-camera rotations of named registered images."""

    names: list[str]
    centres: Array
    rotations: Array

    @classmethod
    def of(cls, reconstruction: pycolmap.Reconstruction, names: Sequence[str]) -> PosedImages:
        """The poses of ``names`` (registered in ``reconstruction``), in that order."""
        by_name = registered_images(reconstruction)
        poses = [by_name[name].cam_from_world() for name in names]
        centres = np.array([camera_centre(p) for p in poses], dtype=np.float64).reshape(-1, 3)
        rotations = np.array([rotation_matrix(p) for p in poses], dtype=np.float64).reshape(-1, 3, 3)
        return cls(list(names), centres, rotations)


def derived_thresholds(extent: float) -> tuple[float, ...]:
    """Distance thresholds from the reference extent (see the module docstring)."""
    return tuple(fraction * extent for fraction in EXTENT_FRACTIONS)


def pose_errors(similarity: Similarity, model: PosedImages, reference: PosedImages) -> tuple[Array, Array]:
    """Centre errors (reference units) and rotation errors (degrees) after the similarity.

    A camera ``x_cam = R x + t`` in the model's world has rotation ``R Q^T`` in the
    reference world ``y = s Q x + c``.
    """
    centres = similarity.apply(model.centres)
    centre_errors = np.linalg.norm(centres - reference.centres, axis=1)
    rotation_errors = np.array([
        rotation_error_deg(r_ref, r_model @ similarity.rotation.T)
        for r_ref, r_model in zip(reference.rotations, model.rotations, strict=True)
    ])
    return centre_errors, rotation_errors


def compare_to_reference(model: pycolmap.Reconstruction, reference: pycolmap.Reconstruction,
                         held_out: Sequence[str], thresholds: Sequence[float] | None = None
                         ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Summary fields and per-image errors (by name) against the reference model.

    The in-sample numbers come from a fit on every common image. The out-of-sample ones
    come from a fit on the common retained images, measured on the common held-out images.
    """
    model_names = set(registered_names(model))
    common = sorted(model_names & set(registered_names(reference)))
    if len(common) < MIN_POINTS:
        raise BadInputError(f"--reference: only {len(common)} registered image names are common to the model and "
                            f"the reference; need at least {MIN_POINTS}")
    posed = PosedImages.of(model, common)
    truth = PosedImages.of(reference, common)
    similarity = fit_similarity(posed.centres, truth.centres, "--reference similarity")
    centre_errors, rotation_errors = pose_errors(similarity, posed, truth)
    extent = bounding_box_diagonal(truth.centres)
    chosen = tuple(thresholds) if thresholds else derived_thresholds(extent)
    by_threshold = accuracy_by_threshold(centre_errors.tolist(), chosen)
    rows = {name: {"ref_centre_err": float(c), "ref_rot_err_deg": float(r), "ref_in_sample": True}
            for name, c, r in zip(common, centre_errors, rotation_errors, strict=True)}
    summary: dict[str, Any] = {
        "n_ref_common": len(common),
        "n_ref_missing": len(model_names) - len(common),
        "median_rot_err_deg": percentile(rotation_errors.tolist(), 50),
        "p90_rot_err_deg": percentile(rotation_errors.tolist(), 90),
        "median_centre_err": percentile(centre_errors.tolist(), 50),
        "p90_centre_err": percentile(centre_errors.tolist(), 90),
        "max_centre_err": float(centre_errors.max()),
        "centre_mAA": mean_average_accuracy(centre_errors.tolist(), chosen),
        "centre_mAA_by_threshold": {threshold_key(t): a for t, a in by_threshold.items()},
        "ref_thresholds": list(chosen),
        "ref_thresholds_derived": not thresholds,
        "ref_extent": extent,
        "ref_scale": similarity.scale,
    }
    summary.update(reference_out_of_sample(posed, truth, held_out, rows))
    return summary, rows


def reference_out_of_sample(posed: PosedImages, truth: PosedImages, held_out: Sequence[str],
                            rows: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Fit on the retained common images; errors of the held-out ones (updating their rows)."""
    held = set(held_out)
    test = np.array([name in held for name in posed.names])
    empty: dict[str, Any] = {"n_ref_oos": int(test.sum()), "ref_oos_median_centre_err": None,
                             "ref_oos_median_rot_err_deg": None}
    if not test.any() or (~test).sum() < MIN_POINTS:
        return empty
    train = ~test
    similarity = fit_similarity(posed.centres[train], truth.centres[train], "--reference out-of-sample fit")
    subset = [PosedImages([n for n, t in zip(p.names, test, strict=True) if t], p.centres[test], p.rotations[test])
              for p in (posed, truth)]
    centre_errors, rotation_errors = pose_errors(similarity, subset[0], subset[1])
    for name, c, r in zip(subset[0].names, centre_errors, rotation_errors, strict=True):
        rows[name].update({"ref_oos_centre_err": float(c), "ref_oos_rot_err_deg": float(r)})
    return {"n_ref_oos": int(test.sum()),
            "ref_oos_median_centre_err": percentile(centre_errors.tolist(), 50),
            "ref_oos_median_rot_err_deg": percentile(rotation_errors.tolist(), 50)}
