"""``colmap-holdout align``: absolute accuracy against GNSS, a ground-truth model and GCPs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.markup import escape

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.cameras.consensus import OUTLIER_MEANING
from colmap_holdout.accuracy.cameras.shapes import shape_lines, shape_warnings, smooth_run_parts
from colmap_holdout.accuracy.control.frame import outlier_line
from colmap_holdout.accuracy.gnss import SOURCES
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.survey_data.lines import coverage_warnings, orientation_warnings, survey_lines
from colmap_holdout.accuracy.survey_data.orientation import DEFAULT_THRESHOLD_DEG
from colmap_holdout.commands import common
from colmap_holdout.commands.elevation_tables import print_elevation_tables
from colmap_holdout.commands.options import (
    PathType,
    consensus_options,
    depth_options,
    elevation_options,
    elevation_values,
    gcp_options,
    output_options,
    parse_thresholds,
    split_options,
    surface_options,
    survey_options,
    workspace_options,
)
from colmap_holdout.commands.render import (
    fmt,
    key_value_table,
    print_inputs,
    print_survey_tables,
    rows_table,
    verdict_panel,
)
from colmap_holdout.commands.tolerance import Tolerance
from colmap_holdout.io.result import Result

OUTPUT_NAME = "holdout_align.json"
IMAGE_COLUMNS = (
    ("name", "image"), ("in_sample", "in-sample"), ("residual_m", "resid m"), ("consensus_residual_m", "cons. m"),
    ("outlier", "outlier"), ("cv_residual_m", "CV m"), ("source", "source"), ("rtk_flag", "RTK"),
)
REFERENCE_COLUMNS = (("ref_centre_err", "ref centre err"), ("ref_rot_err_deg", "ref rot°"),
                     ("ref_oos_centre_err", "ref OOS centre err"))
GCP_COLUMNS = (("gcp", "GCP"), ("role", "role"), ("n_usable", "views"), ("n_inliers", "inliers"),
               ("error_m", "error m"), ("error_h_m", "horiz. m"), ("error_v_m", "vert. m"), ("cv_error_m", "CV m"),
               ("outlier", "outlier"))
DELIVERED_COLUMNS = (("delivered_residual_m", "as delivered m"), ("delivered_residual_h_m", "deliv. horiz. m"),
                     ("delivered_residual_v_m", "deliv. vert. m"))
GCP_DELIVERED_COLUMNS = (("delivered_error_m", "as delivered m"), ("delivered_error_h_m", "deliv. horiz. m"),
                         ("delivered_error_v_m", "deliv. vert. m"))
#: Out-of-sample RMSE above this multiple of the in-sample RMSE is flagged.
OOS_WARNING_RATIO = 2.0


def outlier_lines(summary: dict[str, Any]) -> list[str]:
    """The outliers by name with their residuals, worst first, and what an outlier means (rich markup)."""
    if not summary.get("outliers"):
        return []
    runs, alone = smooth_run_parts(summary)
    named = "; ".join([*runs, ", ".join(f"{name} ({value:.2f} m)" for name, value in alone)] if alone else runs)
    return [f"[bold red]{summary['n_outliers']} outlier(s)[/bold red] beyond {fmt(summary['inlier_threshold_m'])} m "
            f"under the consensus fit: {escape(named)}",
            *([f"for each {'other ' if runs else ''}outlier, {OUTLIER_MEANING}"] if alone else [])]


def consensus_lines(summary: dict[str, Any]) -> list[str]:
    """The consensus fit and the cross-validation, each labelled in-sample or out-of-sample."""
    if summary.get("consensus_reason"):
        return [f"consensus fit: none ({escape(summary['consensus_reason'])}); no consensus or CV figure"]
    lines = [f"consensus fit (LO-RANSAC, T = {fmt(summary['inlier_threshold_m'])} m, sigma "
             f"{fmt(summary['gnss_sigma_m'])} m): in-sample RMSE {fmt(summary['consensus_rmse_m'])} m over "
             f"{summary['n_inliers']} inliers (horizontal {fmt(summary['consensus_rmse_h_m'])} m, vertical "
             f"{fmt(summary['consensus_rmse_v_m'])} m), {summary['n_outliers']} outlier(s)"]
    if summary.get("cv_rmse_m") is not None:
        lines.append(f"cross-validation ({summary['cv_folds']} folds): out-of-sample RMSE "
                     f"{fmt(summary['cv_rmse_m'])} m over {summary['n_cv']} images (every image out of sample "
                     f"once; outliers excluded; all {summary['n_cv_all']}: {fmt(summary['cv_rmse_all_m'])} m)")
    else:
        lines.append(f"no cross-validation figure ({escape(str(summary.get('cv_reason')))})")
    return lines


def reading(summary: dict[str, Any]) -> tuple[str, str, list[str]]:
    """The headline: measured numbers, labelled in-sample or out-of-sample, never a certificate."""
    lines: list[str] = []
    style = "blue"
    headline = "EXTERNAL CHECK"
    lines += outlier_lines(summary)
    if summary.get("delivered_rmse_m") is not None:
        lines += delivered_reading(summary)
    if "consensus_rmse_m" in summary:
        lines += consensus_lines(summary)
    lines += [escape(line) for line in shape_lines(summary.get("shapes"))]
    if shape_warnings(summary.get("shapes")):
        style, headline = "yellow", "EXTERNAL CHECK: the camera residuals have a shape"
    if summary.get("rmse_m") is not None:
        if "consensus_rmse_m" in summary:
            lines.append("the paper's least-squares figures (they bend toward a far-off camera):")
        lines.append(f"GNSS ({summary['source']}): in-sample RMSE {fmt(summary['rmse_m'])} m over "
                     f"{summary['n_common']} images (horizontal {fmt(summary['rmse_h_m'])} m, vertical "
                     f"{fmt(summary['rmse_v_m'])} m; robust {fmt(summary['robust_rmse_m'])} m)")
        if summary["oos_rmse_m"] is not None:
            lines.append(f"out-of-sample RMSE {fmt(summary['oos_rmse_m'])} m over {summary['n_oos']} held-out images")
            if summary["oos_rmse_m"] > OOS_WARNING_RATIO * summary["rmse_m"]:
                style, headline = "yellow", "EXTERNAL CHECK: held-out residuals exceed the fit"
                lines.append("held-out images fit much worse than the fitted ones: the fit is absorbing error")
        else:
            lines.append("no out-of-sample residual (no held-out image has GNSS)")
        if summary["n_without_gnss"]:
            style = "yellow"
            lines.append(f"partial coverage: {summary['n_without_gnss']} of {summary['n_registered']} "
                         "registered images have no GNSS position")
        lines.append("the RMSE includes the GNSS error itself: consumer GPS is good to metres, RTK to centimetres")
    if summary.get("median_centre_err") is not None:
        lines.append(f"reference: median centre error {fmt(summary['median_centre_err'])} (reference units), "
                     f"median rotation error {fmt(summary['median_rot_err_deg'])} deg, "
                     f"centre mAA {fmt(summary['centre_mAA'])} (in-sample)")
    lines += [escape(line) for line in control_lines(summary)]
    if summary.get("gcp_rmse_m") is not None and summary.get("gcp_reference") in (None, "camera_gnss"):
        lines.append(f"GCPs: RMSE {fmt(summary['gcp_rmse_m'])} m (horizontal {fmt(summary['gcp_rmse_h_m'])} m, "
                     f"vertical {fmt(summary['gcp_rmse_v_m'])} m) over {summary['n_gcps_triangulated']} points")
    if "surface_n" in summary:
        lines.append(surface_line(summary))
    lines += [escape(line) for line in survey_lines(summary) + coverage_warnings(summary)
              + orientation_warnings(summary)]
    if summary.get("outliers"):
        style, headline = "red", f"EXTERNAL CHECK: {summary['n_outliers']} image(s) disagree with their GNSS"
    elif summary.get("consensus_reason"):
        style, headline = "red", "EXTERNAL CHECK: no consensus between the cameras and GNSS"
    return headline, style, lines


def gcp_title(s: dict[str, Any]) -> str:
    """The GCP table's title: which reference fixed the frame, and what the errors are."""
    reference = s.get("gcp_reference")
    if reference == "control":
        return ("ground-control points under the control similarity (control points in-sample, checkpoints out of "
                "sample; CV = each GCP under the fit on the others)")
    if reference == "model_frame":
        return "ground-control points as delivered (no fit)"
    return "ground-control points (never in the fit)"


