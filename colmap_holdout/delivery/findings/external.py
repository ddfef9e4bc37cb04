"""External accuracy of the cameras: outliers fail; otherwise the out-of-sample (or as-delivered) GNSS RMSE.

Where the GCPs fix the frame, the checkpoints judge it (:mod:`.checkpoints`).
"""

from __future__ import annotations

from typing import Any

from colmap_holdout.accuracy.cameras.consensus import OUTLIER_MEANING
from colmap_holdout.accuracy.cameras.shapes import shape_warnings, smooth_run_parts
from colmap_holdout.delivery.findings.checkpoints import (
    datum_warnings,
    external_from_checkpoints,
    gcps_judge_external,
)
from colmap_holdout.delivery.findings.finding import EXTERNAL, FAIL, FEW_OOS, PASS, UNVERIFIED, Finding
from colmap_holdout.io.result import Result


def no_reference_finding(reason: str, tolerance_m: float) -> Finding:
    """External accuracy when there is nothing external to compare with."""
    return Finding(EXTERNAL, UNVERIFIED, f"no external reference: {reason}",
                   [f"tolerance: {tolerance_m:g} m (nothing to compare it with)",
                    "accuracy is unknown: give camera GNSS positions (pose priors, EXIF, --gnss FILE), "
                    "and surveyed GCPs (--gcps) where there are some"],
                   {"tolerance_m": tolerance_m, "reason": reason, "oos_rmse_m": None, "gcp_rmse_m": None})


def judged_figure(s: dict[str, Any]) -> tuple[str, str, float] | None:
    """The camera figure external accuracy is judged on: as delivered (``--model-frame``), else the CV RMSE.

    Its summary key, its label and its value.
    """
    if s.get("delivered_rmse_m") is not None:
        return ("delivered_rmse_m",
                f"GNSS RMSE as delivered ({s['delivered_frame']}, no fit) over {s['n_delivered']} images",
                s["delivered_rmse_m"])
    if s.get("cv_rmse_m") is not None:
        return ("cv_rmse_m", f"GNSS cross-validation RMSE over {s['n_cv']} images, each out of sample",
                s["cv_rmse_m"])
    return None


def delivered_lines(s: dict[str, Any]) -> list[str]:
    """The as-delivered bias, and the fitted figure beside it (shape after a fitted similarity)."""
    if s.get("delivered_rmse_m") is None:
        return []
    bias = ", ".join(f"{axis} {round(value, 3) + 0.0:+.3f}"
                     for axis, value in zip("ENU", s["delivered_bias_enu_m"], strict=True))
    lines = [f"as delivered: bias {bias} m, max {s['delivered_max_m']:.3f} m, scale {s['delivered_scale']:.6f}"]
    if s.get("cv_rmse_m") is not None:
        lines.append(f"shape after a fitted similarity: cross-validation RMSE {s['cv_rmse_m']:.3f} m over "
                     f"{s['n_cv']} images (evidence only: the fit absorbs any georeferencing error)")
    return lines


def evidence_lines(s: dict[str, Any]) -> list[str]:
    """The figures that never decide: the consensus fit (in-sample), the split, the least-squares fit."""
    lines = []
    if s.get("consensus_rmse_m") is not None:
        lines.append(f"consensus GNSS RMSE over {s['n_inliers']} inliers: {s['consensus_rmse_m']:.3f} m (evidence "
                     f"only: in-sample), {s['n_outliers']} outlier(s) beyond {s['inlier_threshold_m']:.3g} m")
    if s.get("oos_rmse_m") is not None:
        lines.append(f"hold-out split GNSS RMSE over {s['n_oos']} held-out images: {s['oos_rmse_m']:.3f} m "
                     "(evidence only: out-of-sample, a small sample)")
    if s.get("rmse_m") is not None:
        lines.append(f"in-sample GNSS RMSE over {s['n_common']} images: {s['rmse_m']:.3f} m (evidence only: "
                     "the fit saw these images)")
    return lines


def outlier_headline(s: dict[str, Any]) -> str:
    """Every outlier with its residual, worst first, and what it means; a smooth run as one part."""
    runs, alone = smooth_run_parts(s)
    if alone:
        runs.append(", ".join(f"{name} ({value:.2f} m)" for name, value in alone)
                    + f"; for {'each other' if runs else 'each'}, {OUTLIER_MEANING}")
    named = "; ".join(runs)
    return (f"{s['n_outliers']} image(s) more than {s['inlier_threshold_m']:.3g} m from their GNSS position under "
            f"the consensus fit: {named}")


