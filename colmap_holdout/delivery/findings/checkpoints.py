"""``check`` on GCP checkpoints (SPEC "Survey control", "In check"): the external finding and the 3D points' figure.

Where the GCPs fixed the frame (``gcp_reference`` ``model_frame`` or ``control``, and no
camera GNSS judged as before), external accuracy is judged from the checkpoints: the named
ones, else the GCP cross-validation, and as delivered with ``--model-frame``. It PASSes
within the tolerance, FAILs beyond it and for any control outlier (named), and is
UNVERIFIED, naming what is missing, when there is no checkpoint figure. In-sample GCPs
(an ODM project's own) never pass.
"""

from __future__ import annotations

from typing import Any

from colmap_holdout.accuracy.control.frame import CONTROL_REFERENCE as CONTROL
from colmap_holdout.accuracy.control.frame import MODEL_FRAME, OUTLIER_MEANING, outlier_line
from colmap_holdout.accuracy.gnss.datum import DatumTransform, coarse_warning

PASS = "PASS"
FAIL = "FAIL"
UNVERIFIED = "UNVERIFIED"
#: Check summary fields taken from the align summary when GCPs were judged (batch rows read them).
GCP_CHECK_FIELDS = ("gcp_reference", "n_control", "n_checkpoints", "checkpoint_rmse_m", "gcp_cv_rmse_m",
                    "control_outliers")

Verdict = tuple[str, str, list[str], dict[str, Any], list[str]]


def gcps_judge_external(s: dict[str, Any]) -> bool:
    """The checkpoints judge external accuracy: the GCPs fixed the frame, and camera GNSS is not judged as before."""
    return s.get("gcp_reference") in (MODEL_FRAME, CONTROL) and bool(s.get("checkpoints_named")
                                                                     or not s.get("n_common"))


def datum_warnings(s: dict[str, Any], tolerance_m: float) -> list[str]:
    """The GCP files' datum transformations too coarse for the tolerance, where no fit absorbs their shift.

    The control similarity absorbs a constant shift common to every GCP (one transformation
    for all); against the camera GNSS, or as delivered, nothing does.
    """
    transforms = [DatumTransform.from_dict(data) for data in s.get("gcp_transforms") or []]
    reference = s.get("gcp_reference")
    if reference == CONTROL and len({t.transformation for t in transforms}) <= 1:
        return []
    where = {CONTROL: "between the control points and the checkpoints",
             MODEL_FRAME: "as delivered (no fit)"}.get(str(reference), "against the camera GNSS")
    return [warning for t in transforms if (warning := coarse_warning(t, tolerance_m, where)) is not None]


def checkpoint_figure(s: dict[str, Any]) -> tuple[str, str, float, int, int] | None:
    """The checkpoint figure: its key, label, value, checkpoint count and control count (None without one)."""
    n_control = s.get("n_control") or 0
    if s.get("gcp_reference") == MODEL_FRAME and s.get("checkpoint_rmse_m") is not None:
        n = s["n_checkpoints"]
        return ("checkpoint_rmse_m", f"GCP RMSE as delivered ({s.get('gcp_frame')}, no fit) over {n} points",
                s["checkpoint_rmse_m"], n, n_control)
    if s.get("checkpoint_rmse_m") is not None:
        n = s["n_checkpoints"]
        label = (f"checkpoint RMSE over {n} points after the control similarity" if s.get("gcp_reference") == CONTROL
                 else f"GCP RMSE over {n} points")
        return "checkpoint_rmse_m", label, s["checkpoint_rmse_m"], n, n_control
    if s.get("gcp_cv_rmse_m") is not None and s.get("gcp_reference") != MODEL_FRAME:
        n = s["n_gcp_cv"]
        return ("gcp_cv_rmse_m", f"GCP cross-validation RMSE over {n} points, each out of sample",
                s["gcp_cv_rmse_m"], n, n - 1)
    return None


def points_figure(s: dict[str, Any]) -> tuple[str, float] | None:
    """The 3D points' GCP figure: ``checkpoint_rmse_m``, else ``gcp_cv_rmse_m``; never control or in-sample points."""
    figure = checkpoint_figure(s)
    return (figure[1], figure[2]) if figure is not None else None


