"""Options shared by several commands, with COLMAP's names where COLMAP has them."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from colmap_holdout.accuracy.elevation.heights import DEFAULT_MAX_EDGE_M
from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.elevation.points3d import DEFAULT_POINT_RADIUS_M
from colmap_holdout.accuracy.elevation.states import DEFAULT_MAX_SLOPE_PERCENT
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


def checkpoints_value(context: click.Context, parameter: click.Parameter, values: tuple[str, ...]
                      ) -> tuple[str, ...]:
    """``--checkpoints NAMES|FILE`` (repeatable): an existing file is made absolute (a check may run elsewhere)."""
    return tuple(str(Path(text).absolute()) if Path(text).is_file() else text.strip() for text in values)


#: The roles and units of the GCPs (``align``, ``check``, ``report``).
gcp_options = compose(
    click.option("--checkpoints", "checkpoints", metavar="NAMES|FILE", multiple=True, callback=checkpoints_value,
                 help="Checkpoints (repeatable): comma-separated GCP names of --gcps; a second gcp_list.txt (its own "
                      "CRS header) whose points are all image-marked checkpoints; or a survey point file (name, "
                      "easting, northing, height[, code]: RTK check shots without image marks) that tests the "
                      "heights of the 3D points and products. Every other GCP is a control point: with "
                      "checkpoints named, the control GCPs fix the frame (control similarity)."),
    click.option("--gcp-height-unit", "gcp_height_unit", type=click.Choice(["m", "ft", "us-ft"]),
                 help="Unit of the GCP heights [default: the CRS's vertical unit; a projected CRS without one: its "
                      "horizontal unit; geographic: m]."),
)


def crs_value(option: str) -> Callable[[click.Context, click.Parameter, str | None], str | None]:
    """A CRS option checked before any work (an unknown CRS is one line); ``model`` passes for --product-crs."""
    def check(context: click.Context, parameter: click.Parameter, text: str | None) -> str | None:
        if text is None or (option == "--product-crs" and text.strip().lower() == "model"):
            return text.strip().lower() if text is not None else None
        from colmap_holdout.accuracy.gnss.frames import parse_crs  # pyproj: only when the option is given

        parse_crs(text, option)
        return text.strip()
    return check


def names_value(context: click.Context, parameter: click.Parameter, values: tuple[str, ...]) -> tuple[str, ...]:
    """Repeatable comma-separated names, flattened."""
    return tuple(name.strip() for text in values for name in text.split(",") if name.strip())


#: Elevation at surveyed points (``align``, ``check``, ``report``, ``elevation``): SPEC "Elevation".
elevation_options = compose(
    click.option("--point-order", "point_order", metavar="ORDER",
                 help="Column order of a headerless survey point file: the letters N, E, Z with P (point) and D "
                      "(description) optional, e.g. PENZD, NEZ [default: PNEZD, the Civil 3D order]."),
    click.option("--checkpoint-crs", "checkpoint_crs", metavar="CRS", callback=crs_value("--checkpoint-crs"),
                 help="CRS of a survey point file without a CRS first line, e.g. EPSG:32617 or EPSG:6347+5703."),
    click.option("--product", "products", type=PathType, multiple=True, metavar="FILE",
                 help="A delivered product to test at the checkpoints (repeatable): a dense cloud (PLY, LAS/LAZ, "
                      "an Entwine ept.json) or a grid (GeoTIFF DSM/DTM), besides the delivery's own."),
    click.option("--product-crs", "product_crs", metavar="CRS|model", callback=crs_value("--product-crs"),
                 help="CRS of the --product files that name none; 'model' for a PLY in the delivery's model frame."),
    click.option("--no-products", "no_products", is_flag=True,
                 help="Do not test the delivery's own products (dense/fused.ply, ODM's cloud and DEMs)."),
    click.option("--exclude", "exclude", multiple=True, metavar="NAMES", callback=names_value,
                 help="Leave these checkpoints out of the elevation figures (a documented blunder; repeatable)."),
    click.option("--vegetated-codes", "vegetated_codes", multiple=True, metavar="CODES", callback=names_value,
                 help="Point codes of vegetated checkpoints (VVA) besides 'VVA' itself."),
    click.option("--point-radius", "point_radius", type=PositiveMetres(), default=DEFAULT_POINT_RADIUS_M,
                 show_default=True, help="The 3D points' height at a checkpoint: a robust plane through the points "
                                         "within this many metres."),
    click.option("--max-edge", "max_edge", type=PositiveMetres(), default=DEFAULT_MAX_EDGE_M, show_default=True,
                 help="A cloud's triangle with an edge longer than this many metres gives no height."),
    click.option("--max-slope", "max_slope", type=click.FloatRange(min=0, min_open=True),
                 default=DEFAULT_MAX_SLOPE_PERCENT, show_default=True, metavar="PERCENT",
                 help="A checkpoint on a steeper local slope is 'steep': shown, not in the NVA figures."),
)


def elevation_values(flags: dict[str, Any]) -> ElevationOptions:
    """The elevation options the flags of :data:`elevation_options` name (paths absolute: a check may run
    elsewhere); ``vertical_tolerance`` is metres, a GSD multiple, or absent."""
    tolerance = flags.get("vertical_tolerance")
    multiple = getattr(tolerance, "multiple", None)
    return ElevationOptions(point_order=flags["point_order"], checkpoint_crs=flags["checkpoint_crs"],
                            products=tuple(p.absolute() for p in flags["products"]), product_crs=flags["product_crs"],
                            no_products=flags["no_products"], excluded=flags["exclude"],
                            vegetated_codes=flags["vegetated_codes"], point_radius_m=flags["point_radius"],
                            max_edge_m=flags["max_edge"], max_slope_percent=flags["max_slope"],
                            vertical_tolerance_m=None if multiple is not None else tolerance,
                            vertical_tolerance_gsd=multiple)