def external_finding(align: Result, tolerance_m: float, tolerance_given: bool = True) -> Finding:
    """The cameras: outliers fail; otherwise the CV (or as-delivered) GNSS RMSE against the tolerance.

    In-sample numbers and the hold-out split's few out-of-sample images are evidence only;
    the GCP checkpoints are judged by the 3D-points finding.
    """
    s = align.summary
    if gcps_judge_external(s):
        return Finding(EXTERNAL, *external_from_checkpoints(s, tolerance_m, tolerance_given))
    judged = judged_figure(s)
    measured = [(judged[1], judged[2])] if judged else []
    delivered = s.get("delivered_rmse_m") is not None
    sample_of = {"cv_rmse_m": "out_of_sample", "consensus_rmse_m": "in_sample", "oos_rmse_m": "out_of_sample",
                 "in_sample_rmse_m": "in_sample", "gcp_rmse_m": "independent_points"}
    evidence: dict[str, Any] = {
        "tolerance_m": tolerance_m, "tolerance_given": tolerance_given, "source": s.get("source"),
        "judged": judged[0] if judged else None, "cv_rmse_m": s.get("cv_rmse_m"), "n_cv": s.get("n_cv"),
        "consensus_rmse_m": s.get("consensus_rmse_m"), "n_inliers": s.get("n_inliers"),
        "n_outliers": s.get("n_outliers"), "outliers": s.get("outliers", []),
        "outlier_residuals_m": s.get("outlier_residuals_m", []), "inlier_threshold_m": s.get("inlier_threshold_m"),
        "consensus_reason": s.get("consensus_reason"), "oos_rmse_m": s.get("oos_rmse_m"), "n_oos": s.get("n_oos"),
        "in_sample_rmse_m": s.get("rmse_m"), "n_common": s.get("n_common"), "gcp_rmse_m": s.get("gcp_rmse_m"),
        "n_rtk_fixed": s.get("n_rtk_fixed"), "sample_of": sample_of}
    if delivered:
        evidence.update({key: s.get(key) for key in ("delivered_frame", "delivered_rmse_m", "delivered_bias_enu_m",
                                                      "delivered_max_m", "gcp_delivered_rmse_m")})
        sample_of.update(delivered_rmse_m="delivered", gcp_delivered_rmse_m="delivered")
    stated = "" if tolerance_given else " (the default: set --tolerance to the delivery's specification)"
    lines = [f"tolerance: {tolerance_m:g} m{stated}"]
    lines += [f"{label}: {value:.3f} m" for label, value in measured]
    lines += delivered_lines(s) + evidence_lines(s)
    warnings = []
    if judged is not None and judged[0] == "cv_rmse_m" and s["n_cv"] < FEW_OOS:
        warnings.append(f"only {s['n_cv']} GNSS image(s) in the cross-validation: a small sample")
    if s.get("rmse_m") is not None:
        warnings.append("the GNSS RMSE includes the GNSS error itself: consumer GPS is good to metres, "
                        "RTK to centimetres")
    warnings += shape_warnings(s.get("shapes"))
    warnings += s.get("gcp_warnings") or []  # consumer-grade camera GNSS with GCPs: name checkpoints
    warnings += datum_warnings(s, tolerance_m)  # a coarse datum transformation of the GCPs: no fit absorbs it
    if s.get("outliers"):
        lines.append("the tolerance is not judged while an image is an outlier (the cross-validation and "
                     "consensus figures above leave the outliers out)")
        return Finding(EXTERNAL, FAIL, outlier_headline(s), lines, evidence, warnings)
    if s.get("consensus_reason"):
        return Finding(EXTERNAL, FAIL, f"no consensus between the cameras and their GNSS positions: "
                       f"{s['consensus_reason']} (never a pass)", lines, evidence, warnings)
    if not measured:
        reason = s.get("cv_reason") or "no GNSS figure"
        return Finding(EXTERNAL, UNVERIFIED, f"no out-of-sample GNSS figure of the cameras ({reason})",
                       lines, evidence, warnings)
    beyond = [(label, value) for label, value in measured if value > tolerance_m]
    if beyond:
        worst = max(value for _, value in beyond)
        return Finding(EXTERNAL, FAIL, f"beyond tolerance: {worst:.3f} m > {tolerance_m:g} m "
                       f"({'; '.join(label for label, _ in beyond)})", lines, evidence, warnings)
    worst = max(value for _, value in measured)
    return Finding(EXTERNAL, PASS, f"cameras within tolerance: {worst:.3f} m <= {tolerance_m:g} m against "
                   f"the external reference ({'as delivered' if delivered else 'out-of-sample'}; judged: "
                   f"{'; '.join(label for label, _ in measured)})", lines, evidence, warnings)
