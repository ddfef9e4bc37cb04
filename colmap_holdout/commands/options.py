"""Options shared by several commands, with COLMAP's names where COLMAP has them."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from colmap_holdout.accuracy.points.depth import DEFAULT_DEPTH_EPSILON, DEFAULT_DEPTH_FACTORS
from colmap_holdout.accuracy.points.surface import DEFAULT_RADIUS_M
from colmap_holdout.holdout.split import DEFAULT_FRACTION, DEFAULT_SEED
from colmap_holdout.io.parallel import DASK_CONNECT_TIMEOUT_S

PathType = click.Path(path_type=Path)


def compose(*decorators: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """Apply several click decorators as one."""
    def apply(function: Any) -> Any:
        for decorator in reversed(decorators):
            function = decorator(function)
        return function
    return apply


def parse_thresholds(text: str) -> tuple[float, ...]:
    """``"1,3,5"`` to ``(1.0, 3.0, 5.0)``."""
    try:
        values = tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise click.BadParameter(f"not a comma-separated list of numbers: {text!r}") from None
    if not values or any(not v > 0 for v in values):
        raise click.BadParameter(f"thresholds must be positive numbers: {text!r}")
    return values


class PositiveMetres(click.ParamType):
    """A finite, positive number of metres."""

    name = "METRES"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        """The value as a float, or a one-line usage error."""
        if isinstance(value, float):
            number = value
        else:
            try:
                number = float(value)
            except (TypeError, ValueError):
                self.fail(f"not a number of metres: {value!r}", param, ctx)
        if not (math.isfinite(number) and number > 0):
            self.fail(f"must be a positive, finite number of metres, got {value!r}", param, ctx)
        return number


#: The consensus fit's sigma and inlier threshold (``align``, ``check``, ``report``).
consensus_options = compose(
    click.option("--gnss-accuracy", "gnss_accuracy", type=PositiveMetres(),
                 help="Per-axis GNSS accuracy sigma in metres [default: the median over the images of the RTK "
                      "std from DJI XMP, else 0.05 RTK fixed, 0.5 RTK float, 5 consumer or unknown]."),
    click.option("--inlier-threshold", "inlier_threshold", type=PositiveMetres(),
                 help="Consensus inlier threshold T in metres: a camera farther than T from its GNSS position "
                      "under the consensus fit is an outlier [default: 5 x sigma]."),
)


def model_frame_value(context: click.Context, parameter: click.Parameter, text: str | None) -> str | None:
    """``--model-frame``, checked before any work (bad input is one line) and normalised (``ECEF`` is ``ecef``)."""
    if text is None:
        return None
    from colmap_holdout.accuracy.cameras.delivered import parse_model_frame  # pyproj: only when the option is given

    return parse_model_frame(text).label


def checkpoint_accuracy_value(context: click.Context, parameter: click.Parameter,
                              text: str | None) -> tuple[float, float] | None:
    """``--checkpoint-accuracy H,V``: two non-negative numbers of metres."""
    if text is None:
        return None
    try:
        h, v = (float(part) for part in text.split(","))
    except ValueError:
        raise click.BadParameter(f"expected H,V in metres (for example 0.02,0.03), got {text!r}") from None
    if not (math.isfinite(h) and math.isfinite(v) and h >= 0 and v >= 0):
        raise click.BadParameter(f"H and V must be non-negative numbers of metres, got {text!r}")
    return h, v


survey_options = compose(
    click.option("--model-frame", "model_frame", metavar="FRAME", callback=model_frame_value,
                 help="The model is georeferenced in this frame (ecef, enu:LAT,LON,H or EPSG:CODE; metres): "
                      "also check it as "
                      "delivered, with no fit (delivered_* figures). ecef and enu are what COLMAP's model_aligner "
                      "writes; for enu give the origin it used (WGS84 lat, lon, ellipsoidal height)."),
    click.option("--checkpoint-accuracy", "checkpoint_accuracy", metavar="H,V", callback=checkpoint_accuracy_value,
                 help="Survey RMSE (m) of the GCP checkpoints themselves, horizontal and vertical: adds the ASPRS "
                      "product accuracy (product_rmse_h/v) to the GCP survey statistics."),
)


def surface_crs_value(context: click.Context, parameter: click.Parameter, text: str | None) -> str | None:
    """``--surface-crs``, checked before any work (an unknown CRS is one line)."""
    if text is None:
        return None
    from colmap_holdout.accuracy.gnss.frames import parse_crs  # pyproj: only when the option is given

    parse_crs(text, "--surface-crs")
    return text.strip()


surface_options = compose(
    click.option("--reference-surface", "reference_surface", type=PathType, metavar="FILE",
                 help="A reference surface below the 3D points: LAS/LAZ point cloud or GeoTIFF DEM (the 'surface' "
                      "extra). Gives dz = delivery minus reference height, after the camera similarity (or as "
                      "delivered with --model-frame)."),
    click.option("--surface-crs", "surface_crs", metavar="CRS", callback=surface_crs_value,
                 help="CRS of the reference surface, e.g. EPSG:32615 or EPSG:32615+5703 [default: the file's own]."),
    click.option("--surface-radius", "surface_radius", type=PositiveMetres(), default=DEFAULT_RADIUS_M,
                 show_default=True,
                 help="A cloud's reference height below a point is the median of its points within this many "
                      "metres horizontally."),
)


def depth_factors_value(context: click.Context, parameter: click.Parameter, text: str | None) -> tuple[float, ...]:
    """``--depth-factors 0.9,1.1``: positive focal factors other than 1 (the delivered model is k = 1)."""
    if text is None:
        return DEFAULT_DEPTH_FACTORS
    values = parse_thresholds(text)
    if any(abs(v - 1) < 1e-9 for v in values):
        raise click.BadParameter(f"a focal factor of 1 is the delivered model itself: {text!r}")
    return values


depth_options = compose(
    click.option("--depth-factors", "depth_factors", metavar="K1,K2", callback=depth_factors_value,
                 help="Depth profile: fix every focal length at these multiples of its value and re-run bundle "
                      "adjustment [default: 0.9,1.1]."),
    click.option("--depth-epsilon", "depth_epsilon", type=click.FloatRange(min=0, min_open=True),
                 default=DEFAULT_DEPTH_EPSILON, show_default=True,
                 help="Depth profile: the reprojection RMS rise the images cannot tell from noise (a candidate "
                      "constant, not a validated one)."),
    click.option("--no-depth-profile", "no_depth_profile", is_flag=True,
                 help="Skip the depth profile (the 3D points are then not assessed unless GCPs or a surface "
                      "decide them)."),
)


workspace_options = compose(
    click.argument("workspace", required=False, type=PathType),
    click.option("--input_path", "input_path", type=PathType,
                 help="A model folder (sparse/N), or a sparse/ folder of several, instead of WORKSPACE."),
    click.option("--database_path", "database_path", type=PathType,
                 help="The COLMAP database (default: WORKSPACE/database.db if present)."),
    click.option("--image_path", "image_path", type=PathType,
                 help="The images folder (default: WORKSPACE/images if present)."),
    click.option("--sample", is_flag=True,
                 help="Use the sample workspace bundled with the package (brighton_beach, BSD-2)."),
)

split_options = compose(
    click.option("--fraction", type=click.FloatRange(0, 1, min_open=True, max_open=True),
                 default=DEFAULT_FRACTION, show_default=True, help="Share of registered images held out."),
    click.option("--seed", type=int, default=DEFAULT_SEED, show_default=True,
                 help="Seed of the hashed split (and of RANSAC)."),
    click.option("--holdout", "holdout", multiple=True, metavar="NAME",
                 help="Hold out this image (repeatable); replaces the hashed split."),
    click.option("--holdout-list", "holdout_list", type=PathType,
                 help="File of image names to hold out, one per line; replaces the hashed split."),
)

#: How long ``--dask-scheduler`` waits for the scheduler before the address is bad input.
dask_timeout_option = click.option(
    "--dask-timeout", "dask_timeout", type=click.FloatRange(min=0, min_open=True), default=DASK_CONNECT_TIMEOUT_S,
    show_default=True, metavar="SECONDS", help="Give up on an unreachable --dask-scheduler after this long.")

output_options = compose(
    click.option("--output", "-o", "output", type=PathType,
                 help="Write the JSON here instead of next to sparse/ (never overwrites without --force)."),
    click.option("--json", "json_target", type=click.Choice(["-"]),
                 help="'--json -' prints the JSON to stdout instead of writing a file."),
    click.option("--force", is_flag=True, help="Replace an existing --output file."),
    click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors."),
)


def checkpoints_value(context: click.Context, parameter: click.Parameter, text: str | None) -> str | None:
    """``--checkpoints NAMES|FILE``: an existing file is made absolute (a check may run elsewhere); names stay."""
    if text is None:
        return None
    return str(Path(text).absolute()) if Path(text).is_file() else text.strip()


#: The roles and units of the GCPs (``align``, ``check``, ``report``).
gcp_options = compose(
    click.option("--checkpoints", "checkpoints", metavar="NAMES|FILE", callback=checkpoints_value,
                 help="Checkpoints: comma-separated GCP names of --gcps, or a second gcp_list.txt (its own CRS "
                      "header) whose points are all checkpoints. Every other GCP is a control point: with "
                      "checkpoints named, the control GCPs fix the frame (control similarity)."),
    click.option("--gcp-height-unit", "gcp_height_unit", type=click.Choice(["m", "ft", "us-ft"]),
                 help="Unit of the GCP heights [default: the CRS's vertical unit; a projected CRS without one: its "
                      "horizontal unit; geographic: m]."),
)
