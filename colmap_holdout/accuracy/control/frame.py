"""Which reference fixes the frame for the GCPs (SPEC "Survey control: GCPs as the reference"), and their figures.

The first that applies:

1. ``model_frame``: the delivery is in its own CRS. Checkpoints are compared as delivered,
   with no fit and no camera GNSS needed. An ODM project's own gcp_list.txt is in-sample.
2. ``control``: checkpoints are named, or there is no camera GNSS. The control similarity
   (:mod:`colmap_holdout.accuracy.control.similarity`) fixes the frame; without named checkpoints the
   GCP cross-validation is the out-of-sample figure.
3. ``camera_gnss``: the camera similarity, as before; every GCP is a checkpoint, and the
   GCP cross-validation goes beside it as evidence.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.cameras.delivered import ModelFrame, delivered_gcps, model_to_local, parse_model_frame
from colmap_holdout.accuracy.control.gcps import (
    CHECKPOINT,
    CONTROL,
    PlacedGcp,
    error_rows,
    error_summary,
    evaluate_gcps,
    survey_enu,
)
from colmap_holdout.accuracy.control.similarity import columns_swapped, control_fit, leave_one_out
from colmap_holdout.accuracy.gnss.frames import LocalFrame
from colmap_holdout.accuracy.sim3 import ResidualStats, Similarity, fit_similarity, rms, vector_fields
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.errors import BadInputError

Array = NDArray[np.float64]

MODEL_FRAME = "model_frame"
CONTROL_REFERENCE = "control"
CAMERA_GNSS = "camera_gnss"
#: A median GCP farther than this from the median camera does not belong to the cameras' frame.
MAX_GCP_DISTANCE_M = 10_000.0
#: Camera GNSS at or above this sigma (m) is consumer-grade.
CONSUMER_SIGMA_M = 0.5
CONSUMER_WARNING = ("the camera GNSS is consumer-grade: name checkpoints (--checkpoints) to georeference on the "
                    "control points, as survey practice does")
ALL_CHECKPOINTS_NOTE = ("every GCP of --gcps is judged as a checkpoint, as delivered: name them with --checkpoints if "
                        "some were control points of the delivery")
IN_SAMPLE_NOTE = ("the GCPs are the delivery's own gcp_list.txt: ODM fitted the model to them, so their errors as "
                  "delivered are in-sample (never enough to pass); name checkpoints or give them in their own file "
                  "(--checkpoints)")
OUTLIER_MEANING = "mislabelled, mis-clicked or mis-surveyed"


@dataclass(frozen=True)
class CameraReference:
    """What the camera GNSS gives the GCPs: its similarity and frame, the cameras' ENU positions and sigma."""

    similarity: Similarity
    frame: LocalFrame
    enu: Array
    sigma_m: float | None


@dataclass(frozen=True)
class GcpRequest:
    """How the GCPs are to be judged: named checkpoints, the declared frame, in-sample, H, the height unit."""

    named: bool
    model_frame: str | None
    in_sample: bool
    checkpoint_accuracy: tuple[float, float] | None
    height_unit: str
    centres: Array  # every registered camera centre, model frame (for the distance test as delivered)


@dataclass
class GcpOutcome:
    """Summary fields, per-GCP rows, notes; the similarity and frame that map the model to metres (or None)."""

    reference: str
    summary: dict[str, Any]
    rows: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)
    similarity: Similarity | None = None
    frame: LocalFrame | None = None
    sample_of: dict[str, str] = field(default_factory=dict)


def choose_reference(camera: CameraReference | None, request: GcpRequest) -> str:
    """``model_frame``, ``control`` or ``camera_gnss``: the first that applies."""
    if request.model_frame is not None:
        return MODEL_FRAME
    if request.named or camera is None:
        return CONTROL_REFERENCE
    return CAMERA_GNSS


def with_role(placed: list[PlacedGcp], role: str) -> list[PlacedGcp]:
    """Every GCP in the given role."""
    return [dataclasses.replace(g, point=dataclasses.replace(g.point, role=role)) for g in placed]


def check_distance(survey: Array, cameras: Array, what: str) -> None:
    """Bad input when the median GCP lies more than 10 km from the median camera (same ENU frame)."""
    if not len(survey) or not len(cameras):
        return
    distance = float(np.linalg.norm(np.median(survey, axis=0) - np.median(cameras, axis=0)))
    if not distance <= MAX_GCP_DISTANCE_M:
        raise BadInputError(f"{what}: the GCPs lie {distance / 1000:,.0f} km from the cameras: swapped columns, a "
                            "wrong CRS or a wrong zone?")


