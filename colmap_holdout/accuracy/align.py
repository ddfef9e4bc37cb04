"""``align``: absolute accuracy against GNSS, a ground-truth model, and withheld GCPs (SPEC "align").

Camera centres are fitted to GNSS positions by a seven-parameter similarity in a local
east-north-up frame (metres, pyproj). The in-sample fit uses every image with a position;
the out-of-sample fit uses only the retained images of the hold-out split and is measured
on the held-out ones. Every number says which it is (``summary.sample_of``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.accuracy.cameras.consensus import (
    ConsensusOptions,
    choose_sigma,
    consensus_fit,
    consensus_rows,
    consensus_summary,
    outlier_note,
)
from colmap_holdout.accuracy.cameras.crossval import cross_validate, cv_rows, cv_summary
from colmap_holdout.accuracy.cameras.delivered import DELIVERED_NOTE, deliver, model_to_local, parse_model_frame
from colmap_holdout.accuracy.cameras.shapes import consensus_shapes
from colmap_holdout.accuracy.checkpoint_inputs import checkpoint_files, checkpoint_inputs, checkpoint_paths, gcp_step
from colmap_holdout.accuracy.control.frame import (
    CAMERA_GNSS,
    CONTROL_REFERENCE,
    MODEL_FRAME,
    CameraReference,
    GcpOutcome,
)
from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.elevation_step import elevation_step
from colmap_holdout.accuracy.gnss import GnssCollection, GnssFix, LocalFrame, collect_gnss
from colmap_holdout.accuracy.gnss.capture_time import CaptureTimes
from colmap_holdout.accuracy.gnss.sources import available_sources, capture_times, workspace_request
from colmap_holdout.accuracy.options import ReferenceOptions, ordered
from colmap_holdout.accuracy.points.depth_gnss import GnssAnchor
from colmap_holdout.accuracy.points.evidence import DepthRequest, depth_fields
from colmap_holdout.accuracy.points.surface import SURFACE_FIGURES, evaluate_surface
from colmap_holdout.accuracy.reference import PosedImages, compare_to_reference
from colmap_holdout.accuracy.sim3 import (
    MIN_POINTS,
    ROBUST_DROP_FRACTION,
    ResidualStats,
    Similarity,
    fit_similarity,
    residual_fields,
    residual_vectors,
    robust_refit,
    stats_fields,
)
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.accuracy.survey_data.fields import SurveyDataRequest, survey_data_fields
from colmap_holdout.errors import BadInputError
from colmap_holdout.holdout.geometry import bounding_box_diagonal
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED, choose_holdout
from colmap_holdout.io.result import STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace, read_model

#: Metres: the elevation test's vertical tolerance when none is given (check's default tolerance).
DEFAULT_VERTICAL_TOLERANCE_M = 1.0
#: Second over first singular value of the centred camera centres below which they count as nearly collinear.
COLLINEAR_RATIO = 0.02
IN_SAMPLE = "in_sample"
OUT_OF_SAMPLE = "out_of_sample"
#: No fit at all: the model as delivered in its declared frame (``--model-frame``).
DELIVERED = "delivered"
#: Which summary numbers are in-sample (fit and measured on the same images) or not.
SAMPLE_OF = {
    **dict.fromkeys(("rmse_m", "median_m", "p90_m", "max_m", "rmse_h_m", "rmse_v_m", "robust_rmse_m",
                     "rmse_rel_extent", "scale", "split_train_rmse_m", "median_rot_err_deg",
                     "median_centre_err", "centre_mAA", "gcp_rmse_m", "gcp_rmse_h_m", "gcp_rmse_v_m"), IN_SAMPLE),
    **dict.fromkeys(("oos_rmse_m", "oos_median_m", "oos_p90_m", "oos_max_m", "oos_rmse_h_m", "oos_rmse_v_m",
                     "ref_oos_median_centre_err", "ref_oos_median_rot_err_deg"), OUT_OF_SAMPLE),
    **dict.fromkeys(("consensus_rmse_m", "consensus_rmse_h_m", "consensus_rmse_v_m", "consensus_median_m",
                     "consensus_max_m", "consensus_scale", "survey_consensus", "shapes"), IN_SAMPLE),
    **dict.fromkeys(("cv_rmse_m", "cv_median_m", "cv_p90_m", "cv_max_m", "cv_rmse_h_m", "cv_rmse_v_m",
                     "cv_rmse_all_m", "survey_cv"), OUT_OF_SAMPLE),
    **dict.fromkeys((f"{what}_{figure}" for what in ("delivered", "gcp_delivered")
                     for figure in ("rmse_m", "rmse_h_m", "rmse_v_m", "median_m", "p90_m", "max_m", "bias_enu_m")),
                    DELIVERED),
}
GCP_NOTE = ("GCP errors are independent of the fit (GCPs never enter it), but the similarity itself is the "
            "in-sample camera fit; GCP heights must be on the same vertical datum as the camera positions.")
HEIGHT_NOTE = ("heights are used as the source gives them (EXIF GPSAltitude is often above sea level, not the "
               "ellipsoid); a constant offset is absorbed by the fit, a datum mix is not.")


#: The JSON ``parameters`` keys in their stable order.
PARAMETER_ORDER = ("gnss_source", "gnss_file", "crs", "fraction", "seed", "holdout", "reference", "ref_thresholds",
                   "gcps", "robust_drop_fraction", "model_frame", "checkpoint_accuracy", "gnss_accuracy_m",
                   "inlier_threshold_m", "reference_surface", "surface_crs", "surface_radius_m", "depth_factors",
                   "depth_epsilon", "depth_profile", "orientation_threshold_deg")


@dataclass(frozen=True)
class AlignParameters:
    """Every choice that determines an alignment: the shared reference options, the split, ``--reference``."""

    options: ReferenceOptions = ReferenceOptions()
    fraction: float = DEFAULT_FRACTION
    seed: int = DEFAULT_SEED
    holdout: tuple[str, ...] = ()
    reference: Path | None = None
    ref_thresholds: tuple[float, ...] = ()
    robust_drop_fraction: float = ROBUST_DROP_FRACTION

    def depth_request(self) -> DepthRequest:
        """The depth profile's factors, epsilon, on/off and seed."""
        o = self.options
        return DepthRequest(o.depth_factors, o.depth_epsilon, o.depth_profile, self.seed)

    def consensus_options(self) -> ConsensusOptions:
        """sigma, T and the RANSAC seed of the consensus fit."""
        return ConsensusOptions(self.options.gnss_accuracy_m, self.options.inlier_threshold_m, self.seed)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for the JSON ``parameters`` block (the keys flat, in their stable order)."""
        data = {"fraction": self.fraction, "seed": self.seed, "holdout": list(self.holdout),
                "reference": str(self.reference) if self.reference is not None else None,
                "ref_thresholds": list(self.ref_thresholds), "robust_drop_fraction": self.robust_drop_fraction,
                **self.options.to_dict()}
        return ordered(data, PARAMETER_ORDER)


@dataclass
class GnssAlignment:
    """The camera fit into metres, the split fit, and their statistics; the images with GNSS, their centres and
    positions. ``similarity`` is the fit over the consensus inliers (over every image without a consensus), named
    by ``summary["camera_fit"]``."""

    frame: LocalFrame
    similarity: Similarity
    summary: dict[str, Any]
    rows: dict[str, dict[str, Any]]
    notes: list[str]
    names: list[str]
    centres: np.ndarray
    enu: np.ndarray
    times: CaptureTimes = field(default_factory=CaptureTimes.none)


def fix_row(fix: GnssFix, enu: np.ndarray) -> dict[str, Any]:
    """Where an image's position came from, and the position."""
    return {"source": fix.source, "rtk_flag": fix.rtk_flag, "rtk_fixed": fix.rtk_fixed,
            "gnss_std_m": list(fix.std_m) if fix.std_m is not None else None, "position_detail": fix.detail,
            "lat": fix.lat, "lon": fix.lon, "h": fix.h, "enu_m": enu.tolist()}


