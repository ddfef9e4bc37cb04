"""``check``: four separate findings about a delivery, and one overall verdict.

The paper's lesson, made operational: completeness, internal consistency, the accuracy of
the cameras and that of the 3D points are different questions, and a perfect internal
score certifies nothing.

- **Completeness**: the registration rate, the number of models and the share of the
  registered images that sit in the scored model. FAIL below ``min_registration`` or when
  the delivery is split into several models.
- **Internal consistency**: the hold-out score (:func:`colmap_holdout.holdout.score.score_workspace`).
  No evaluable score is a FAIL; a confidence below 1.0 or a held-out view that failed is a
  fragmentation WARNING; otherwise PASS, worded "internally consistent", never "accurate".
- **External accuracy** (the cameras): from :func:`colmap_holdout.accuracy.align.align_workspace`.
  FAIL whenever the consensus fit finds an outlier (a camera or its GNSS tag is wrong; each
  is named with its residual) or finds no consensus at all. Otherwise the cross-validation
  RMSE over every consensus inlier (``cv_rmse_m``), or with ``--model-frame`` the RMSE of
  the model as delivered (no fit), against a tolerance in metres. PASS within it, FAIL
  beyond it, UNVERIFIED without any external reference. The hold-out split's 2-4 image
  ``oos_rmse_m`` is evidence only.
- **3D points**: the GCP checkpoints (as delivered with ``--model-frame``) and a reference
  surface (``surface_dz_*``) decide: PASS within the tolerance, FAIL beyond it. Without
  them the depth profile decides: FAIL when the camera GNSS puts the focal length
  elsewhere, PASS when ``depth_uncertainty_m`` (plus that offset) is within the
  tolerance, otherwise UNVERIFIED (the images and camera GNSS leave the depth free).
  A red focal drift and a barometric ratio off by more than 5% are warnings.

Overall: FAIL if any finding fails, otherwise UNVERIFIED if any finding could not be
verified (no external reference; no database to count registrations against; the depth
scale unverified), otherwise PASS. Warnings never turn a verdict into a pass or a fail; they are listed beside it.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.consensus import OUTLIER_MEANING
from colmap_holdout.accuracy.gnss import collect_gnss
from colmap_holdout.accuracy.gnss.sources import available_sources, workspace_request
from colmap_holdout.accuracy.options import ReferenceOptions, ordered
from colmap_holdout.accuracy.points import depth_warnings
from colmap_holdout.accuracy.shapes import shape_warnings, smooth_run_parts
from colmap_holdout.accuracy.sim3 import MIN_POINTS
from colmap_holdout.accuracy.survey_data.fields import SurveyDataRequest, survey_data_fields
from colmap_holdout.delivery.checkpoints import (
    GCP_CHECK_FIELDS,
    external_from_checkpoints,
    gcps_judge_external,
    missing_reason,
    points_figure,
)
from colmap_holdout.delivery.depth_rules import (
    depth_evidence,
    depth_line,
    gnss_elsewhere_line,
    gnss_places_focal_elsewhere,
    metric_profile,
    parts_line,
    profile_fixes_depth,
)
from colmap_holdout.delivery.survey_findings import add_survey_data
from colmap_holdout.delivery.tolerance import no_reference_error, resolve_tolerance, with_label
from colmap_holdout.holdout.score import Progress, ScoreParameters, score_workspace
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED
from colmap_holdout.io.delivered import FORMAT_ODM
from colmap_holdout.io.result import STATUS_NO_EVALUABLE, STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace
from colmap_holdout.meta import CAVEAT

PASS = "PASS"
FAIL = "FAIL"
UNVERIFIED = "UNVERIFIED"
WARNING = "WARNING"
#: A workspace that could not be checked at all (batch rows only).
ERROR = "ERROR"
#: Worst first: the order of batch summaries and the rule for a batch's exit code.
VERDICT_ORDER = (ERROR, FAIL, UNVERIFIED, WARNING, PASS)

DEFAULT_MIN_REGISTRATION = 0.95
#: Metres. A placeholder for the delivery's own specification, stated beside every verdict.
DEFAULT_TOLERANCE_M = 1.0
#: The GCP file looked for in a workspace when ``--gcps`` is not given (OpenDroneMap's name).
GCP_FILE_NAME = "gcp_list.txt"
#: Fewer out-of-sample images than this is flagged as a small sample.
FEW_OOS = 5
OUTPUT_NAME = "holdout_check.json"

COMPLETENESS = "completeness"
INTERNAL = "internal_consistency"
EXTERNAL = "external_accuracy"
POINTS = "points_3d"
#: Align summary fields the check summary carries (batch rows read them).
CHECK_ALIGN_FIELDS = ("cv_rmse_m", "n_cv", "consensus_rmse_m", "n_outliers", "depth_uncertainty_m", "focal_drift",
                      "focal_drift_band", "baro_ratio", "gsd_median_m", "overlap_ge5_share", "n_weakly_tied",
                      "n_orientation_outliers")
FINDING_TITLES = {COMPLETENESS: "Completeness", INTERNAL: "Internal consistency", EXTERNAL: "External accuracy",
                  POINTS: "3D points"}
#: What would settle an unverified depth scale.
SETTLE_DEPTH = ("to settle it: GCP checkpoints (--gcps), a reference surface, oblique images or a second "
                "flight altitude")


#: The JSON ``parameters`` keys in their stable order.
PARAMETER_ORDER = ("min_registration", "tolerance_m", "tolerance_given", "gnss_source", "gnss_file", "crs", "gcps",
                   "fraction", "seed", "holdout", "model_frame", "checkpoint_accuracy", "gnss_accuracy_m",
                   "inlier_threshold_m", "reference_surface", "surface_crs", "surface_radius_m", "depth_factors",
                   "depth_epsilon", "depth_profile", "tolerance_gsd", "orientation_threshold_deg")


@dataclass(frozen=True)
class CheckParameters:
    """Every choice that determines a check: its thresholds, the shared reference options, the split."""

    min_registration: float = DEFAULT_MIN_REGISTRATION
    tolerance_m: float = DEFAULT_TOLERANCE_M
    tolerance_given: bool = False
    options: ReferenceOptions = ReferenceOptions()
    fraction: float = DEFAULT_FRACTION
    seed: int = DEFAULT_SEED
    holdout: tuple[str, ...] = ()
    tolerance_gsd: float | None = None  # --tolerance Ngsd: N times gsd_median_m (tolerance_m is then resolved)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for the JSON ``parameters`` block (the keys flat, in their stable order)."""
        data = {"min_registration": self.min_registration, "tolerance_m": self.tolerance_m,
                "tolerance_given": self.tolerance_given, "fraction": self.fraction, "seed": self.seed,
                "holdout": list(self.holdout), **self.options.to_dict(), "tolerance_gsd": self.tolerance_gsd}
        return ordered(data, PARAMETER_ORDER)

    def score_parameters(self) -> ScoreParameters:
        """The hold-out score's parameters (its defaults, this split)."""
        return ScoreParameters(fraction=self.fraction, seed=self.seed, holdout=self.holdout)

    def align_parameters(self, gcps: Path | None, in_sample: bool = False) -> AlignParameters:
        """The alignment's parameters: the same options (``gcps`` as found, in-sample when ODM's own) and split."""
        return AlignParameters(dataclasses.replace(self.options, gcps=gcps, gcps_in_sample=in_sample),
                               fraction=self.fraction, seed=self.seed, holdout=self.holdout)