def figure_fields(prefix: str, vectors: Array | None) -> dict[str, float | None]:
    """``{prefix}rmse_m``, ``_h_m``, ``_v_m`` of some error vectors (all None without any)."""
    stats = ResidualStats.of(vectors if vectors is not None else np.empty((0, 3)))
    return {f"{prefix}rmse_m": stats.rmse, f"{prefix}rmse_h_m": stats.rmse_h, f"{prefix}rmse_v_m": stats.rmse_v}


def cross_validation(placed: list[PlacedGcp], frame: LocalFrame, rows: list[dict[str, Any]],
                     outliers: Collection[str] = ()) -> tuple[dict[str, Any], Array | None]:
    """The GCP cross-validation: each triangulated GCP under the fit on the others (rows gain ``cv_error_*``).

    Named control outliers stay out of every fit and of ``gcp_cv_*``; each is measured under
    the fit on all the kept points, and ``gcp_cv_rmse_all_m`` (``n_gcp_cv_all``) counts every
    point, as the camera cross-validation's ``cv_rmse_all_m`` does.
    """
    done = [g for g in placed if g.xyz is not None]
    kept = [g for g in done if g.point.name not in outliers]
    left_out = [g for g in done if g.point.name in outliers]
    vectors = None
    if len(kept) >= 4:
        vectors = leave_one_out(np.array([g.xyz for g in kept]), survey_enu([g.point for g in kept], frame))
    besides = f" besides {len(left_out)} control outlier(s)" if left_out else ""
    reason = None if vectors is not None else (
        f"the GCP cross-validation needs at least 4 triangulated GCPs, got {len(kept)}{besides}" if len(kept) < 4
        else "a leave-one-out fit of the GCPs is degenerate (collinear points)")
    by_name = dict(zip((g.point.name for g in kept), vectors if vectors is not None else [], strict=False))
    if vectors is not None and left_out:
        fit = fit_similarity(np.array([g.xyz for g in kept]), survey_enu([g.point for g in kept], frame),
                             "the GCP cross-validation")
        for gcp in left_out:
            mapped = fit.apply(np.asarray(gcp.xyz).reshape(1, 3))[0]
            by_name[gcp.point.name] = mapped - survey_enu([gcp.point], frame)[0]
    for row in rows:
        vector = by_name.get(row["gcp"])
        row["cv_error_m"] = float(np.linalg.norm(vector)) if vector is not None else None
        row["cv_error_enu_m"] = vector.tolist() if vector is not None else None
    every = np.array(list(by_name.values())).reshape(-1, 3) if vectors is not None else None
    return {**figure_fields("gcp_cv_", vectors), "n_gcp_cv": len(vectors) if vectors is not None else 0,
            "gcp_cv_rmse_all_m": ResidualStats.of(every).rmse if every is not None else None,
            "n_gcp_cv_all": len(every) if every is not None else 0, "gcp_cv_reason": reason}, vectors


def role_counts(placed: list[PlacedGcp]) -> dict[str, int]:
    """Triangulated control points and checkpoints."""
    done = [g for g in placed if g.xyz is not None]
    return {"n_control": sum(g.point.role == CONTROL for g in done),
            "n_checkpoints": sum(g.point.role == CHECKPOINT for g in done)}


def camera_outcome(placed: list[PlacedGcp], camera: CameraReference, request: GcpRequest) -> GcpOutcome:
    """Camera GNSS, no named checkpoints: every GCP a checkpoint of the camera similarity; the CV beside it."""
    placed = with_role(placed, CHECKPOINT)
    check_distance(survey_enu([g.point for g in placed], camera.frame), camera.enu, "--gcps")
    summary, rows = evaluate_gcps(placed, camera.similarity, camera.frame, request.checkpoint_accuracy)
    cv, _ = cross_validation(placed, camera.frame, rows)
    summary.update({**role_counts(placed), "control_rmse_m": None,
                    **{key.replace("gcp_", "checkpoint_"): summary[key] for key in
                       ("gcp_rmse_m", "gcp_rmse_h_m", "gcp_rmse_v_m")}, "control_outliers": [], **cv})
    notes = []
    if camera.sigma_m is not None and camera.sigma_m >= CONSUMER_SIGMA_M:
        summary["gcp_warnings"] = [CONSUMER_WARNING]
        notes.append(CONSUMER_WARNING)
    sample_of = {"checkpoint_rmse_m": "independent_points", "gcp_cv_rmse_m": "out_of_sample"}
    return GcpOutcome(CAMERA_GNSS, summary, rows, notes, camera.similarity, camera.frame, sample_of)


def swapped_target(points: list[Any]) -> Array | None:
    """The control survey with X and Y swapped, in ENU metres around its own median; None when undefined."""
    if not points or any(p.swapped is None for p in points):
        return None
    lat, lon, h = (np.array([p.swapped[k] for p in points]) for k in range(3))
    enu = LocalFrame.around(lat, lon, h).enu(lat, lon, h)
    return enu if np.all(np.isfinite(enu)) else None