def camera_survey(vectors: np.ndarray | None, inliers: np.ndarray, what: str) -> dict[str, Any] | None:
    """Survey statistics of the inliers' residual vectors; None without a fit or without inliers."""
    if vectors is None or not inliers.any():
        return None
    return survey_statistics(vectors[inliers], what=what).to_dict()


def consensus_and_cv(centres: np.ndarray, enu: np.ndarray, names: Sequence[str], fixes: Sequence[GnssFix],
                     options: ConsensusOptions, times: CaptureTimes | None = None,
                     ) -> tuple[dict[str, Any], list[dict[str, Any]], list[str], Similarity | None]:
    """The consensus fit, its K-fold CV, their survey statistics and the residual shapes.

    Summary fields, per-image rows, notes, and the consensus similarity (None without a consensus).
    """
    sigma = choose_sigma(fixes, options)
    consensus = consensus_fit(centres, enu, sigma.threshold_m, options.seed)
    cv = cross_validate(centres, enu, names, sigma.threshold_m, options.seed)
    summary = {**consensus_summary(consensus, names, sigma), **cv_summary(cv, consensus.inliers)}
    summary["survey_consensus"] = camera_survey(consensus.vectors, consensus.inliers,
                                                "cameras, consensus inliers (in-sample)")
    summary["survey_cv"] = camera_survey(cv.vectors, consensus.inliers,
                                         "cameras, CV residuals of the inliers (out-of-sample)")
    summary["shapes"], shape_rows = consensus_shapes(consensus, names, enu, times or CaptureTimes.none())
    rows = [{**c, **v, **r} for c, v, r in zip(consensus_rows(consensus), cv_rows(cv), shape_rows, strict=True)]
    notes = [note for note in (outlier_note(summary),) if note]
    if consensus.reason:
        notes.append(f"no consensus fit: {consensus.reason}; there is no consensus or CV figure (never a pass)")
    elif not consensus.stable:
        notes.append("the consensus inlier set had not settled after the last refit round")
    if cv.reason and not consensus.reason:
        notes.append(f"no cross-validation figure: {cv.reason}")
    return summary, rows, notes, consensus.similarity