@dataclass
class Finding:
    """One of the four answers: a verdict, a one-line headline, its evidence and any warnings."""

    name: str
    verdict: str
    headline: str
    lines: list[str]
    evidence: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    @property
    def title(self) -> str:
        """The finding's name for people."""
        return FINDING_TITLES[self.name]

    def to_dict(self) -> dict[str, Any]:
        """The finding as one JSON row."""
        return {"finding": self.name, "title": self.title, "verdict": self.verdict, "headline": self.headline,
                "lines": self.lines, "warnings": self.warnings, "evidence": self.evidence, "caveat": CAVEAT}


@dataclass
class CheckResult(Result):
    """A check's result, which also carries the score and align documents it was built on."""

    parts: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The stable JSON document, with ``score`` and ``align`` (or null) appended."""
        document = super().to_dict()
        document.update(self.parts)
        return document


def completeness_finding(score_summary: dict[str, Any], min_registration: float,
                         images: str = "database images") -> Finding:
    """Registration rate, number of models and the scored model's share of the registered images.

    ``images`` names what the rate counts: a COLMAP database's images, an OpenSfM/ODM project's.
    """
    models = score_summary["models"]
    n_models = len(models)
    total_registered = sum(model["n_registered"] for model in models)
    scored = score_summary["n_registered"]
    share = scored / total_registered if total_registered else None
    rate = score_summary["registration_rate"]
    n_database = score_summary["n_database_images"]
    evidence = {"registration_rate": rate, "n_registered": scored, "n_database_images": n_database,
                "n_models": n_models, "scored_model": score_summary["scored_model"],
                "scored_model_share": share, "min_registration": min_registration,
                "models": [{"index": m["index"], "n_registered": m["n_registered"]} for m in models]}
    lines = [f"registration rate: {rate:.3f} ({scored}/{n_database} {images} in the scored model)"
             if rate is not None else f"registration rate: unknown (no database); {scored} images registered",
             f"models: {n_models}" + (f" (the scored model holds {share:.1%} of the {total_registered} registered "
                                      "images)" if n_models > 1 and share is not None else "")]
    problems = []
    if n_models > 1:
        sizes = ", ".join(f"sparse/{m['index']}: {m['n_registered']}" for m in models)
        problems.append(f"the delivery is split into {n_models} models ({sizes} images)")
    if rate is not None and rate < min_registration:
        problems.append(f"registration rate {rate:.3f} is below --min-registration {min_registration:g}")
    if problems:
        return Finding(COMPLETENESS, FAIL, "; ".join(problems), lines, evidence)
    if rate is None:
        return Finding(COMPLETENESS, UNVERIFIED, "one model, but no database to count the unregistered images",
                       lines, evidence)
    return Finding(COMPLETENESS, PASS, f"one model holding {rate:.1%} of the images "
                   f"(at least {min_registration:.0%} required)", lines, evidence)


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


def surface_figures(s: dict[str, Any]) -> list[tuple[str, float]]:
    """A reference surface's |median dz| and NMAD of dz (``surface_*`` of ``align``), when one was given."""
    if s.get("surface_n") is None or s.get("surface_dz_median_m") is None:
        return []
    where = f"the reference surface ({s['surface_n']} points)"
    return [(f"|median dz| against {where}", abs(s["surface_dz_median_m"])),
            (f"NMAD of dz against {where}", s["surface_dz_nmad_m"])]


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