def outlier_line(name: str, error_m: float) -> str:
    """One control outlier, as SPEC words it."""
    return f"control point {name} is {error_m:.1f} m off the others: {OUTLIER_MEANING}"


def outlier_lines(names: list[str], residuals: list[Array]) -> list[str]:
    """One line per control outlier."""
    return [outlier_line(name, float(np.linalg.norm(r))) for name, r in zip(names, residuals, strict=True)]


def control_outcome(placed: list[PlacedGcp], request: GcpRequest) -> GcpOutcome:
    """The control similarity: control outliers, control RMSE, and the checkpoints (or the GCP cross-validation)."""
    control = [g for g in placed if g.xyz is not None and g.point.role == CONTROL]
    anchor = [g.point for g in control] or [g.point for g in placed]
    frame = LocalFrame.around(*(np.array([getattr(p, k) for p in anchor]) for k in ("lat", "lon", "h")))
    source = np.array([g.xyz for g in control], dtype=np.float64).reshape(-1, 3)
    target = survey_enu([g.point for g in control], frame)
    swapped = swapped_target([g.point for g in control])
    if columns_swapped(source, target, swapped):
        raise BadInputError("--gcps: the X and Y columns are swapped: the control points fit more than 10 times "
                            "better with them exchanged (X must be the easting or longitude, Y the northing or "
                            "latitude)")
    h_m = request.checkpoint_accuracy[0] if request.checkpoint_accuracy else None
    fit = control_fit(source, target, h_m)
    outliers = [control[i].point.name for i in fit.outliers]
    notes = outlier_lines(outliers, [fit.outlier_residuals[i] for i in fit.outliers])
    if fit.similarity is not None:
        rows, errors = error_rows(placed, fit.similarity, frame)
    else:
        rows, errors = [g.base_row() for g in placed], {}
        notes.append(f"no control similarity: {fit.reason}; there is no GCP figure (never a pass)")
    kept = {control[i].point.name for i in fit.kept}
    for row in rows:
        row["outlier"] = row["gcp"] in outliers
        row["in_sample"] = row["role"] == CONTROL
    for name, index in zip(outliers, fit.outliers, strict=True):
        next(r for r in rows if r["gcp"] == name).update(vector_fields("loo_error", fit.outlier_residuals[index]))
    checkpoints = [errors[g.point.name] for g in placed if g.point.role == CHECKPOINT and g.point.name in errors]
    control_errors = [errors[name] for name in kept if name in errors]
    summary: dict[str, Any] = {
        **role_counts(placed), "n_gcps_triangulated": sum(g.xyz is not None for g in placed),
        "control_rmse_m": rms(np.linalg.norm(np.array(control_errors).reshape(-1, 3), axis=1)) if control_errors
        else None, "n_control_fitted": len(control_errors), "control_reason": fit.reason, "control_outliers": outliers,
        "control_outlier_errors_m": [float(np.linalg.norm(fit.outlier_residuals[i])) for i in fit.outliers],
        "control_similarity": fit.similarity.to_dict() if fit.similarity else None,
        "control_origin": {"lat": frame.lat0, "lon": frame.lon0, "h": frame.h0}}
    sample_of = {"control_rmse_m": "in_sample", "checkpoint_rmse_m": "out_of_sample", "gcp_cv_rmse_m": "out_of_sample"}
    if request.named:
        summary.update(error_summary(len(placed), checkpoints, request.checkpoint_accuracy,
                                     "GCP checkpoints after the control similarity"))
        summary["n_gcps_triangulated"] = sum(g.xyz is not None for g in placed)
        summary.update(figure_fields("checkpoint_", np.array(checkpoints).reshape(-1, 3) if checkpoints else None))
        summary["checkpoint_reason"] = None if checkpoints else "no named checkpoint was triangulated"
        summary.update({"gcp_cv_rmse_m": None, "n_gcp_cv": 0, "gcp_cv_rmse_all_m": None, "n_gcp_cv_all": 0,
                        "gcp_cv_reason": "checkpoints are named"})
    else:
        cv, vectors = cross_validation(placed, frame, rows, outliers)
        summary.update({"n_gcps": len(placed), **figure_fields("gcp_", None), "gcp_median_m": None,
                        "gcp_max_m": None, **figure_fields("checkpoint_", None),
                        "checkpoint_reason": "no checkpoint named: the GCP cross-validation is the out-of-sample "
                                             "figure", **cv,
                        "survey_gcp_cv": survey_statistics(vectors if vectors is not None else np.empty((0, 3)),
                                                        request.checkpoint_accuracy,
                                                        "GCP cross-validation errors (each GCP out of sample)"
                                                        ).to_dict()})
    return GcpOutcome(CONTROL_REFERENCE, summary, rows, notes, fit.similarity, frame if fit.similarity else None,
                      sample_of)