def align_gnss(reconstruction: pycolmap.Reconstruction, names: Sequence[str], held_out: Sequence[str],
               collection: GnssCollection, drop_fraction: float = ROBUST_DROP_FRACTION,
               consensus: ConsensusOptions | None = None, times: CaptureTimes | None = None) -> GnssAlignment:
    """In-sample fit on every image with a position, split fit on the retained ones."""
    fixes = collection.fixes
    common = [name for name in names if name in fixes]
    if len(common) < MIN_POINTS:
        tried = ", ".join(collection.tried) or "no source"
        raise BadInputError(f"only {len(common)} of {len(names)} registered images have a GNSS position "
                            f"(tried: {tried}); a similarity needs at least {MIN_POINTS} (images without GPS?)")
    lat = np.array([fixes[n].lat for n in common])
    lon = np.array([fixes[n].lon for n in common])
    h = np.array([fixes[n].h for n in common])
    frame = LocalFrame.around(lat, lon, h)
    enu = frame.enu(lat, lon, h)
    centres = PosedImages.of(reconstruction, common).centres
    full = fit_similarity(centres, enu, "GNSS similarity")
    full_vectors = residual_vectors(full, centres, enu)
    stats = ResidualStats.of(full_vectors)
    robust = robust_refit(centres, enu, full, drop_fraction)
    extent = bounding_box_diagonal(enu)
    camera_summary, camera_rows, camera_notes, consensus_similarity = consensus_and_cv(
        centres, enu, common, [fixes[n] for n in common], consensus or ConsensusOptions(), times)
    # What takes the model into metres for the GCPs, the 3D points and the survey data: the fit over
    # the consensus inliers, so that one misplaced camera does not bend it; every image without one.
    camera_fit, camera_fit_label = ((consensus_similarity, f"camera similarity (GNSS fit over the "
                                     f"{camera_summary['n_inliers']} consensus inliers)")
                                    if consensus_similarity is not None else
                                    (full, "camera similarity (GNSS fit over every image: no consensus)"))

    held = set(held_out)
    test = np.array([name in held for name in common])
    train = ~test
    notes: list[str] = []
    spread = np.linalg.svd(centres - centres.mean(axis=0), compute_uv=False)
    if spread[1] < COLLINEAR_RATIO * spread[0]:
        notes.append("the camera centres are nearly collinear (one flight line): the rotation about that line "
                     "is weakly determined; camera residuals are still valid, GCP errors may not be")
    split_vectors: np.ndarray | None = None
    split_summary: dict[str, Any] = {"n_oos": int(test.sum()), **stats_fields(ResidualStats.of(np.empty((0, 3))),
                                                                               "oos_"), "split_train_rmse_m": None}
    if not test.any():
        notes.append("no held-out image has a GNSS position: there is no out-of-sample residual")
    elif train.sum() < MIN_POINTS:
        notes.append(f"fewer than {MIN_POINTS} retained images have GNSS: no out-of-sample fit")
    else:
        split = fit_similarity(centres[train], enu[train], "out-of-sample GNSS similarity")
        split_vectors = residual_vectors(split, centres, enu)
        split_summary.update(stats_fields(ResidualStats.of(split_vectors[test]), "oos_"))
        split_summary["split_train_rmse_m"] = ResidualStats.of(split_vectors[train]).rmse

    rows: dict[str, dict[str, Any]] = {}
    for index, name in enumerate(common):
        row = fix_row(fixes[name], enu[index])
        vector = split_vectors[index] if split_vectors is not None else full_vectors[index]
        row.update(residual_fields(vector))
        row["residual_enu_m"] = vector.tolist()
        row["in_sample"] = bool(split_vectors is None or train[index])
        row["residual_full_fit_m"] = float(np.linalg.norm(full_vectors[index]))
        row["robust_kept"] = bool(robust.kept[index])
        row.update(camera_rows[index])
        rows[name] = row

    missing = [name for name in names if name not in fixes]
    rtk_known = [fixes[n] for n in common if fixes[n].rtk_flag is not None]
    summary: dict[str, Any] = {
        "source": collection.source_label(),
        "sources": collection.source_counts(),
        "sources_tried": collection.tried,
        "n_common": len(common),
        "n_without_gnss": len(missing),
        "without_gnss": missing,
        "gnss_coverage": len(common) / len(names),
        **stats_fields(stats),
        "robust_rmse_m": robust.stats.rmse,
        "robust_n_kept": int(robust.kept.sum()),
        "robust_scale": robust.similarity.scale,
        "rmse_rel_extent": stats.rmse / extent if stats.rmse is not None and extent > 0 else None,
        "gnss_extent_m": extent,
        "scale": full.scale,
        "similarity": full.to_dict(),
        "n_rtk_known": len(rtk_known),
        "n_rtk_fixed": sum(bool(f.rtk_fixed) for f in rtk_known),
        "enu_origin": {"lat": frame.lat0, "lon": frame.lon0, "h": frame.h0},
        **split_summary,
        **camera_summary,
    }
    if missing:
        shown = ", ".join(missing[:5]) + (", ..." if len(missing) > 5 else "")
        notes.insert(0, f"partial GNSS coverage: {len(missing)} of {len(names)} registered images have no "
                        f"position and are not in the fit ({shown})")
    summary["camera_fit"] = camera_fit_label
    return GnssAlignment(frame, camera_fit, summary, rows, camera_notes + notes, common, centres, enu,
                         times or CaptureTimes.none())


