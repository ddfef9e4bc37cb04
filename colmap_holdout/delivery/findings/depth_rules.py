"""What the depth profile says about the 3D points, in ``check``'s words (SPEC "In check", rules 2 to 4).

Pure functions of the align summary. The profile has two parts: the images (a 1% rise in
reprojection RMS) and the camera GNSS (a chi-square of 4 on the consensus inliers). Each
fixes the depth scale to some width, or not at all; together they give
``depth_uncertainty_m``. The GNSS part may also place the focal length elsewhere: then its
optimum, away from k = 1 by more than 3 sigma, says how far the points sit from where the
camera GNSS puts them (``depth_offset_gnss_m``).
"""

from __future__ import annotations

from typing import Any

#: ``|focal_gnss_optimum - 1|`` beyond this many ``focal_tolerance_gnss`` (a chi-square of 9, 3 sigma) is a FAIL.
GNSS_SIGMAS = 1.5
#: The summary fields the finding always carries as evidence (null when absent).
DEPTH_EVIDENCE = ("depth_profile_status", "depth_stiffness", "depth_per_focal", "focal_tolerance", "depth_m",
                  "depth_units", "depth_uncertainty_m", "depth_at_prior_m", "focal_drift", "focal_drift_band",
                  "focal_prior_px", "focal_prior_source", "baro_height_m", "model_height_m", "baro_ratio")
#: The profile's two parts and the GNSS optimum: carried when the profile ran.
PART_EVIDENCE = ("focal_tolerance_images", "focal_tolerance_gnss", "focal_gnss_optimum",
                 "focal_gnss_optimum_extrapolated", "depth_offset_gnss_m", "depth_gnss_sigma_m", "depth_gnss_n")


def depth_evidence(s: dict[str, Any]) -> dict[str, Any]:
    """The depth profile's evidence fields of the finding."""
    return {**{key: s.get(key) for key in DEPTH_EVIDENCE}, **{key: s[key] for key in PART_EVIDENCE if key in s}}


def metric_profile(s: dict[str, Any]) -> bool:
    """The profile ran and its depths are in metres (a camera GNSS similarity exists)."""
    return s.get("depth_profile_status") == "ok" and s.get("depth_units", "m") == "m" \
        and s.get("depth_uncertainty_m") is not None


def part_metres(s: dict[str, Any], tolerance: float | None) -> float | None:
    """A focal tolerance as metres of depth (``tol * |depth_per_focal| * depth_m``); None when unbounded."""
    if tolerance is None or s.get("depth_per_focal") is None or s.get("depth_m") is None:
        return None
    return float(tolerance) * abs(float(s["depth_per_focal"])) * float(s["depth_m"])


def gnss_constrains(s: dict[str, Any]) -> bool:
    """The camera GNSS part constrains the focal length (``focal_tolerance_gnss`` is not null)."""
    return metric_profile(s) and s.get("focal_tolerance_gnss") is not None and s.get("focal_gnss_optimum") is not None


def counted_offset(s: dict[str, Any]) -> float:
    """``|depth_offset_gnss_m|`` where the camera GNSS constrains, else 0."""
    offset = s.get("depth_offset_gnss_m")
    return abs(float(offset)) if gnss_constrains(s) and offset is not None else 0.0


def gnss_places_focal_elsewhere(s: dict[str, Any], tolerance_m: float) -> bool:
    """Rule 2: the GNSS optimum lies beyond 1.5 x ``focal_tolerance_gnss`` and the offset beyond the tolerance."""
    if not gnss_constrains(s) or s.get("depth_offset_gnss_m") is None:
        return False
    away = abs(float(s["focal_gnss_optimum"]) - 1) > GNSS_SIGMAS * float(s["focal_tolerance_gnss"])
    return away and abs(float(s["depth_offset_gnss_m"])) > tolerance_m


def gnss_elsewhere_line(s: dict[str, Any]) -> str:
    """"the camera GNSS puts the focal length at k = 0.87 of the model's: its points sit about 6.4 m too deep"."""
    offset = float(s["depth_offset_gnss_m"])
    where = "too deep" if offset < 0 else "too shallow"
    beyond = " (extrapolated beyond the factors)" if s.get("focal_gnss_optimum_extrapolated") else ""
    return (f"the camera GNSS puts the focal length at k = {float(s['focal_gnss_optimum']):.2f} of the model's"
            f"{beyond}: its points sit about {abs(offset):.1f} m {where} (beyond 3 sigma, focal_tolerance_gnss "
            f"{float(s['focal_tolerance_gnss']):.3f})")


def has_camera_gnss(s: dict[str, Any]) -> bool:
    """The profile had camera GNSS to weigh (``depth_gnss_n`` > 0); a summary without the field is taken to have."""
    return s.get("depth_gnss_n", 1) != 0


def parts_line(s: dict[str, Any]) -> str:
    """"the images fix the depth scale to +-A m, the camera GNSS to +-B m (or: not at all), together +-X m".

    With no camera GNSS at all (a capture georeferenced by its GCPs): "..., no camera GNSS, together +-X m".
    """
    def width(tolerance: Any) -> str:
        metres = part_metres(s, tolerance)
        return f"to +-{metres:.2f} m" if metres is not None else "not at all"

    gnss = f"the camera GNSS {width(s.get('focal_tolerance_gnss'))}" if has_camera_gnss(s) else "no camera GNSS"
    line = (f"the images fix the depth scale {width(s.get('focal_tolerance_images'))}, {gnss}, "
            f"together +-{float(s['depth_uncertainty_m']):.2f} m")
    offset = counted_offset(s)
    if offset:
        line += f", and the camera GNSS optimum sits {offset:.2f} m away (k = {float(s['focal_gnss_optimum']):.3f})"
    return line


def profile_detail(s: dict[str, Any]) -> str:
    """The profile's figures behind the parts (depth, slope, stiffness, tolerances)."""
    units = s.get("depth_units", "m")

    def tol(key: str) -> str:
        return f"{float(s[key]):.3f}" if s.get(key) is not None else "no constraint"

    gnss = f"camera GNSS {tol('focal_tolerance_gnss')}" if has_camera_gnss(s) else "no camera GNSS"
    return (f"depth {float(s['depth_m']):.2f} {units}, depth_per_focal {float(s['depth_per_focal']):.3f}, "
            f"depth_stiffness {float(s['depth_stiffness']):.4f}, focal tolerance {tol('focal_tolerance')} (images "
            f"{tol('focal_tolerance_images')}, {gnss})")


def depth_line(s: dict[str, Any]) -> str | None:
    """What the depth profile says, in one line (None when it did not run)."""
    status = s.get("depth_profile_status")
    if status == "skipped":
        return "depth scale: not assessed (--no-depth-profile)"
    if status == "no_points":
        return "depth scale: not assessed (the model holds no 3D points to bundle-adjust)"
    if s.get("depth_uncertainty_m") is None:
        return "depth scale: the depth profile gave no figure (a refit failed): not assessed" if status else None
    if s.get("depth_units", "m") != "m":
        return (f"the images fix the depth scale to +-{float(s['depth_uncertainty_m']):.3g} model units, with no "
                f"camera GNSS to put it in metres ({profile_detail(s)})")
    return f"{parts_line(s)} ({profile_detail(s)})"


def profile_fixes_depth(s: dict[str, Any], tolerance_m: float) -> bool:
    """Rule 3: ``depth_uncertainty_m + |depth_offset_gnss_m|`` within the tolerance (offset 0 where GNSS is free)."""
    return metric_profile(s) and float(s["depth_uncertainty_m"]) + counted_offset(s) <= tolerance_m
