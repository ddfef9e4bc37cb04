"""The elevation test of a delivery: its checkpoints on the 3D points and on each product (SPEC "Elevation").

The 3D points are tested in the local ENU frame of the reference (ellipsoidal heights),
through the 3D points' transform (the reference similarity, or none with
``--model-frame``). A product with a CRS is tested in that CRS, the checkpoints
transformed into it; a PLY in the model frame (``--product-crs model``, the default of a
found ``dense/fused.ply``) goes through the 3D points' transform into ENU. Readers are in
:mod:`colmap_holdout.io.products`; the heights, states and figures in this package.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.checkpoints import (
    CheckShots,
    control_names,
    distance_to_extent,
    in_crs,
    in_enu,
    product_height_unit,
    require_near,
)
from colmap_holdout.accuracy.elevation.elevation_warnings import CoordinatePrecision
from colmap_holdout.accuracy.elevation.grid import grid_heights, grid_read_radius
from colmap_holdout.accuracy.elevation.heights import SurfaceHeights, SurfaceUnits
from colmap_holdout.accuracy.elevation.options import MODEL_FRAME, ElevationOptions
from colmap_holdout.accuracy.elevation.points3d import plane_heights
from colmap_holdout.accuracy.elevation.result import CLOUD, POINTS3D, SurfaceInfo, SurfaceResult, evaluate_surface
from colmap_holdout.accuracy.elevation.states import ElevationSettings, SurfaceCheckpoints
from colmap_holdout.accuracy.elevation.survey_points import GCP_LIST
from colmap_holdout.accuracy.elevation.tin import cloud_read_radius_m, tin_heights
from colmap_holdout.accuracy.gnss.datum import coarse_warning, inspect_transform
from colmap_holdout.accuracy.gnss.frames import LocalFrame, parse_crs
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]
#: Model coordinates (n, 3) to ENU metres: the 3D points' transform.
ToEnu = Callable[[Array], Array]
PRODUCT_OPTION = "--product"
#: The warning code of a survey point file whose datum goes to WGS84 coarsely (issue 32's datum rule).
COARSE_DATUM = "coarse_datum"


@dataclass(frozen=True)
class ModelFrame:
    """The delivery's model and its way into ENU metres: the 3D points' frame."""

    points: Array
    to_enu: ToEnu
    frame: LocalFrame
    label: str
    cameras_enu: Array = field(default_factory=lambda: np.empty((0, 3)))


@dataclass(frozen=True)
class ProductRequest:
    """A product to test: its path, the CRS it is given (``model``, a CRS, or None: its own), found or named."""

    path: Path
    crs: str | None
    found: bool = False
    #: The short name of its surface in the output (the file name; made unique by :func:`unique_names`).
    name: str = ""


@dataclass
class ElevationOutcome:
    """Every surface's result; the products found but not tested, each with why; notes (``--no-products``)."""

    results: list[SurfaceResult]
    notes: list[str] = field(default_factory=list)
    untested: list[tuple[str, str]] = field(default_factory=list)

    @property
    def products(self) -> list[SurfaceResult]:
        """The products' results (every surface but the 3D points)."""
        return [r for r in self.results if r.kind != POINTS3D]

    @property
    def has_products(self) -> bool:
        """Whether the Products finding is present: a product tested or found untested."""
        return bool(self.products or self.untested)

    def summary(self) -> dict[str, Any]:
        """``summary.elevation``, ``summary.elevation_points`` and the untested products (SPEC "Where they appear")."""
        return {"elevation": [r.to_dict() for r in self.results],
                "elevation_points": [row for r in self.results for row in r.point_rows()],
                "products_untested": [{"product": name, "reason": reason} for name, reason in self.untested],
                "elevation_notes": list(self.notes)}


def combined(sets: Sequence[CheckShots], coordinates: Sequence[Array]) -> SurfaceCheckpoints:
    """The checkpoints of every set in one surface's frame; a name used twice across the sets is bad input."""
    names = [name for s in sets for name in s.names]
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise BadInputError(f"--checkpoints: the point name {name!r} is used twice across the checkpoint files "
                                "(names must be unique)")
        seen.add(name)
    xyz = np.vstack(coordinates) if coordinates else np.empty((0, 3))
    return SurfaceCheckpoints(tuple(names), xyz[:, 0], xyz[:, 1], xyz[:, 2],
                              tuple(code for s in sets for code in s.codes), control_names(sets))