def empty_gnss_summary() -> dict[str, Any]:
    """The GNSS fields when no source exists (``--reference`` alone)."""
    keys = ("source", "rmse_m", "median_m", "p90_m", "max_m", "rmse_h_m", "rmse_v_m", "robust_rmse_m",
            "rmse_rel_extent", "oos_rmse_m", "oos_median_m", "scale")
    return {**dict.fromkeys(keys), "n_common": 0, "n_oos": 0, "sources": {}, "sources_tried": []}


Metric = tuple[Similarity, LocalFrame, str]


def metric_frame(alignment: GnssAlignment | None, gcps: GcpOutcome | None) -> str | None:
    """Which reference puts the model in metres (``summary.metric_frame``, the frame of the survey data and the
    surface): ``control`` where the control similarity fixed the frame, else ``camera_gnss``, else ``model_frame``
    (--model-frame with GCPs and no camera GNSS), else None."""
    if gcps is not None and gcps.reference == CONTROL_REFERENCE and gcps.similarity is not None:
        return CONTROL_REFERENCE
    if alignment is not None:
        return CAMERA_GNSS
    if gcps is not None and gcps.similarity is not None and gcps.frame is not None:
        return MODEL_FRAME
    return None


def metric_reference(alignment: GnssAlignment | None, gcps: GcpOutcome | None) -> Metric | None:
    """The similarity to ENU metres, its frame and its label: the control similarity where it fixed the frame."""
    which = metric_frame(alignment, gcps)
    if which == CAMERA_GNSS and alignment is not None:
        return alignment.similarity, alignment.frame, alignment.summary["camera_fit"]
    if which is None or gcps is None or gcps.similarity is None or gcps.frame is None:
        return None
    label = ("control similarity (in-sample control fit)" if which == CONTROL_REFERENCE
             else "the declared frame (--model-frame, no fit to any reference)")
    return gcps.similarity, gcps.frame, label