def control_lines(s: dict[str, Any]) -> list[str]:
    """The survey-control lines of the reading: the reference, control RMSE, checkpoints or the CV, outliers."""
    reference = s.get("gcp_reference")
    if reference is None:
        return []
    lines = [f"GCP reference: {reference} ({s.get('n_control')} control points, {s.get('n_checkpoints')} "
             f"checkpoints triangulated; heights in {s.get('gcp_height_unit')})"]
    if s.get("control_rmse_m") is not None:
        lines.append(f"control RMSE {fmt(s['control_rmse_m'])} m (in-sample: the fit saw these points)")
    if s.get("control_reason"):
        lines.append(f"no control similarity: {s['control_reason']}")
    if s.get("checkpoint_rmse_m") is not None:
        lines.append(f"checkpoint RMSE {fmt(s['checkpoint_rmse_m'])} m (horizontal {fmt(s['checkpoint_rmse_h_m'])} m, "
                     f"vertical {fmt(s['checkpoint_rmse_v_m'])} m)")
    if s.get("gcp_cv_rmse_m") is not None:
        every = (f"; control outliers left out of every fit; all {s['n_gcp_cv_all']}: {fmt(s['gcp_cv_rmse_all_m'])} m"
                 if (s.get("n_gcp_cv_all") or 0) > s["n_gcp_cv"] else "")
        lines.append(f"GCP cross-validation RMSE {fmt(s['gcp_cv_rmse_m'])} m over {s['n_gcp_cv']} GCPs (horizontal "
                     f"{fmt(s['gcp_cv_rmse_h_m'])} m, vertical {fmt(s['gcp_cv_rmse_v_m'])} m; each out of sample"
                     f"{every})")
    return lines + [outlier_line(name, error) for name, error in
                    zip(s.get("control_outliers") or [], s.get("control_outlier_errors_m") or [], strict=False)]