def product_units(crs: CRS) -> SurfaceUnits:
    """Metres per unit of a product's coordinates and heights."""
    axes = crs.axis_info
    horizontal = float(axes[0].unit_conversion_factor) if axes and crs.is_projected else 1.0
    return SurfaceUnits(horizontal, product_height_unit(crs))


def precision_of(path: Path, resolution: float | None, stored_dtype: str, bounds: tuple[float, ...],
                 units: SurfaceUnits) -> CoordinatePrecision | None:
    """The coordinate step in metres at the product's largest coordinate (float32 PLY), or its LAS scale."""
    if resolution is None:
        return None
    largest = float(max(abs(b) for b in bounds)) if bounds else 0.0
    return CoordinatePrecision(path.name, float(resolution) * units.horizontal_m, largest, stored_dtype)


def xy_extent(xyz: Array) -> tuple[float, float, float, float] | None:
    """(xmin, ymin, xmax, ymax) of points, None without any."""
    if not len(xyz):
        return None
    low, high = xyz[:, :2].min(axis=0), xyz[:, :2].max(axis=0)
    return float(low[0]), float(low[1]), float(high[0]), float(high[1])


def points3d_surface(model: ModelFrame, checkpoints: SurfaceCheckpoints, settings: ElevationSettings
                     ) -> SurfaceResult:
    """The model's own 3D points: the robust local plane in ENU."""
    enu = model.to_enu(model.points) if len(model.points) else np.empty((0, 3))
    heights = plane_heights(enu, checkpoints.xy, settings.point_radius_m)
    info = SurfaceInfo(POINTS3D, POINTS3D, None, f"ENU metres, ellipsoidal heights, after the {model.label}",
                       xy_extent(enu))
    return evaluate_surface(info, checkpoints, heights, settings)


def cloud_in_model_frame(request: ProductRequest, model: ModelFrame | None, checkpoints: SurfaceCheckpoints,
                         settings: ElevationSettings) -> SurfaceResult:
    """A PLY in the model frame: every point through the 3D points' transform, then the TIN in ENU."""
    from colmap_holdout.io.products import read_cloud_near

    if model is None:
        raise BadInputError(f"{PRODUCT_OPTION} {request.path}: --product-crs model needs the delivery's reference "
                            "frame (camera GNSS, control GCPs or --model-frame)")
    cloud = read_cloud_near(request.path, None, 0.0, what=PRODUCT_OPTION)
    enu = model.to_enu(cloud.xyz)
    heights = tin_heights(enu, checkpoints.xy, settings.max_edge_m, cloud.classification)
    scale = float(np.median(np.linalg.norm(model.to_enu(np.eye(3)) - model.to_enu(np.zeros((1, 3))), axis=1)))
    precision = precision_of(request.path, cloud.resolution, cloud.stored_dtype, cloud.bounds,
                             SurfaceUnits(scale, scale))
    info = SurfaceInfo(request.name or request.path.name, CLOUD, request.path,
                       f"ENU metres, through the {model.label}", xy_extent(enu), precision=precision)
    return evaluate_surface(info, checkpoints, heights, settings)


def product_crs_of(request: ProductRequest, from_file: CRS | None) -> tuple[CRS, str]:
    """``--product-crs`` when given, else the file's own; a product with neither is bad input."""
    if request.crs is not None:
        return parse_crs(request.crs, "--product-crs"), "--product-crs"
    if from_file is None:
        raise BadInputError(f"{PRODUCT_OPTION} {request.path}: the file names no CRS; give it with --product-crs")
    return from_file, "file"


