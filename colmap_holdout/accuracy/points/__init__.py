"""The 3D points against the depth scale: the depth profile, its GNSS part, focal drift, barometry, surfaces."""

from colmap_holdout.accuracy.points.baro import barometric_evidence
from colmap_holdout.accuracy.points.depth import DepthProfile, depth_profile
from colmap_holdout.accuracy.points.evidence import DepthRequest, depth_fields, depth_warnings
from colmap_holdout.accuracy.points.focal import FocalDrift, focal_drift
from colmap_holdout.accuracy.points.surface import ReferenceSurface, evaluate_surface, load_surface

__all__ = [
    "DepthProfile", "DepthRequest", "FocalDrift", "ReferenceSurface", "barometric_evidence", "depth_fields",
    "depth_profile", "depth_warnings", "evaluate_surface", "focal_drift", "load_surface",
]