def points_finding(s: dict[str, Any], tolerance_m: float) -> Finding:
    """The 3D points, by SPEC's rules in order: checkpoints and a surface; the camera GNSS elsewhere; the profile.

    A pure function of the align summary. Without checkpoints or a surface, the finding
    FAILs when the camera GNSS puts the focal length elsewhere (3 sigma, offset beyond the
    tolerance), PASSes only when ``depth_uncertainty_m`` plus the counted GNSS offset is
    within the tolerance, and is otherwise UNVERIFIED; a failed or skipped profile never passes.
    """
    gcp = judged_gcp_figure(s)
    measured = ([gcp] if gcp is not None else []) + surface_figures(s)
    evidence: dict[str, Any] = {
        "tolerance_m": tolerance_m, "gcp_rmse_m": s.get("gcp_rmse_m"),
        "gcp_delivered_rmse_m": s.get("gcp_delivered_rmse_m"),
        **{key: s.get(key) for key in ("surface_n", "surface_dz_median_m", "surface_dz_rmse_m", "surface_dz_nmad_m",
                                       "surface_dz_p5_m", "surface_dz_p95_m", "surface_n_uncovered")},
        **depth_evidence(s)}
    lines = [f"tolerance: {tolerance_m:g} m"] + [f"{label}: {value:.3f} m" for label, value in measured]
    if gcp is None and s.get("gcp_in_sample"):  # an ODM project's own GCPs: say why they do not decide
        lines.append(f"GCP checkpoints: none, {missing_reason(s)}")
    line = depth_line(s)
    lines += ([line] if line else []) + evidence_of_points(s)
    warnings = depth_warnings(s)
    elsewhere = gnss_places_focal_elsewhere(s, tolerance_m)
    if measured and elsewhere:
        warnings.append(f"{gnss_elsewhere_line(s)}; the direct measurements decide")
    beyond = [(label, value) for label, value in measured if value > tolerance_m]
    if beyond:
        worst = max(value for _, value in beyond)
        return Finding(POINTS, FAIL, f"3D points beyond tolerance: {worst:.3f} m > {tolerance_m:g} m "
                       f"({'; '.join(label for label, _ in beyond)})", lines, evidence, warnings)
    if measured:
        worst = max(value for _, value in measured)
        return Finding(POINTS, PASS, f"3D points verified within tolerance: {worst:.3f} m <= {tolerance_m:g} m "
                       f"({'; '.join(label for label, _ in measured)})", lines, evidence, warnings)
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