def surface_fields(reconstruction: pycolmap.Reconstruction, metric: Metric | None,
                   params: AlignParameters) -> tuple[dict[str, Any], list[str]]:
    """``--reference-surface``: the 3D points after the similarity, or as delivered with ``--model-frame``."""
    if metric is None:
        raise BadInputError("--reference-surface needs GNSS positions of the cameras or control GCPs (a similarity "
                            "to metres)")
    similarity, frame, label = metric
    options = params.options
    assert options.reference_surface is not None
    points = np.array([point.xyz for point in reconstruction.points3D.values()], dtype=np.float64).reshape(-1, 3)
    if options.model_frame is not None:
        enu = model_to_local(parse_model_frame(options.model_frame), points, frame)
        compared_as = f"as delivered ({options.model_frame}, no fit)"
    else:
        enu = similarity.apply(points)
        compared_as = f"after the {label}"
    return evaluate_surface(options.reference_surface, options.surface_crs, options.surface_radius_m, enu,
                            frame, compared_as)


def vertical_tolerance(options: ElevationOptions, gsd_m: float | None) -> float:
    """``--vertical-tolerance`` in metres: given, or N x the median GSD, else the default tolerance."""
    if options.vertical_tolerance_gsd is not None:
        if gsd_m is None:
            raise BadInputError(f"--vertical-tolerance {options.vertical_tolerance_gsd:g}gsd needs the GSD in metres "
                                "(a reference frame: camera GNSS or GCPs)")
        return options.vertical_tolerance_gsd * gsd_m
    return options.vertical_tolerance_m if options.vertical_tolerance_m is not None else DEFAULT_VERTICAL_TOLERANCE_M


