"""``check``: runs the findings (:mod:`colmap_holdout.delivery.findings`) and assembles one overall verdict.

The paper's lesson, made operational: completeness, internal consistency, the accuracy of
the cameras and that of the 3D points are different questions, and a perfect internal
score certifies nothing. Each finding and its rules live in its own module; this one finds
the inputs (the GCP file, the GNSS sources), runs the score and the alignment once, and
hands their summaries to the findings.

Overall: FAIL if any finding fails, otherwise UNVERIFIED if any finding could not be
verified (no external reference; no database to count registrations against; the depth
scale unverified), otherwise PASS. Warnings never turn a verdict into a pass or a fail;
they are listed beside it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from colmap_holdout.accuracy.align import AlignParameters, align_workspace, vertical_tolerance
from colmap_holdout.accuracy.checkpoint_inputs import checkpoint_inputs
from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.elevation.survey_points import GCP_LIST, checkpoint_file_kind, checkpoint_value_kind
from colmap_holdout.accuracy.elevation_step import elevation_step
from colmap_holdout.accuracy.gnss import collect_gnss
from colmap_holdout.accuracy.gnss.sources import available_sources, workspace_request
from colmap_holdout.accuracy.options import ReferenceOptions, ordered
from colmap_holdout.accuracy.sim3 import MIN_POINTS
from colmap_holdout.accuracy.survey_data.fields import SurveyDataRequest, survey_data_fields
from colmap_holdout.delivery.findings.checkpoints import (
    GCP_CHECK_FIELDS,
)
from colmap_holdout.delivery.findings.completeness import completeness_finding
from colmap_holdout.delivery.findings.consistency import internal_finding
from colmap_holdout.delivery.findings.external import (
    external_finding,
    no_reference_finding,
)
from colmap_holdout.delivery.findings.finding import (
    COMPLETENESS,
    EXTERNAL,
    FAIL,
    PRODUCTS,
    UNVERIFIED,
    WARNING,
    Finding,
    lowered,
    overall_verdict,
)
from colmap_holdout.delivery.findings.points import (
    no_points_finding,
    points_finding,
)
from colmap_holdout.delivery.findings.products import has_products, products_finding
from colmap_holdout.delivery.findings.survey_data import add_survey_data
from colmap_holdout.delivery.hashes import delivery_product_files, input_hashes
from colmap_holdout.delivery.tolerance import no_reference_error, resolve_tolerance, with_label
from colmap_holdout.holdout.score import Progress, ScoreParameters, score_workspace
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED
from colmap_holdout.io.delivered import FORMAT_ODM
from colmap_holdout.io.result import STATUS_OK, Result
from colmap_holdout.io.workspace import Workspace

DEFAULT_MIN_REGISTRATION = 0.95
#: Metres. A placeholder for the delivery's own specification, stated beside every verdict.
DEFAULT_TOLERANCE_M = 1.0
#: The GCP file looked for in an ODM project or OpenSfM dataset when ``--gcps`` is not given (their name).
GCP_FILE_NAME = "gcp_list.txt"
OUTPUT_NAME = "holdout_check.json"
#: The elevation test's summary fields a check carries (SPEC "Where they appear").
ELEVATION_FIELDS = ("elevation", "elevation_points", "products_untested", "elevation_notes")
#: Align summary fields the check summary carries (batch rows read them).
CHECK_ALIGN_FIELDS = ("cv_rmse_m", "n_cv", "consensus_rmse_m", "n_outliers", "depth_uncertainty_m", "focal_drift",
                      "focal_drift_band", "baro_ratio", "gsd_median_m", "overlap_ge5_share", "n_weakly_tied",
                      "n_orientation_outliers")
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
        """Plain-data form for the JSON ``parameters`` block (the keys flat, in their stable order).

        ``tolerance_m`` is null under ``--tolerance Ngsd``: the metres are resolved from the GSD
        (``summary.tolerance_m``), and the unused default must not read as the tolerance.
        """
        tolerance_m = None if self.tolerance_gsd is not None else self.tolerance_m
        data = {"min_registration": self.min_registration, "tolerance_m": tolerance_m,
                "tolerance_given": self.tolerance_given, "fraction": self.fraction, "seed": self.seed,
                "holdout": list(self.holdout), **self.options.to_dict(), "tolerance_gsd": self.tolerance_gsd}
        return ordered(data, PARAMETER_ORDER)

    def score_parameters(self) -> ScoreParameters:
        """The hold-out score's parameters (its defaults, this split)."""
        return ScoreParameters(fraction=self.fraction, seed=self.seed, holdout=self.holdout)

    def elevation_options(self) -> ElevationOptions:
        """The elevation options, ``--vertical-tolerance`` defaulting to ``--tolerance`` (metres or Ngsd)."""
        elevation = self.options.elevation
        if elevation.vertical_tolerance_m is not None or elevation.vertical_tolerance_gsd is not None:
            return elevation
        if self.tolerance_gsd is not None:
            return dataclasses.replace(elevation, vertical_tolerance_gsd=self.tolerance_gsd)
        return dataclasses.replace(elevation, vertical_tolerance_m=self.tolerance_m)

    def align_parameters(self, gcps: Path | None, in_sample: bool = False) -> AlignParameters:
        """The alignment's parameters: the same options (``gcps`` as found, in-sample when ODM's own) and split."""
        options = dataclasses.replace(self.options, gcps=gcps, gcps_in_sample=in_sample,
                                      elevation=self.elevation_options())
        return AlignParameters(options, fraction=self.fraction, seed=self.seed, holdout=self.holdout)


