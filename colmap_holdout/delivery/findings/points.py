"""The 3D points: GCP checkpoints and a reference surface decide; else the camera GNSS and the depth profile.

SPEC "3D points: the depth scale and reference surfaces"; the profile's rules are in :mod:`.depth_rules`.
"""

from __future__ import annotations

from typing import Any

from colmap_holdout.accuracy.gnss.datum import DatumTransform, coarse_warning
from colmap_holdout.accuracy.points.evidence import depth_warnings
from colmap_holdout.delivery.findings.checkpoints import (
    gcps_judge_external,
    missing_reason,
    points_figure,
)
from colmap_holdout.delivery.findings.depth_rules import (
    depth_evidence,
    depth_line,
    gnss_elsewhere_line,
    gnss_places_focal_elsewhere,
    metric_profile,
    parts_line,
    profile_fixes_depth,
)
from colmap_holdout.delivery.findings.finding import FAIL, PASS, POINTS, UNVERIFIED, Finding

#: What would settle an unverified depth scale.
SETTLE_DEPTH = ("to settle it: GCP checkpoints (--gcps), surveyed check heights (--checkpoints FILE), a reference "
                "surface, oblique images or a second flight altitude")


def judged_gcp_figure(s: dict[str, Any]) -> tuple[str, float] | None:
    """The GCP figure the 3D points are judged on: the checkpoints (SPEC "Survey control"), else as before."""
    if s.get("gcp_reference") is not None:
        return points_figure(s)
    if s.get("gcp_delivered_rmse_m") is not None:
        return (f"GCP RMSE as delivered ({s['delivered_frame']}, no fit) over {s.get('n_gcps_triangulated')} points",
                s["gcp_delivered_rmse_m"])
    if s.get("gcp_rmse_m") is not None:
        return f"GCP RMSE over {s.get('n_gcps_triangulated')} points", s["gcp_rmse_m"]
    return None


def surface_figures(s: dict[str, Any]) -> list[tuple[str, float]]:
    """A reference surface's |median dz| and NMAD of dz (``surface_*`` of ``align``), when one was given."""
    if s.get("surface_n") is None or s.get("surface_dz_median_m") is None:
        return []
    where = f"the reference surface ({s['surface_n']} points)"
    return [(f"|median dz| against {where}", abs(s["surface_dz_median_m"])),
            (f"NMAD of dz against {where}", s["surface_dz_nmad_m"])]


def points3d_entry(s: dict[str, Any]) -> dict[str, Any] | None:
    """The 3D points' row of the elevation test (``summary.elevation``), when surveyed heights tested them."""
    return next((e for e in s.get("elevation") or [] if e["kind"] == "points3D"), None)


def elevation_measure(s: dict[str, Any]) -> list[tuple[str, float, bool]]:
    """The 3D points' NVA RMSE at surveyed check heights, when it PASSes or FAILs (a direct measurement), and
    whether it fails; the bias named."""
    entry = points3d_entry(s)
    if entry is None or entry["verdict"] not in (PASS, FAIL):
        return []
    nva = entry["nva"]
    rmse = nva["product_rmse_m"] if nva.get("product_rmse_m") is not None else nva["rmse_m"]
    return [(f"NVA RMSE at {nva['n']} surveyed check heights (bias {nva['mean_m']:+.3f} m)", rmse,
             entry["verdict"] == FAIL)]


def evidence_of_points(s: dict[str, Any]) -> list[str]:
    """The focal drift and the barometric heights: evidence beside the verdict, never one."""
    lines = []
    if s.get("focal_drift") is not None:
        lines.append(f"focal drift {s['focal_drift']:+.3f} ({s['focal_drift_band']}): {s['focal_px']:.1f} px against "
                     f"the prior {s['focal_prior_px']:.1f} px ({s['focal_prior_source']})")
    if s.get("depth_at_prior_m") is not None:
        lines.append(f"at the focal prior the depth is {s['depth_at_prior_m']:.2f} {s.get('depth_units', 'm')} "
                     f"(reprojection RMS {s['rms_rise_at_prior']:+.2%})")
    if s.get("baro_ratio") is not None:
        lines.append(f"barometric height {s['baro_height_m']:.1f} m (median DJI RelativeAltitude, {s['baro_n']} "
                     f"images), model camera height {s['model_height_m']:.1f} m: ratio {s['baro_ratio']:.3f} "
                     "(assumes a take-off at the level of the ground below; evidence, never a verdict)")
    return lines