def overall_verdict(findings: Sequence[Finding]) -> str:
    """FAIL if any finding fails, otherwise UNVERIFIED if any is unverified, otherwise PASS."""
    verdicts = {finding.verdict for finding in findings}
    if FAIL in verdicts:
        return FAIL
    if UNVERIFIED in verdicts:
        return UNVERIFIED
    return PASS


def lowered(title: str) -> str:
    """A finding's title inside a sentence ("External accuracy" -> "external accuracy"; "3D points" stays)."""
    return title[:1].lower() + title[1:]


def overall_headline(verdict: str, findings: Sequence[Finding]) -> str:
    """The overall verdict explained in words (without the verdict itself)."""
    if verdict == FAIL:
        return "failing findings: " + ", ".join(lowered(f.title) for f in findings if f.verdict == FAIL)
    warned = [f for f in findings if f.verdict == WARNING]
    suffix = f"; warning on {', '.join(lowered(f.title) for f in warned)}" if warned else ""
    if verdict == UNVERIFIED:
        unverified = ", ".join(lowered(f.title) for f in findings if f.verdict == UNVERIFIED)
        return f"unverified findings: {unverified}{suffix}"
    return ("complete, internally consistent, and the cameras and 3D points within tolerance of the external "
            "reference" + suffix)


def gcp_file(workspace: Workspace, explicit: Path | None) -> Path | None:
    """``--gcps`` when given, else ``WORKSPACE/gcp_list.txt`` when present."""
    if explicit is not None:
        return explicit
    candidate = workspace.root / GCP_FILE_NAME
    return candidate if candidate.is_file() else None


def has_gcps(workspace: Workspace, params: CheckParameters, gcps: Path | None) -> bool:
    """GCPs to check against: a GCP file (given or found), a checkpoint file, or the delivery's own points."""
    return gcps is not None or params.options.checkpoints is not None or bool(
        workspace.delivery is not None and workspace.delivery.gcps)


def own_gcps(workspace: Workspace, params: CheckParameters) -> bool:
    """The GCP file is an ODM project's own gcp_list.txt, found, not given: ODM fitted to it (in-sample)."""
    return params.options.gcps is None and workspace.delivery is not None and workspace.delivery.format == FORMAT_ODM


def missing_gnss_reason(workspace: Workspace, params: CheckParameters) -> str | None:
    """Why no GNSS alignment is possible (None when one is): absence is UNVERIFIED, not an error."""
    request = workspace_request(workspace, params.options.gnss_source, params.options.gnss_file, params.options.crs)
    if not available_sources(request):
        return "no GNSS source (no database, no images folder, no --gnss file)"
    names = workspace.registered_names
    collection = collect_gnss(request, names, set(names) | set(workspace.database_images or []))
    found = sum(name in collection.fixes for name in names)
    if found < MIN_POINTS:
        tried = ", ".join(collection.tried) or "no source"
        return (f"only {found} of {len(names)} registered images have a GNSS position (tried: {tried}); "
                f"a similarity needs at least {MIN_POINTS}")
    return None


def checkpoint_file(params: CheckParameters) -> Path | None:
    """``--checkpoints FILE`` (None for names)."""
    text = params.options.checkpoints
    return Path(text) if text is not None and Path(text).is_file() else None


def sha256_file(path: Path) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def input_hashes(model_folders: Iterable[Path], database_path: Path | None,
                 extra: Iterable[Path | None] = ()) -> dict[str, str]:
    """sha256 of every file of every model, the database (and its WAL) and the GNSS/GCP files."""
    paths: list[Path] = []
    for folder in model_folders:
        paths += sorted(p for p in folder.iterdir() if p.is_file())
    if database_path is not None:
        paths.append(database_path)
        wal = database_path.with_name(database_path.name + "-wal")
        if wal.is_file():
            paths.append(wal)
    paths += [p for p in extra if p is not None and p.is_file()]
    return {str(path.resolve()): sha256_file(path) for path in paths}


def workspace_hashes(workspace: Workspace, params: CheckParameters) -> dict[str, str]:
    """The input hashes of a loaded workspace (an OpenSfM delivery's: every file it read)."""
    extra = [params.options.gnss_file, gcp_file(workspace, params.options.gcps), params.options.reference_surface,
             checkpoint_file(params)]
    if workspace.delivery is not None:
        return input_hashes([], None, [*workspace.delivery.files, *extra])
    return input_hashes([m.path for m in workspace.models], workspace.database_path, extra)


