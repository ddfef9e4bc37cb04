"""The 3D-point evidence of ``align``: the depth profile, the focal drift and the barometric heights.

Camera GNSS fixes where the cameras are, not how deep the scene lies below them. These
figures say how far the images and the camera GNSS leave the depth free (SPEC "3D points:
the depth scale and reference surfaces"); only GCP checkpoints or a reference surface
measure the points themselves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import pycolmap

from colmap_holdout.accuracy.points.baro import barometric_evidence, empty_baro, relative_altitudes
from colmap_holdout.accuracy.points.depth import (
    DEFAULT_DEPTH_EPSILON,
    DEFAULT_DEPTH_FACTORS,
    EPSILON_NOTE,
    camera_heights,
    depth_profile,
)
from colmap_holdout.accuracy.points.depth_gnss import GnssAnchor
from colmap_holdout.accuracy.points.focal import RED, focal_drift
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.db.cameras import read_camera_priors
from colmap_holdout.io.observations import load_tables, observations_from_objects
from colmap_holdout.io.opensfm.points import with_points
from colmap_holdout.io.workspace import Workspace

#: A barometric ratio further than this from 1 is a warning on the 3D points.
BARO_WARNING = 0.05
SKIPPED_NOTE = "depth profile skipped (--no-depth-profile): the depth scale is not assessed"


@dataclass(frozen=True)
class DepthRequest:
    """The profile's choices: the focal factors, epsilon, whether to run it at all, and the seed."""

    factors: tuple[float, ...] = DEFAULT_DEPTH_FACTORS
    epsilon: float = DEFAULT_DEPTH_EPSILON
    enabled: bool = True
    seed: int = 0


#: Why a model without 3D points has no depth profile.
NO_POINTS_NOTE = ("depth profile: the model holds no 3D points to bundle-adjust (an OpenSfM or ODM delivery without "
                  "tracks.csv), so the depth scale is not assessed (never a pass)")
GNSS_PART_NOTE = ("depth profile: the camera GNSS part fits the consensus inliers' centres to their GNSS after each "
                  "refit, with sigma {sigma:g} m ({source}) as the noise, not the residual RMS; adding its width to "
                  "the images' as curvatures (a 1% RMS rise and a chi-square of 4) is a convention")


def profiled_model(workspace: Workspace, request: DepthRequest) -> pycolmap.Reconstruction:
    """The model the profile refits: an OpenSfM/ODM delivery's tracks become pycolmap points here, and only here."""
    reconstruction = workspace.reconstruction
    tables = workspace.delivery.tables if workspace.delivery is not None else None
    if request.enabled and reconstruction.num_points3D() == 0 and tables is not None and len(tables[1].ids):
        return with_points(reconstruction, *tables)
    return reconstruction


def depth_fields(workspace: Workspace, similarity: Similarity | None, request: DepthRequest,
                 gnss_names: Sequence[str] = (), anchor: GnssAnchor | None = None,
                 sigma_from: str = "") -> tuple[dict[str, Any], list[str]]:
    """The summary fields and notes of the depth profile, the focal drift and the barometric evidence.

    ``similarity`` maps the model to ENU metres (the camera GNSS fit); without it depths
    are in model units and there is no barometric comparison. ``anchor`` (the consensus
    inliers' GNSS and sigma, from ``sigma_from``) adds the camera GNSS part of the profile.
    """
    reconstruction = profiled_model(workspace, request)
    priors = read_camera_priors(workspace.database_path) if workspace.database_path is not None else None
    drift = focal_drift(reconstruction, priors)
    fields: dict[str, Any] = {"depth_factors": list(request.factors), **drift.summary()}
    notes: list[str] = []
    if not request.enabled:
        fields.update({"depth_profile_status": "skipped", "depth_uncertainty_m": None})
        notes.append(SKIPPED_NOTE)
    if reconstruction.num_points3D() == 0:  # no tracks, or a delivery's tracks left as tables (profile skipped)
        fields.update(empty_baro("the model holds no 3D points: no camera heights above them"))
        if request.enabled:
            fields.update({"depth_profile_status": "no_points", "depth_uncertainty_m": None})
            notes.append(NO_POINTS_NOTE)
        return fields, notes
    if reconstruction is workspace.reconstruction:
        observations, _ = load_tables(reconstruction, workspace.scored.path)
    else:
        observations = observations_from_objects(reconstruction)
    if request.enabled:
        profile = depth_profile(reconstruction, observations, request.factors, request.epsilon, request.seed,
                                drift.prior_factors(), anchor)
        fields.update(profile.summary(similarity.scale if similarity is not None else None))
        notes.append(EPSILON_NOTE.format(epsilon=request.epsilon, percent=100 * request.epsilon))
        if anchor is not None:
            notes.append(GNSS_PART_NOTE.format(sigma=anchor.sigma_m, source=sigma_from or "GNSS accuracy"))
        if not profile.usable:
            notes.append("depth profile: a bundle adjustment at a focal factor gave no usable solution; there is no "
                         "depth uncertainty (never a pass)")
    if similarity is None:
        fields.update(empty_baro("no camera GNSS similarity: no metric camera heights"))
    elif workspace.image_path is None:
        fields.update(empty_baro("no images folder: no DJI XMP RelativeAltitude"))
    else:
        heights = camera_heights(reconstruction, observations, similarity.apply)
        fields.update(barometric_evidence(relative_altitudes(workspace.image_path, list(gnss_names)), heights.tolist()))
    return fields, notes


def depth_warnings(s: dict[str, Any]) -> list[str]:
    """A red focal drift and a barometric ratio off by more than 5%: warnings on the 3D points."""
    warnings = []
    if s.get("focal_drift_band") == RED:
        warnings.append(f"focal drift {s['focal_drift']:+.3f} (red, above 20%): the model's focal length "
                        f"{s['focal_px']:.0f} px against the prior {s['focal_prior_px']:.0f} px "
                        f"({s['focal_prior_source']})")
    ratio = s.get("baro_ratio")
    if ratio is not None and abs(ratio - 1) > BARO_WARNING:
        warnings.append(f"barometric ratio {ratio:.3f}: the model puts the cameras {s['model_height_m']:.1f} m above "
                        f"their ground, the barometer {s['baro_height_m']:.1f} m (assumes a take-off at ground level)")
    return warnings