@dataclass
class CheckResult(Result):
    """A check's result, which also carries the score and align documents it was built on."""

    parts: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The stable JSON document, with ``score`` and ``align`` (or null) appended."""
        document = super().to_dict()
        document.update(self.parts)
        return document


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
    """``--gcps`` when given, else an ODM project's or OpenSfM dataset's own ``gcp_list.txt`` when present.

    A COLMAP workspace or a bare model uses the GCP files given and no other: a gcp_list.txt
    beside it may belong to anything.
    """
    if explicit is not None:
        return explicit
    if workspace.delivery is None:
        return None
    candidate = workspace.root / GCP_FILE_NAME
    return candidate if candidate.is_file() else None


def has_gcps(workspace: Workspace, params: CheckParameters, gcps: Path | None) -> bool:
    """GCPs to check against: a GCP file (given or found), an image-marked checkpoint file, or the delivery's own.

    A survey point file is no GCP: it never fixes the frame (SPEC "Survey point files").
    """
    marked = any(checkpoint_file_kind(path) == GCP_LIST for path in checkpoint_files(params))
    return gcps is not None or marked or bool(workspace.delivery is not None and workspace.delivery.gcps)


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


def checkpoint_files(params: CheckParameters) -> list[Path]:
    """The files among the ``--checkpoints`` values (the others are GCP names)."""
    return [Path(text) for text in params.options.checkpoints if checkpoint_value_kind(text) == "file"
            and Path(text).is_file()]


def given_files(params: CheckParameters) -> dict[str, Any]:
    """The JSON ``inputs`` entries of the ``--checkpoints`` files, ``--reference-surface`` and ``--product``,
    when given."""
    files: dict[str, Any] = {"checkpoints": [str(p) for p in checkpoint_files(params)],
                             "reference_surface": params.options.reference_surface,
                             "products": [str(p) for p in params.options.elevation.products]}
    return {key: str(value) if isinstance(value, Path) else value for key, value in files.items() if value}


def workspace_hashes(workspace: Workspace, params: CheckParameters) -> dict[str, str]:
    """The input hashes of a loaded workspace (an OpenSfM delivery's: every file it read)."""
    elevation = params.options.elevation
    extra = [params.options.gnss_file, gcp_file(workspace, params.options.gcps), params.options.reference_surface,
             *checkpoint_files(params), *delivery_product_files(workspace.root, workspace.delivery is not None,
                                                                elevation.products, elevation.no_products)]
    if workspace.delivery is not None:
        return input_hashes([], None, [*workspace.delivery.files, *extra])
    return input_hashes([m.path for m in workspace.models], workspace.database_path, extra)


def vertical_tolerance_of(summary: dict[str, Any], params: CheckParameters) -> tuple[float, str | None]:
    """The vertical tolerance the elevation test used, in metres, and its label for a GSD multiple."""
    elevation = params.elevation_options()
    if elevation.vertical_tolerance_gsd is not None:
        metres = vertical_tolerance(elevation, summary.get("gsd_median_m"))
        return metres, f"{elevation.vertical_tolerance_gsd:g} GSD = {metres:.3f} m"
    return vertical_tolerance(elevation, None), None


def unreferenced_elevation(workspace: Workspace, params: CheckParameters) -> dict[str, Any]:
    """The products' elevation test without any reference frame (no camera GNSS, no GCPs): products with a CRS."""
    options = dataclasses.replace(params.options, elevation=params.elevation_options())
    inputs = checkpoint_inputs(options.checkpoints, options.elevation.checkpoint_crs, options.elevation.point_order)
    if params.tolerance_gsd is not None or options.elevation.vertical_tolerance_gsd is not None:
        return {}
    outcome = elevation_step(workspace, options, inputs, None, None, np.empty((0, 3)),
                             vertical_tolerance(options.elevation, None))
    return outcome.summary() if outcome is not None else {}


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
    elevated: dict[str, Any] = {}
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
        elevated = align.summary
        if has_products(align.summary):
            findings.append(products_finding(align.summary, *vertical_tolerance_of(align.summary, params)))
        add_survey_data(findings, align.summary, COMPLETENESS, EXTERNAL)
    else:  # no camera GNSS and no GCPs
        why = reason or "no external reference"
        if params.options.reference_surface is not None:
            why += (f"; the reference surface {params.options.reference_surface} cannot be used without the "
                    "camera-based GNSS similarity")
        findings.append(no_reference_finding(why, params.tolerance_m))
        findings.append(no_points_finding(why))
        unreferenced = elevated = unreferenced_elevation(workspace, params)
        if has_products(unreferenced):
            findings.append(products_finding(unreferenced, *vertical_tolerance_of(unreferenced, params)))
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
    if workspace.delivery is not None and workspace.delivery.notes:  # how the delivery was read (a pitfall said)
        summary["delivery_notes"] = list(workspace.delivery.notes)
    if "elevation" in elevated or elevated.get("products_untested"):
        summary.update({key: elevated.get(key, []) for key in ELEVATION_FIELDS})
        summary["products_verdict"] = next((f.verdict for f in findings if f.name == PRODUCTS), None)
    if align is not None and "gcp_reference" in align.summary:
        summary.update({key: align.summary.get(key) for key in GCP_CHECK_FIELDS})
        if reason is not None:
            notes.append(f"no camera GNSS ({reason}): the GCPs fix the frame")
    if align is None:
        notes.append(f"external accuracy UNVERIFIED: {reason}")
    inputs = {**score.inputs, "image_path": str(workspace.image_path) if workspace.image_path else None,
              "gnss_file": str(params.options.gnss_file) if params.options.gnss_file else None,
              "gcps": str(gcps) if gcps else None, **given_files(params)}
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