def check_workspace(workspace: Workspace, params: CheckParameters, progress: Progress | None = None) -> CheckResult:
    """The four findings and the overall verdict of one loaded workspace."""
    reason = missing_gnss_reason(workspace, params)
    gcps = gcp_file(workspace, params.options.gcps)
    referenced = reason is None or has_gcps(workspace, params, gcps)  # camera GNSS, or GCPs that fix the frame
    if params.tolerance_gsd is not None and not referenced:
        raise no_reference_error(params.tolerance_gsd, reason or "no external reference")
    score = score_workspace(workspace, params.score_parameters(), progress)
    counted = "images of the project" if workspace.delivery is not None else "database images"  # OpenSfM/ODM
    findings = [completeness_finding(score.summary, params.min_registration, counted), internal_finding(score)]
    notes: list[str] = []
    align: Result | None = None
    tolerance_m, tolerance_label = params.tolerance_m, None
    if referenced:
        align = align_workspace(workspace, params.align_parameters(gcps, own_gcps(workspace, params)))
        if params.tolerance_gsd is not None:
            tolerance_m, tolerance_label = resolve_tolerance(params.tolerance_gsd, align.summary)
        findings.append(external_finding(align, tolerance_m, params.tolerance_given))
        findings.append(points_finding(align.summary, tolerance_m))
        if tolerance_label is not None:
            findings[2:] = [with_label(f, tolerance_m, tolerance_label) for f in findings[2:]]
        add_survey_data(findings, align.summary, COMPLETENESS, EXTERNAL)
    else:  # no camera GNSS and no GCPs
        why = reason or "no external reference"
        if params.options.reference_surface is not None:
            why += (f"; the reference surface {params.options.reference_surface} cannot be used without the "
                    "camera-based GNSS similarity")
        findings.append(no_reference_finding(why, params.tolerance_m))
        findings.append(no_points_finding(why))
        model_units, _ = survey_data_fields(workspace.reconstruction, workspace.scored.path, None, SurveyDataRequest())
        add_survey_data(findings, model_units, COMPLETENESS, EXTERNAL)  # GSD in model units, and why no grid
    verdict = overall_verdict(findings)
    warnings = [f"{f.title}: {w}" for f in findings for w in f.warnings]
    warnings += [f"{f.title}: {f.headline}" for f in findings if f.verdict == WARNING]
    summary = {
        "verdict": verdict,
        "headline": overall_headline(verdict, findings),
        "findings": {f.name: f.verdict for f in findings},
        "warnings": warnings,
        "tolerance_m": tolerance_m,
        "tolerance_gsd": params.tolerance_gsd,
        "tolerance_label": tolerance_label or f"{tolerance_m:g} m",
        "min_registration": params.min_registration,
        "confidence": score.summary["confidence"],
        "loc_rate": score.summary["loc_rate"],
        "registration_rate": score.summary["registration_rate"],
        "n_models": score.summary["n_models"],
        "oos_rmse_m": align.summary.get("oos_rmse_m") if align else None,
        **{key: align.summary.get(key) if align else None for key in CHECK_ALIGN_FIELDS},
        "outliers": align.summary.get("outliers", []) if align else [],
        "outlier_residuals_m": align.summary.get("outlier_residuals_m", []) if align else [],
        "gcp_rmse_m": align.summary.get("gcp_rmse_m") if align else None,
        "delivered_rmse_m": align.summary.get("delivered_rmse_m") if align else None,
        "input_hashes": workspace_hashes(workspace, params),
    }
    if align is not None and "gcp_reference" in align.summary:
        summary.update({key: align.summary.get(key) for key in GCP_CHECK_FIELDS})
        if reason is not None:
            notes.append(f"no camera GNSS ({reason}): the GCPs fix the frame")
    if align is None:
        notes.append(f"external accuracy UNVERIFIED: {reason}")
    inputs = {**score.inputs, "image_path": str(workspace.image_path) if workspace.image_path else None,
              "gnss_file": str(params.options.gnss_file) if params.options.gnss_file else None,
              "gcps": str(gcps) if gcps else None}
    parts = {"score": part_document(score), "align": part_document(align) if align else None}
    status = STATUS_OK
    return CheckResult("check", inputs, params.to_dict(), status, summary, "findings",
                       [f.to_dict() for f in findings], notes, parts)


def part_document(result: Result) -> dict[str, Any]:
    """A sub-result without the fields the check document already carries."""
    document = result.to_dict()
    for key in ("schema_version", "tool", "caveat"):
        document.pop(key, None)
    return document