def delivered_reading(s: dict[str, Any]) -> list[str]:
    """The as-delivered lines of the reading (``--model-frame``): no fit, so a georeferencing error shows."""
    bias = ", ".join(f"{axis} {round(value, 3) + 0.0:+.3f}"
                     for axis, value in zip("ENU", s["delivered_bias_enu_m"], strict=True))
    lines = [f"as delivered ({s['delivered_frame']}, no fit): RMSE {fmt(s['delivered_rmse_m'])} m over "
             f"{s['n_delivered']} images (horizontal {fmt(s['delivered_rmse_h_m'])} m, vertical "
             f"{fmt(s['delivered_rmse_v_m'])} m), bias {bias} m, max {fmt(s['delivered_max_m'])} m"]
    if s.get("gcp_delivered_rmse_m") is not None:
        lines.append(f"GCPs as delivered: RMSE {fmt(s['gcp_delivered_rmse_m'])} m (horizontal "
                     f"{fmt(s['gcp_delivered_rmse_h_m'])} m, vertical {fmt(s['gcp_delivered_rmse_v_m'])} m)")
    lines.append("the figures below are the shape after a fitted similarity: the fit absorbs any shift, rotation "
                 "or scale of the georeferencing")
    return lines


def surface_line(s: dict[str, Any]) -> str:
    """The reference-surface line of the reading: dz median and spread, and how the points were placed."""
    return (f"reference surface ({s['surface_kind']}, {escape(s['surface_crs'])}): 3D points minus surface, median "
            f"{s['surface_dz_median_m']:+.3f} m, NMAD {fmt(s['surface_dz_nmad_m'])} m, RMSE "
            f"{fmt(s['surface_dz_rmse_m'])} m over {s['surface_n']} points ({s['surface_n_uncovered']} not covered; "
            f"{s['surface_compared_as']}); a vertical datum mismatch is a constant dz, not removed")