def align_workspace(workspace: Workspace, params: AlignParameters) -> Result:
    """The ``align`` command's computation on a loaded workspace."""
    reconstruction = workspace.reconstruction
    names = workspace.registered_names
    held_out = choose_holdout(names, params.fraction, params.seed, params.holdout)
    request = workspace_request(workspace, params.options.gnss_source, params.options.gnss_file, params.options.crs)
    known = set(names) | set(workspace.database_images or [])
    notes: list[str] = list(workspace.delivery.notes) if workspace.delivery else []
    alignment: GnssAlignment | None = None
    collection = collect_gnss(request, names, known)
    has_gcps = params.options.gcps is not None or bool(workspace.delivery and workspace.delivery.gcps)
    enough = sum(name in collection.fixes for name in names) >= MIN_POINTS
    if enough or (params.reference is None and not has_gcps) or params.options.gnss_source is not None:
        if not available_sources(request):
            raise BadInputError("no GNSS source: no database, no images folder and no --gnss FILE")
        alignment = align_gnss(reconstruction, names, held_out, collection, params.robust_drop_fraction,
                               params.consensus_options(), capture_times(collection, request.image_path))
        summary = alignment.summary
        notes += collection.notes + alignment.notes + [HEIGHT_NOTE]
    else:
        summary = empty_gnss_summary()
        notes.append(f"no GNSS position for {'enough' if collection.fixes else 'any'} registered images (tried: "
                     f"{', '.join(collection.tried) or 'none'}): " + (
                         "the GCPs fix the frame" if has_gcps else "only the --reference comparison is reported"))
    summary.update({"n_registered": len(names), "n_held_out": len(held_out), "held_out": held_out,
                    "n_models": len(workspace.models), "scored_model": workspace.scored.index})
    rows = {name: {"name": name, "residual_m": None, "in_sample": name not in held_out, "source": None,
                   "rtk_flag": None} for name in names}
    for name, row in (alignment.rows.items() if alignment else []):
        rows[name].update(row)
    for name in held_out:
        rows[name]["held_out"] = True

    if params.reference is not None:
        ref_summary, ref_rows = compare_to_reference(reconstruction, read_model(params.reference), held_out,
                                                     params.ref_thresholds)
        summary.update(ref_summary)
        for name, row in ref_rows.items():
            rows[name].update(row)
    model_frame = params.options.model_frame or (workspace.delivery.model_frame if workspace.delivery else None)
    camera = CameraReference(alignment.similarity, alignment.frame, alignment.enu,
                             alignment.summary.get("gnss_sigma_m")) if alignment else None
    elevation = params.options.elevation
    checkpoints = checkpoint_inputs(params.options.checkpoints, elevation.checkpoint_crs, elevation.point_order)
    gcps = gcp_step(reconstruction, params.options, workspace.delivery, camera, model_frame, params.seed, checkpoints,
                    known)
    if gcps is not None:
        summary.update(gcps.summary)
        summary["gcp_points"] = gcps.rows
        notes += ([GCP_NOTE] if gcps.reference == CAMERA_GNSS else []) + gcps.notes
    if model_frame is not None and alignment is None and gcps is None and params.options.model_frame is not None:
        raise BadInputError("--model-frame needs GNSS positions of the cameras (or --gcps) to compare the delivery "
                            "with")
    if model_frame is not None and alignment is not None:
        delivered = deliver(model_frame, alignment.names, alignment.centres, alignment.enu, alignment.frame,
                            None, params.options.checkpoint_accuracy, params.options.model_frame is not None)
        summary.update(delivered.summary)
        for name, row in delivered.rows.items():
            rows[name].update(row)
        notes.append(DELIVERED_NOTE)
    metric = metric_reference(alignment, gcps)
    if params.options.reference_surface is not None:
        fields, surface_notes = surface_fields(reconstruction, metric, params)
        summary.update(fields)
        notes += surface_notes
    anchor = GnssAnchor.of(reconstruction, alignment.names, alignment.enu,
                           [alignment.rows[name]["outlier"] is False for name in alignment.names],
                           alignment.summary.get("gnss_sigma_m")) if alignment else None
    depth, depth_notes = depth_fields(workspace, metric[0] if metric else None,
                                      params.depth_request(), alignment.names if alignment else (), anchor,
                                      str(summary.get("gnss_sigma_from") or ""))
    summary.update(depth)
    notes += depth_notes
    survey, survey_rows = survey_data_fields(
        reconstruction, workspace.scored.path, metric[0] if metric else None,
        SurveyDataRequest(workspace.image_path, params.options.orientation_threshold_deg,
                          alignment.times if alignment else CaptureTimes.none()), summary.get("gcp_points"),
        workspace.delivery.tables if workspace.delivery is not None else None)
    summary.update(survey)
    summary["metric_frame"] = metric_frame(alignment, gcps)
    for name, row in survey_rows.items():
        rows[name].update(row)
    cameras_enu = alignment.enu if alignment is not None else np.empty((0, 3))
    tested = elevation_step(workspace, params.options, checkpoints, gcps, metric, cameras_enu,
                            vertical_tolerance(elevation, summary.get("gsd_median_m")))
    if checkpoints.gcp_lists or checkpoints.survey_files:
        summary["checkpoint_files"] = checkpoint_files(checkpoints)
    if tested is not None:
        summary.update(tested.summary())
    summary["sample_of"] = {key: label for key, label in SAMPLE_OF.items() if key in summary}
    if gcps is not None:
        summary["sample_of"].update({key: label for key, label in gcps.sample_of.items() if key in summary})
    if params.options.reference_surface is not None:
        summary["sample_of"].update(dict.fromkeys(SURFACE_FIGURES,
                                                  DELIVERED if params.options.model_frame else IN_SAMPLE))
    inputs = {
        "workspace": str(workspace.root),
        "model": str(workspace.scored.path),
        **workspace.source_inputs(),
        "database": str(workspace.database_path) if workspace.database_path else None,
        "image_path": str(workspace.image_path) if workspace.image_path else None,
        "gnss_file": str(params.options.gnss_file) if params.options.gnss_file else None,
        "reference": str(params.reference) if params.reference else None,
        "gcps": str(params.options.gcps) if params.options.gcps else None,
        "reference_surface": str(params.options.reference_surface) if params.options.reference_surface else None,
        **({"checkpoints": files} if (files := checkpoint_paths(params.options.checkpoints)) else {}),
        **({"products": [str(p) for p in products]} if (products := params.options.elevation.products) else {}),
    }
    for row in rows.values():
        row.setdefault("held_out", False)
    return Result("align", inputs, params.to_dict(), STATUS_OK, summary, "images", list(rows.values()), notes)