def missing_reason(s: dict[str, Any]) -> str:
    """What is missing for a checkpoint figure."""
    if s.get("gcp_in_sample") and not s.get("checkpoints_named"):
        return ("only the delivery's own GCPs (in-sample: ODM fitted the model to them); name checkpoints or give "
                "them in their own file (--checkpoints)")
    if s.get("gcp_reference") == MODEL_FRAME:
        return "no checkpoint is triangulated (as delivered, 1 triangulated checkpoint is needed)"
    if s.get("control_reason"):
        return f"{s['control_reason']} (3 control points that are not collinear are needed)"
    if s.get("checkpoints_named"):
        return "no named checkpoint is triangulated (seen in at least 2 registered images)"
    return s.get("gcp_cv_reason") or "no GCP figure"


def outlier_headline(s: dict[str, Any]) -> str:
    """Every control outlier by name with its leave-one-out error."""
    named = "; ".join(outlier_line(name, error).removesuffix(f": {OUTLIER_MEANING}")
                      for name, error in zip(s["control_outliers"], s.get("control_outlier_errors_m", []),
                                             strict=False))
    return f"{len(s['control_outliers'])} control outlier(s): {named}: {OUTLIER_MEANING}"


def external_from_checkpoints(s: dict[str, Any], tolerance_m: float, tolerance_given: bool) -> Verdict:
    """Verdict, headline, lines, evidence and warnings of external accuracy judged on the checkpoints."""
    figure = checkpoint_figure(s)
    evidence = {"tolerance_m": tolerance_m, "tolerance_given": tolerance_given, "judged": figure[0] if figure else None,
                **{key: s.get(key) for key in (*GCP_CHECK_FIELDS, "control_rmse_m", "n_gcp_cv", "gcp_in_sample",
                                               "checkpoints_named", "gcp_height_unit")}}
    stated = "" if tolerance_given else " (the default: set --tolerance to the delivery's specification)"
    lines = [f"tolerance: {tolerance_m:g} m{stated}"]
    if figure is not None:
        lines.append(f"{figure[1]}: {figure[2]:.3f} m")
        if figure[0] == "gcp_cv_rmse_m" and (s.get("n_gcp_cv_all") or 0) > figure[3]:
            lines.append(f"GCP cross-validation RMSE over all {s['n_gcp_cv_all']} points, the control outliers "
                         f"included: {s['gcp_cv_rmse_all_m']:.3f} m")
        lines.append(f"judged: {figure[3]} checkpoints (control: {figure[4]} points)")
    if s.get("gcp_reference") == MODEL_FRAME and not s.get("checkpoints_named") and not s.get("gcp_in_sample"):
        lines.append("every GCP of --gcps is judged as a checkpoint: name them with --checkpoints if some were "
                     "control points of the delivery")
    if s.get("control_rmse_m") is not None:
        n_fitted = s.get("n_control_fitted", s.get("n_control"))
        lines.append(f"control RMSE over {n_fitted} points: {s['control_rmse_m']:.3f} m (in-sample: the fit saw "
                     "these points)")
    warnings = [*(s.get("gcp_warnings") or []), *(s.get("gcp_input_warnings") or []),
                *datum_warnings(s, tolerance_m)]
    if s.get("control_outliers"):
        return FAIL, outlier_headline(s), lines, evidence, warnings
    if figure is None:
        return UNVERIFIED, f"no checkpoint figure: {missing_reason(s)}", lines, evidence, warnings
    if figure[2] > tolerance_m:
        return (FAIL, f"checkpoints beyond tolerance: {figure[2]:.3f} m > {tolerance_m:g} m ({figure[1]})", lines,
                evidence, warnings)
    return (PASS, f"checkpoints within tolerance: {figure[2]:.3f} m <= {tolerance_m:g} m ({figure[1]}; judged: "
            f"{figure[3]} checkpoints (control: {figure[4]} points))", lines, evidence, warnings)