def surface_rows(s: dict[str, Any]) -> list[tuple[str, Any]]:
    """The reference-surface rows of the summary table."""
    return [
        ("reference surface", f"{s['surface_file']} ({s['surface_description']})"),
        ("surface CRS", f"{s['surface_crs']} (from {s['surface_crs_from']})"),
        ("3D points compared", s["surface_compared_as"]),
        ("points covered / not covered", f"{s['surface_n']} / {s['surface_n_uncovered']}"),
        ("dz median / NMAD / RMSE (m)",
         " / ".join(fmt(s[k]) for k in ("surface_dz_median_m", "surface_dz_nmad_m", "surface_dz_rmse_m"))),
        ("dz p5 / p95 (m)", f"{fmt(s['surface_dz_p5_m'])} / {fmt(s['surface_dz_p95_m'])}"),
    ]


def unbounded(s: dict[str, Any], key: str) -> Any:
    """A part of the focal tolerance, or "no constraint" where it is null after a profile that ran."""
    return s.get(key) if s.get(key) is not None or s.get("depth_profile_status") != "ok" else "no constraint"


def depth_rows(s: dict[str, Any]) -> list[tuple[str, Any]]:
    """The depth profile, the focal drift and the barometric evidence, as key-value rows."""
    units = s.get("depth_units", "m")
    rows: list[tuple[str, Any]] = [("depth profile", s.get("depth_profile_status"))]
    if s.get("depth_profile_status") != "skipped":
        runs = [(f"k {fmt(run['factor'], 4)}", run) for run in s.get("depth_runs", [])]
        if "depth_refit_run" in s:
            runs.insert(0, ("k 1 (refit)", s["depth_refit_run"]))
        if "depth_prior_run" in s:
            runs.append((f"at the prior, k {fmt(s['depth_prior_run']['factor'], 4)}", s["depth_prior_run"]))
        rows += [(f"{label}: RMS px / rise / depth ({units}) / GNSS RMSE (m)",
                  f"{fmt(run['reproj_rms_px'])} / {fmt(run['rms_rise'])} / {fmt(run['depth_m'])} / "
                  f"{fmt(run.get('gnss_rmse_m'))}")
                 for label, run in runs]
        rows += [("reprojection RMS (px), delivered", s.get("reproj_rms_px")),
                 ("depth_stiffness (mean RMS rise)", s.get("depth_stiffness")),
                 ("depth_per_focal (slope through k = 1)", s.get("depth_per_focal")),
                 (f"focal_tolerance_images (epsilon {fmt(s.get('depth_epsilon'))}, candidate)",
                  unbounded(s, "focal_tolerance_images")),
                 (f"focal_tolerance_gnss (sigma {fmt(s.get('depth_gnss_sigma_m'))} m, {s.get('depth_gnss_n', 0)} "
                  "cameras)", unbounded(s, "focal_tolerance_gnss")),
                 ("camera GNSS optimum k / depth offset (m)",
                  f"{fmt(s.get('focal_gnss_optimum'))}"
                  f"{' (extrapolated)' if s.get('focal_gnss_optimum_extrapolated') else ''}"
                  f" / {fmt(s.get('depth_offset_gnss_m'))}"),
                 ("focal_tolerance (combined, capped at 0.2)", s.get("focal_tolerance")),
                 (f"depth_m (median camera-to-point, {units})", s.get("depth_m")),
                 (f"depth_uncertainty ({units})", s.get("depth_uncertainty_m")),
                 (f"depth at the focal prior ({units}) / RMS rise",
                  f"{fmt(s.get('depth_at_prior_m'))} / {fmt(s.get('rms_rise_at_prior'))}")]
    rows.append(("focal / prior (px), drift, band",
                 f"{fmt(s.get('focal_px'))} / {fmt(s.get('focal_prior_px'))}, {fmt(s.get('focal_drift'))}, "
                 f"{s.get('focal_drift_band')}" if s.get("focal_drift") is not None else s.get("focal_prior_reason")))
    if s.get("focal_prior_source"):
        rows.append(("focal prior source", s["focal_prior_source"]))
    rows.append(("barometric / model camera height (m), ratio",
                 f"{fmt(s['baro_height_m'])} / {fmt(s['model_height_m'])}, {fmt(s['baro_ratio'])} "
                 f"({s['baro_n']} images)" if s.get("baro_ratio") is not None else s.get("baro_reason")))
    return rows