def georeferenced_product(request: ProductRequest, sets: Sequence[CheckShots], settings: ElevationSettings
                          ) -> tuple[SurfaceResult, list[Array]]:
    """A cloud or grid with a CRS: the checkpoints transformed into it; the result and each set's distances (m)."""
    from colmap_holdout.io.products import cloud_header, grid_header, product_kind, read_cloud_near, read_grid_near

    kind = product_kind(request.path, PRODUCT_OPTION)
    header: Any = cloud_header(request.path, what=PRODUCT_OPTION) if kind == CLOUD else \
        grid_header(request.path, what=PRODUCT_OPTION)
    crs, crs_from = product_crs_of(request, header.crs)
    if crs.is_geographic:
        raise BadInputError(f"{PRODUCT_OPTION} {request.path}: {crs.name} is geographic (degrees); a product must "
                            "be in a projected CRS (metres or feet), e.g. its UTM zone")
    units = product_units(crs)
    transformed = [in_crs(s, crs) for s in sets]
    notes = {note for _, note in transformed if note}
    checkpoints = combined(sets, [xyz for xyz, _ in transformed])
    heights: SurfaceHeights
    if kind == CLOUD:
        radius = units.length(cloud_read_radius_m(settings.max_edge_m))
        cloud = read_cloud_near(request.path, checkpoints.xy, radius, what=PRODUCT_OPTION)
        heights = tin_heights(cloud.xyz, checkpoints.xy, settings.max_edge_m, cloud.classification, radius, units)
        precision = precision_of(request.path, cloud.resolution, cloud.stored_dtype, cloud.bounds, units)
    else:
        radius = grid_read_radius(settings.max_edge_m, float(max(np.abs(header.resolution))), units)
        grid = read_grid_near(request.path, checkpoints.xy, radius, what=PRODUCT_OPTION)
        heights = grid_heights(grid.transform, grid.windows, checkpoints.xy, settings.max_edge_m, units)
        precision = None
    frame = f"{crs.name} ({'its own CRS' if crs_from == 'file' else crs_from})"
    info = SurfaceInfo(request.name or request.path.name, kind, request.path, frame, tuple(header.bounds), units,
                       precision, "; ".join(sorted(notes)) or None)
    distances = [distance_to_extent(xyz[:, :2], tuple(header.bounds)) * units.horizontal_m for xyz, _ in transformed]
    return evaluate_surface(info, checkpoints, heights, settings), distances


def datum_warnings(sets: Sequence[CheckShots], frame: LocalFrame, tolerance_m: float) -> list[str]:
    """SPEC "Coarse datum transforms": a survey point file whose CRS goes to WGS84 (the 3D points' frame)
    through a transformation coarser than a tenth of the tolerance; no fit absorbs its constant shift."""
    warnings = []
    for shots in sets:
        if shots.kind == GCP_LIST or not len(shots):  # a gcp_list.txt's transformation is judged with the GCPs
            continue
        transform = inspect_transform(shots.crs, f"--checkpoints {Path(shots.source).name}", frame.lon0, frame.lat0)
        warning = coarse_warning(transform, tolerance_m, "between the surveyed heights and the 3D points")
        warnings += [warning] if warning else []
    return warnings


def with_datum_warnings(result: SurfaceResult, sets: Sequence[CheckShots], frame: LocalFrame,
                        tolerance_m: float) -> SurfaceResult:
    """The result with a ``coarse_datum`` warning for each survey point file in a coarse datum."""
    found = datum_warnings(sets, frame, tolerance_m)
    if not found:
        return result
    return dataclasses.replace(result, warnings=(*result.warnings, *found),
                               warning_codes=(*result.warning_codes, *[COARSE_DATUM] * len(found)))


def unique_names(products: Sequence[ProductRequest]) -> list[ProductRequest]:
    """The products with a distinct ``name`` each: a file name, with its folder where two share one."""
    names = [p.path.name for p in products]
    return [dataclasses.replace(p, name=f"{p.path.parent.name}/{p.path.name}" if names.count(p.path.name) > 1
                                else p.path.name) for p in products]


def elevation_test(sets: Sequence[CheckShots], model: ModelFrame | None, products: Sequence[ProductRequest],
                   options: ElevationOptions, settings: ElevationSettings) -> ElevationOutcome:
    """Every surface's test: the 3D points (with a model frame), then each product; the 10 km rule per file."""
    results: list[SurfaceResult] = []
    notes: list[str] = []
    distances: list[list[Array]] = [[] for _ in sets]
    if model is not None:
        enu = [in_enu(s, model.frame) for s in sets]
        checkpoints = combined(sets, enu)
        results.append(with_datum_warnings(points3d_surface(model, checkpoints, settings), sets, model.frame,
                                           settings.vertical_tolerance_m))
        if len(model.cameras_enu):
            centre = np.median(model.cameras_enu, axis=0)
            for index, xyz in enumerate(enu):
                distances[index].append(np.hypot(*(xyz[:, :2] - centre[:2]).T))
    for request in unique_names(products):
        if request.crs == MODEL_FRAME:
            enu_sets = [in_enu(s, model.frame) for s in sets] if model is not None else []
            results.append(cloud_in_model_frame(request, model, combined(sets, enu_sets), settings))
            continue
        result, product_distances = georeferenced_product(request, sets, settings)
        results.append(result)
        for index, distance in enumerate(product_distances):
            distances[index].append(distance)
    for shots, to_each in zip(sets, distances, strict=True):
        if shots.kind != GCP_LIST:
            require_near(shots, to_each)
    return ElevationOutcome(results, notes)