def delivered_outcome(placed: list[PlacedGcp], camera: CameraReference | None, request: GcpRequest) -> GcpOutcome:
    """As delivered in the declared frame: no fit; checkpoints (or in-sample control) against their survey."""
    assert request.model_frame is not None
    model_frame = parse_model_frame(request.model_frame)
    notes = []
    if request.in_sample:
        placed = with_role(placed, CONTROL)
        notes.append(IN_SAMPLE_NOTE)
    elif not request.named:
        placed = with_role(placed, CHECKPOINT)
        notes.append(ALL_CHECKPOINTS_NOTE)
    if camera is not None:
        frame = camera.frame
        summary, rows = evaluate_gcps(placed, camera.similarity, frame, request.checkpoint_accuracy)
    else:
        points = [g.point for g in placed]
        frame = LocalFrame.around(*(np.array([getattr(p, k) for p in points]) for k in ("lat", "lon", "h")))
        rows = []
        for gcp in placed:
            row = gcp.base_row()
            if gcp.xyz is not None:
                row.update({"model_xyz": gcp.xyz.tolist(), "survey_enu_m": survey_enu([gcp.point], frame)[0].tolist()})
            rows.append(row)
        summary = {"n_gcps": len(placed), "n_gcps_triangulated": sum(g.xyz is not None for g in placed)}
    if len(request.centres):
        check_distance(survey_enu([g.point for g in placed], frame),
                       model_to_local(model_frame, request.centres, frame), "--gcps")
    by_role = {role: [r for r in rows if r["role"] == role] for role in (CHECKPOINT, CONTROL)}
    checkpoint_fields, checkpoint_rows = delivered_gcps(model_frame, by_role[CHECKPOINT], frame,
                                                        request.checkpoint_accuracy)
    control_fields, control_rows = delivered_gcps(model_frame, by_role[CONTROL], frame, None)
    merged = {r["gcp"]: r for r in checkpoint_rows + control_rows}
    rows = [merged[r["gcp"]] for r in rows]
    for row in rows:
        row["in_sample"] = row["role"] == CONTROL
    summary.update({**checkpoint_fields, **role_counts(placed),
                    "control_rmse_m": control_fields["gcp_delivered_rmse_m"],
                    **{key.replace("gcp_delivered_", "checkpoint_"): checkpoint_fields[key] for key in
                       ("gcp_delivered_rmse_m", "gcp_delivered_rmse_h_m", "gcp_delivered_rmse_v_m")},
                    "control_outliers": [], "gcp_in_sample": request.in_sample, "gcp_frame": model_frame.label,
                    "checkpoint_reason": None if checkpoint_fields["gcp_delivered_rmse_m"] is not None else (
                        "the GCPs are the delivery's own control (in-sample)" if request.in_sample
                        else "no checkpoint was triangulated")})
    if camera is None or request.named or request.in_sample:  # gcp_rmse_m never includes control points
        summary.update({key.replace("checkpoint_", "gcp_"): summary[key] for key in
                        ("checkpoint_rmse_m", "checkpoint_rmse_h_m", "checkpoint_rmse_v_m")})
    sample_of = {"control_rmse_m": "in_sample", "checkpoint_rmse_m": "delivered"}
    similarity = camera.similarity if camera else declared_similarity(model_frame, request.centres, frame)
    return GcpOutcome(MODEL_FRAME, summary, rows, notes, similarity, frame, sample_of)


def declared_similarity(model_frame: ModelFrame, centres: Array, frame: LocalFrame) -> Similarity | None:
    """The declared frame itself as a similarity to ENU metres (a fit of the cameras to their own conversion).

    No data enters it: it only turns the delivery's metres (UTM, ECEF, ...) into a local up-axis frame,
    for what needs metres and an up axis (survey data, depth in metres). None with too few cameras.
    """
    if len(centres) < 3:
        return None
    try:
        return fit_similarity(centres, model_to_local(model_frame, centres, frame), "--model-frame")
    except BadInputError:
        return None


def judge_gcps(placed: list[PlacedGcp], camera: CameraReference | None, request: GcpRequest) -> GcpOutcome:
    """The GCP figures under the reference that fixes the frame, with ``gcp_reference`` and the role counts."""
    reference = choose_reference(camera, request)
    if reference == MODEL_FRAME:
        outcome = delivered_outcome(placed, camera, request)
    elif reference == CONTROL_REFERENCE:
        outcome = control_outcome(placed, request)
    else:
        assert camera is not None
        outcome = camera_outcome(placed, camera, request)
    outcome.summary.update({"gcp_reference": reference, "checkpoints_named": request.named,
                            "gcp_height_unit": request.height_unit})
    outcome.summary.setdefault("gcp_in_sample", False)
    return outcome