def render(console: Console, result: Result) -> None:
    """Summary, per-image table, GCP table, notes, and the reading with the caveat."""
    s = result.summary
    fields: list[tuple[str, Any]] = [
        ("source", s["source"]), ("images with GNSS / registered", f"{s['n_common']} / {s['n_registered']}"),
    ]
    if s.get("rmse_m") is not None:
        fields += [
            ("in-sample RMSE / median / p90 / max (m)",
             " / ".join(fmt(s[k]) for k in ("rmse_m", "median_m", "p90_m", "max_m"))),
            ("in-sample RMSE horizontal / vertical (m)", f"{fmt(s['rmse_h_m'])} / {fmt(s['rmse_v_m'])}"),
            (f"in-sample robust RMSE (worst 20% dropped, {s['robust_n_kept']} kept) (m)", s["robust_rmse_m"]),
            ("in-sample RMSE / GNSS extent", s["rmse_rel_extent"]),
            ("GNSS extent (m)", s["gnss_extent_m"]), ("scale (m per model unit)", s["scale"]),
            (f"out-of-sample RMSE / median (m), {s['n_oos']} held-out",
             f"{fmt(s['oos_rmse_m'])} / {fmt(s['oos_median_m'])}"),
            ("RTK fixed / known", f"{s['n_rtk_fixed']} / {s['n_rtk_known']}"),
            ("GNSS sigma (m)", f"{fmt(s['gnss_sigma_m'])} ({s['gnss_sigma_from']})"),
            ("consensus inlier threshold T (m)", f"{fmt(s['inlier_threshold_m'])} ({s['inlier_threshold_from']})"),
            ("consensus inliers / outliers", f"{fmt(s['n_inliers'])} / {fmt(s['n_outliers'])}"),
            ("consensus in-sample RMSE / horizontal / vertical (m)",
             " / ".join(fmt(s[k]) for k in ("consensus_rmse_m", "consensus_rmse_h_m", "consensus_rmse_v_m"))),
            (f"CV out-of-sample RMSE / median / p90 / max (m), {s['n_cv']} inliers",
             " / ".join(fmt(s[k]) for k in ("cv_rmse_m", "cv_median_m", "cv_p90_m", "cv_max_m"))),
            ("CV out-of-sample RMSE horizontal / vertical (m)", f"{fmt(s['cv_rmse_h_m'])} / {fmt(s['cv_rmse_v_m'])}"),
            (f"CV out-of-sample RMSE over all {s['n_cv_all']} images (m)", s["cv_rmse_all_m"]),
        ]
    if s.get("delivered_rmse_m") is not None:
        fields += [
            ("as delivered: frame (no fit)", s["delivered_frame"]),
            ("as delivered: RMSE / median / p90 / max (m)",
             " / ".join(fmt(s[k]) for k in ("delivered_rmse_m", "delivered_median_m", "delivered_p90_m",
                                             "delivered_max_m"))),
            ("as delivered: RMSE horizontal / vertical (m)",
             f"{fmt(s['delivered_rmse_h_m'])} / {fmt(s['delivered_rmse_v_m'])}"),
            ("as delivered: bias E / N / U (m)",
             " / ".join(f"{round(v, 4) + 0.0:+.4f}" for v in s["delivered_bias_enu_m"])),
            ("as delivered: scale to GNSS", s["delivered_scale"]),
            ("every other figure", "shape after a fitted similarity (it absorbs georeferencing errors)"),
        ]
    if "median_centre_err" in s:
        fields += [
            ("reference: common images", s["n_ref_common"]),
            ("reference: median centre error (in-sample / out-of-sample)",
             f"{fmt(s['median_centre_err'])} / {fmt(s['ref_oos_median_centre_err'])}"),
            ("reference: median rotation error deg (in-sample / out-of-sample)",
             f"{fmt(s['median_rot_err_deg'])} / {fmt(s['ref_oos_median_rot_err_deg'])}"),
            ("reference: centre mAA", s["centre_mAA"]),
            ("reference: thresholds" + (" (from extent)" if s["ref_thresholds_derived"] else ""),
             ", ".join(fmt(t, 3) for t in s["ref_thresholds"])),
        ]
    if "surface_n" in s:
        fields += surface_rows(s)
    console.print(key_value_table("absolute accuracy (align)", fields))
    has_gnss = s.get("rmse_m") is not None
    image_columns = IMAGE_COLUMNS if len(s.get("sources") or {}) > 1 else tuple(
        column for column in IMAGE_COLUMNS if column[0] != "source")  # one source: it is in the summary
    columns = (image_columns if has_gnss else IMAGE_COLUMNS[:2]) + (
        REFERENCE_COLUMNS if "median_centre_err" in s else ())
    title = "images: in-sample = retained by the split, out-of-sample = held out"
    if has_gnss:
        title += ("; resid = residual of the fit on the retained images; cons. = consensus fit residual "
                  "(in-sample); CV = cross-validation residual (out-of-sample)")
    if "median_centre_err" in s:
        title += "; ref centre err / rot: fit on all common images (in-sample), ref OOS: fit without the held-out"
    console.print(rows_table(title, result.rows, columns))
    if "delivered_rmse_m" in s:
        console.print(rows_table(f"images as delivered ({s['delivered_frame']}, no fit): model position minus GNSS",
                                 [row for row in result.rows if "delivered_residual_m" in row],
                                 (("name", "image"), *DELIVERED_COLUMNS)))
    if "gcp_points" in s:
        gcp_columns = GCP_COLUMNS + (GCP_DELIVERED_COLUMNS if "gcp_delivered_rmse_m" in s else ())
        console.print(rows_table(gcp_title(s), s["gcp_points"], gcp_columns))
    print_survey_tables(console, s)
    console.print(key_value_table("3D points: the depth scale", depth_rows(s)))
    print_elevation_tables(console, s)
    for note in result.notes:
        console.print(f"[bold]note:[/bold] {note}")
    print_inputs(console, result.inputs, result.parameters, s)
    headline, style, lines = reading(s)
    verdict_panel(console, headline, style, lines)


