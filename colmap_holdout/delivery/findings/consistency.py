"""Internal consistency: the hold-out score, worded "internally consistent", never "accurate"."""

from __future__ import annotations

from colmap_holdout.delivery.findings.finding import FAIL, FEW_OOS, INTERNAL, PASS, WARNING, Finding
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, Result


def internal_finding(score: Result) -> Finding:
    """The hold-out score: no score fails; anything short of perfect is a fragmentation warning."""
    s = score.summary
    confidence = s["confidence"]
    failed = [view["name"] for view in score.rows if not view["localized"]]
    evidence = {"confidence": confidence, "loc_rate": s["loc_rate"], "n_held_out": s["n_held_out"],
                "n_localized": s["n_localized"], "failed_views": failed, "mAA_by_threshold": s["mAA_by_threshold"],
                "median_rot_err_deg": s["median_rot_err_deg"], "median_dir_err_deg": s["median_dir_err_deg"],
                "status": score.status}
    thresholds = ", ".join(s["mAA_by_threshold"] or {})
    lines = [f"confidence (mAA at {thresholds} deg): {confidence:.3f}" if confidence is not None
             else "confidence: none (no held-out view could be evaluated)",
             f"held-out views localised: {s['n_localized']}/{s['n_held_out']} (loc rate {s['loc_rate']:.3f})"]
    warnings = []
    if s["n_held_out"] < FEW_OOS:
        warnings.append(f"only {s['n_held_out']} held-out view(s): a small sample for a hold-out score")
    if score.status == STATUS_NO_EVALUABLE or confidence is None:
        return Finding(INTERNAL, FAIL, "no held-out view could be evaluated: there is no score (never a pass)",
                       lines, evidence, warnings)
    if confidence < 1.0 or failed:
        detail = f"{len(failed)} held-out view(s) failed to re-localise" if failed else \
            "some held-out views disagree with the model"
        return Finding(INTERNAL, WARNING, f"fragmentation warning: {detail} (confidence {confidence:.3f})",
                       lines, evidence, warnings)
    return Finding(INTERNAL, PASS, "internally consistent (every held-out view re-localised within 1 deg); "
                   "this is not a certificate of accuracy", lines, evidence, warnings)
