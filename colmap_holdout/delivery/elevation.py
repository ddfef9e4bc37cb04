"""``elevation``: delivered products alone against surveyed check heights, with no SfM model (SPEC "Elevation").

For a product-only delivery (Pix4D, Metashape, DJI Terra, lidar): every product is tested
at every checkpoint in its own CRS, and the Products rule decides: FAIL if any product
FAILs, else UNVERIFIED if any is, else PASS. The JSON's summary holds SPEC's
``elevation`` entries and ``elevation_points`` rows; the control report is one CSV row per
checkpoint and product.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.checkpoint_inputs import checkpoint_inputs
from colmap_holdout.accuracy.elevation.checkpoints import CheckShots, check_names, gcp_shots, survey_shots
from colmap_holdout.accuracy.elevation.delivery import ProductRequest, elevation_test
from colmap_holdout.accuracy.elevation.options import MODEL_FRAME, ElevationOptions
from colmap_holdout.accuracy.elevation.verdicts import products_verdict
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.result import STATUS_OK, Result

OUTPUT_NAME = "holdout_elevation.json"
REPORT_NAME = "holdout_elevation.csv"
#: The control report's columns (one row per checkpoint and product).
REPORT_COLUMNS = ("surface", "name", "e", "n", "z_survey", "z_surface", "dz_m", "code", "state", "reason", "slope",
                  "n_used", "vegetated")
CHECKPOINT = "checkpoint"


@dataclass(frozen=True)
class ElevationParameters:
    """The checkpoint files, their CRS and order, the products and the test's settings."""

    checkpoints: tuple[str, ...]
    products: tuple[Path, ...]
    vertical_tolerance_m: float
    options: ElevationOptions = ElevationOptions()
    gcp_height_unit: str | None = None
    checkpoint_accuracy: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON ``parameters``."""
        return {"checkpoints": list(self.checkpoints), "products": [str(p) for p in self.products],
                "vertical_tolerance_m": self.vertical_tolerance_m, "gcp_height_unit": self.gcp_height_unit,
                "checkpoint_accuracy": list(self.checkpoint_accuracy) if self.checkpoint_accuracy else None,
                **{k: v for k, v in self.options.to_dict().items() if k not in ("products", "vertical_tolerance_m",
                                                                                 "vertical_tolerance_gsd")}}


def checkpoint_sets(params: ElevationParameters) -> list[CheckShots]:
    """Every checkpoint file as a set; image-marked gcp_list files test with their coordinates alone."""
    inputs = checkpoint_inputs(params.checkpoints, params.options.checkpoint_crs, params.options.point_order)
    if inputs.names is not None:
        raise BadInputError("elevation: --checkpoints takes files here (there is no --gcps file to name GCPs of)")
    sets = [survey_shots(points, params.gcp_height_unit) for points in inputs.survey_files]
    for gcp_list in inputs.gcp_lists:
        names = {o.gcp_name for o in gcp_list.observations}
        sets.append(gcp_shots(gcp_list, str(gcp_list.what), dict.fromkeys(names, CHECKPOINT), False,
                              params.gcp_height_unit))
    if not sets:
        raise BadInputError("elevation needs --checkpoints FILE: the surveyed check heights")
    check_names(sets, frozenset(params.options.excluded))
    return sets


def elevation_products(params: ElevationParameters) -> Result:
    """The elevation test of the products, and the verdict by the Products rule."""
    if not params.products:
        raise BadInputError("elevation needs one or more PRODUCT files (a dense cloud or a DSM)")
    if params.options.product_crs == MODEL_FRAME:
        raise BadInputError("elevation: --product-crs model needs a delivery's model frame; give the product's CRS "
                            "(or run check on the workspace)")
    sets = checkpoint_sets(params)
    settings = params.options.settings(params.vertical_tolerance_m, params.checkpoint_accuracy)
    products = [ProductRequest(path, params.options.product_crs) for path in params.products]
    outcome = elevation_test(sets, None, products, params.options, settings)
    verdict = products_verdict(r.verdict for r in outcome.results)
    summary: dict[str, Any] = {
        "verdict": verdict,
        "vertical_tolerance_m": params.vertical_tolerance_m,
        "n_products": len(outcome.results),
        "n_checkpoints": sum(len(s) for s in sets),
        "checkpoint_files": [{"path": s.source, "kind": s.kind, "n": len(s), "crs": s.crs.name} for s in sets],
        **outcome.summary(),
    }
    summary.pop("products_untested")
    summary.pop("elevation_notes")
    inputs = {"products": [str(p) for p in params.products], "checkpoints": [s.source for s in sets]}
    return Result("elevation", inputs, params.to_dict(), STATUS_OK, summary, "points",
                  summary["elevation_points"], outcome.notes)


def control_report(rows: Sequence[dict[str, Any]]) -> str:
    """The control report: one CSV row per checkpoint and product, SPEC's row keys as columns."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=REPORT_COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: "" if row.get(key) is None else row[key] for key in REPORT_COLUMNS})
    return buffer.getvalue()