@click.command()
@workspace_options
@click.option("--gnss-source", "gnss_source", type=click.Choice(SOURCES),
              help="Use only this source (default: pose_priors, then EXIF/XMP, then --gnss FILE, per image).")
@click.option("--gnss", "gnss_file", type=PathType,
              help="Text file of positions: 'name lat lon alt' (WGS84), or 'name x y z' with --crs.")
@click.option("--crs", help="CRS of the --gnss file's x y z, e.g. EPSG:32615 (default: WGS84 lat lon alt).")
@click.option("--reference", type=PathType, help="A ground-truth COLMAP model folder (matched by image name).")
@click.option("--ref-thresholds", "ref_thresholds",
              help="Centre-error thresholds for the reference mAA, e.g. 0.001,0.005,0.01 "
                   "(default: fractions of the reference extent).")
@click.option("--gcps", type=PathType, help="OpenDroneMap gcp_list.txt of surveyed points with pixel observations.")
@gcp_options
@elevation_options
@click.option("--vertical-tolerance", "vertical_tolerance", type=Tolerance(), metavar="METRES|Ngsd",
              help="The NVA limit of the elevation test at surveyed check heights [default: 1 m].")
@click.option("--orientation-threshold", "orientation_threshold", type=click.FloatRange(min=0, min_open=True),
              default=DEFAULT_THRESHOLD_DEG, show_default=True, metavar="DEG",
              help="An image farther than this from its DJI gimbal record after the robust bias is an orientation "
                   "outlier.")