def input_warnings(s: dict[str, Any], tolerance_m: float) -> list[str]:
    """The GCP inputs' warnings where the GCPs judge the 3D points (not external accuracy), and the surface's datum."""
    warnings = list(s.get("gcp_input_warnings") or []) if not gcps_judge_external(s) else []
    if s.get("surface_transform"):
        warning = coarse_warning(DatumTransform.from_dict(s["surface_transform"]), tolerance_m,
                                 "between the 3D points and the surface")
        warnings += [warning] if warning is not None else []
    return warnings


def points_finding(s: dict[str, Any], tolerance_m: float) -> Finding:
    """The 3D points, by SPEC's rules in order: checkpoints and a surface; the camera GNSS elsewhere; the profile.

    A pure function of the align summary. Without checkpoints or a surface, the finding
    FAILs when the camera GNSS puts the focal length elsewhere (3 sigma, offset beyond the
    tolerance), PASSes only when ``depth_uncertainty_m`` plus the counted GNSS offset is
    within the tolerance, and is otherwise UNVERIFIED; a failed or skipped profile never passes.
    """
    gcp = judged_gcp_figure(s)
    measured = [(label, value, value > tolerance_m) for label, value in ([gcp] if gcp is not None else [])
                + surface_figures(s)] + elevation_measure(s)
    evidence: dict[str, Any] = {
        "tolerance_m": tolerance_m, "gcp_rmse_m": s.get("gcp_rmse_m"),
        "gcp_delivered_rmse_m": s.get("gcp_delivered_rmse_m"),
        **{key: s.get(key) for key in ("surface_n", "surface_dz_median_m", "surface_dz_rmse_m", "surface_dz_nmad_m",
                                       "surface_dz_p5_m", "surface_dz_p95_m", "surface_n_uncovered")},
        **depth_evidence(s)}
    lines = [f"tolerance: {tolerance_m:g} m"] + [f"{label}: {value:.3f} m" for label, value, _ in measured]
    entry = points3d_entry(s)
    if entry is not None:
        evidence["elevation_verdict"] = entry["verdict"]
    if entry is not None and entry["verdict"] == UNVERIFIED:
        lines.append(f"surveyed check heights: {entry['verdict_reason']} (not decisive)")
    if gcp is None and s.get("gcp_in_sample"):  # an ODM project's own GCPs: say why they do not decide
        lines.append(f"GCP checkpoints: none, {missing_reason(s)}")
    line = depth_line(s)
    lines += ([line] if line else []) + evidence_of_points(s)
    warnings = (depth_warnings(s) + input_warnings(s, tolerance_m)
                + [f"surveyed check heights: {w}" for w in (entry or {}).get("warnings", [])])
    elsewhere = gnss_places_focal_elsewhere(s, tolerance_m)
    if measured and elsewhere:
        warnings.append(f"{gnss_elsewhere_line(s)}; the direct measurements decide")
    beyond = [(label, value) for label, value, fails in measured if fails]
    if beyond:
        worst = max(value for _, value in beyond)
        return Finding(POINTS, FAIL, f"3D points beyond tolerance: {worst:.3f} m > {tolerance_m:g} m "
                       f"({'; '.join(label for label, _ in beyond)})", lines, evidence, warnings)
    if measured:
        worst = max(value for _, value, _ in measured)
        return Finding(POINTS, PASS, f"3D points verified within tolerance: {worst:.3f} m <= {tolerance_m:g} m "
                       f"({'; '.join(label for label, _, _ in measured)})", lines, evidence, warnings)
    if elsewhere:
        return Finding(POINTS, FAIL, f"{gnss_elsewhere_line(s)}, beyond the tolerance {tolerance_m:g} m",
                       lines, evidence, warnings)
    if profile_fixes_depth(s, tolerance_m):
        return Finding(POINTS, PASS, f"{parts_line(s)}: within the tolerance {tolerance_m:g} m",
                       lines, evidence, warnings)
    if s.get("depth_profile_status") == "skipped":
        headline = "not assessed (--no-depth-profile), and no GCP checkpoint or reference surface"
    elif not metric_profile(s):
        headline = "the depth scale is not assessed (no metric depth profile), and no GCP checkpoint or reference " \
                   "surface"
    else:
        headline = f"{parts_line(s)}: not within the tolerance {tolerance_m:g} m"
    return Finding(POINTS, UNVERIFIED, f"{headline}; {SETTLE_DEPTH}", lines, evidence, warnings)


def no_points_finding(reason: str) -> Finding:
    """The 3D points when there is no alignment at all (no camera GNSS)."""
    return Finding(POINTS, UNVERIFIED, f"not assessed: {reason}; {SETTLE_DEPTH}", [],
                   {"reason": reason, "depth_uncertainty_m": None})