@consensus_options
@survey_options
@surface_options
@depth_options
@split_options
@output_options
def align(workspace: Path | None, input_path: Path | None, database_path: Path | None, image_path: Path | None,
          sample: bool, gnss_source: str | None, gnss_file: Path | None, crs: str | None, reference: Path | None,
          ref_thresholds: str | None, gcps: Path | None, checkpoints: tuple[str, ...], gcp_height_unit: str | None,
          orientation_threshold: float, model_frame: str | None,
          checkpoint_accuracy: tuple[float, float] | None, gnss_accuracy: float | None,
          inlier_threshold: float | None, reference_surface: Path | None, surface_crs: str | None,
          surface_radius: float, depth_factors: tuple[float, ...], depth_epsilon: float,
          no_depth_profile: bool, fraction: float, seed: int, holdout: tuple[str, ...],
          holdout_list: Path | None, output: Path | None, json_target: str | None, force: bool,
          quiet: bool, **elevation: Any) -> None:
    """Measure absolute accuracy: camera centres against GNSS, a reference model, and GCPs.

    Fits a seven-parameter similarity (Umeyama, pycolmap.estimate_sim3d) from the camera
    centres to the GNSS positions in a local east-north-up frame (pyproj), and reports the
    residuals in metres. The same fit on the retained images of the hold-out split gives
    out-of-sample residuals for the held-out images.

    The consensus fit (LO-RANSAC, pycolmap.estimate_sim3d_robust, seeded) finds the
    cameras that disagree with their GNSS position by more than T = 5 x sigma: each such
    outlier means the camera or its GNSS tag is wrong. K-fold cross-validation of the
    consensus fit (K = min(10, n)) puts every image out of sample once. With
    --model-frame, a georeferenced model is also compared as delivered, with no fit (a fit
    absorbs a georeferencing shift). Cameras and GCPs get survey statistics (NSSDA, ASPRS,
    CE90/LE90). With --reference-surface (LAS/LAZ or GeoTIFF DEM), the 3D points are
    compared with the surface below them: dz = delivery minus reference height, after the
    camera similarity (as delivered with --model-frame).

    The depth profile fixes every focal length at each --depth-factors multiple, re-runs
    bundle adjustment (pycolmap, on copies) and reports how far the depth could move
    unseen (depth_uncertainty_m), beside the focal drift against the database's EXIF prior
    and the DJI barometric heights. Writes WORKSPACE/holdout_align.json.

    \b
    Examples:
      colmap-holdout align project/ --image_path project/images
      colmap-holdout align project/ --gnss-source exif --image_path photos/
      colmap-holdout align project/ --gnss-source file --gnss rtk.txt --crs EPSG:32615
      colmap-holdout align project/ --gcps gcp_list.txt
      colmap-holdout align project/ --gnss-accuracy 0.02 --inlier-threshold 0.15
      colmap-holdout align project/ --gcps gcp_list.txt --checkpoint-accuracy 0.02,0.03
      colmap-holdout align project/ --gcps gcp_list.txt --checkpoints gcp03,gcp07,gcp11
      colmap-holdout align project/ --gcps control.txt --checkpoints checkpoints.txt
      colmap-holdout align aligned/ --model-frame ecef
      colmap-holdout align aligned_enu/ --model-frame enu:46.8426,-91.9946,198.3
      colmap-holdout align temple/ --reference temple/ground_truth --ref-thresholds 0.001,0.005
      colmap-holdout align project/ --reference-surface lidar.laz --surface-radius 1.0
      colmap-holdout align project/ --reference-surface dem.tif --surface-crs EPSG:32615
      colmap-holdout align project/ --checkpoints rtk_shots.csv --vertical-tolerance 0.1

    Exit codes: 0 evaluated, 2 bad input. The GNSS residuals include the GNSS error itself.
    """
    params = AlignParameters(
        ReferenceOptions(gnss_source=gnss_source, gnss_file=gnss_file, crs=crs, gcps=gcps, checkpoints=checkpoints,
                         gcp_height_unit=gcp_height_unit, model_frame=model_frame,
                         checkpoint_accuracy=checkpoint_accuracy, gnss_accuracy_m=gnss_accuracy,
                         inlier_threshold_m=inlier_threshold, reference_surface=reference_surface,
                         surface_crs=surface_crs, surface_radius_m=surface_radius, depth_factors=depth_factors,
                         depth_epsilon=depth_epsilon, depth_profile=not no_depth_profile,
                         orientation_threshold_deg=orientation_threshold, elevation=elevation_values(elevation)),
        fraction=fraction, seed=seed, holdout=common.explicit_holdout(holdout, holdout_list), reference=reference,
        ref_thresholds=parse_thresholds(ref_thresholds) if ref_thresholds else (),
    )
    loaded = common.load_from_options(workspace, input_path, database_path, image_path, sample)
    destination = common.planned_output(common.output_folder(loaded, sample) / OUTPUT_NAME, output, json_target, force)
    console = common.console_for(json_target)
    with common.recording_errors(destination, "align", loaded, params.to_dict()):
        result = align_workspace(loaded, params)
    common.emit(result, destination)
    if not quiet:
        render(console, result)
        common.echo_written(console, destination, quiet)
