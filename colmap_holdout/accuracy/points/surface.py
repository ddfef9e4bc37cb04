"""Reference surfaces (``--reference-surface``): a LAS/LAZ cloud or a GeoTIFF DEM below the delivery's 3D points.

The delivery's points arrive as WGS84 geodetic positions (lat, lon, ellipsoidal h) and
are transformed with pyproj (3D) into the surface's CRS, so their heights follow that
CRS's vertical datum where PROJ knows it. Below each point the reference height is the
median of the cloud's points within ``radius`` horizontally (scipy cKDTree), or the
DEM's bilinear height (scipy ``map_coordinates``; a nodata cell leaves the point
uncovered). ``dz`` is the delivery's height minus the reference's, in metres; points
with no reference under them are counted and left out. laspy (with lazrs for LAZ) and
rasterio are the ``surface`` extra, imported only here.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.gnss.frames import WGS84_3D, LocalFrame, parse_crs
from colmap_holdout.accuracy.sim3 import rms
from colmap_holdout.accuracy.survey import survey_statistics
from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.meta import install_hint

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]

DEFAULT_RADIUS_M = 0.5
NMAD_FACTOR = 1.4826
CLOUD_SUFFIXES = (".las", ".laz")
DEM_SUFFIXES = (".tif", ".tiff")
#: A LAS header's fields up to the VLR count (header size at 94, point offset at 96, VLR count at 100).
LAS_HEADER_FIELDS = 104
VLR_HEADER_BYTES = 54
#: At most this many (E, N, dz) points go into the summary for the report's map.
MAP_POINTS = 3000
#: A cloud's median height is taken over at most this many nearest points at once (exact beyond, one by one).
NEIGHBOURS = 64
#: The summary keys the surface figures add (``survey_surface`` aside).
SURFACE_FIGURES = ("surface_n", "surface_dz_median_m", "surface_dz_rmse_m", "surface_dz_nmad_m", "surface_dz_p5_m",
                   "surface_dz_p95_m", "survey_surface")
DATUM_NOTE = ("reference surface: a vertical datum mismatch (e.g. ellipsoidal against geoid heights, or a CRS with "
              "no vertical datum) shows as a constant dz; it is reported, not removed")


@dataclass(frozen=True)
class ReferenceSurface:
    """A loaded surface: its kind, CRS, and a lookup from CRS x, y to reference heights in metres (NaN: none)."""

    path: Path
    kind: str
    crs: CRS
    crs_from: str
    heights: Callable[[Array, Array], Array]
    description: str


def unit_factor(crs: CRS, index: int) -> float:
    """Metres per unit of a CRS axis (1 when the axis is absent)."""
    axes = crs.axis_info
    return float(axes[index].unit_conversion_factor) if len(axes) > index else 1.0


def height_factors(crs: CRS) -> tuple[float, float]:
    """Metres per stored height unit of the reference, and of a height pyproj returns in this CRS.

    With a vertical axis both are its unit; without one the file's heights are in the
    horizontal unit of a projected CRS (as LAS stores them), in metres for a geographic
    one, and pyproj passes the ellipsoidal height through in metres.
    """
    if len(crs.axis_info) > 2:
        return unit_factor(crs, 2), unit_factor(crs, 2)
    return (unit_factor(crs, 0) if crs.is_projected else 1.0), 1.0


def surface_crs(path: Path, from_file: CRS | None, given: str | None) -> tuple[CRS, str]:
    """``--surface-crs`` when given, else the file's own CRS; neither is bad input."""
    if given is not None:
        return parse_crs(given, "--surface-crs"), "--surface-crs"
    if from_file is None:
        raise BadInputError(f"--reference-surface {path}: the file names no CRS; give it with --surface-crs")
    return from_file, "file"


def import_extra(module: str) -> Any:
    """laspy or rasterio, or bad input naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise BadInputError(f"--reference-surface needs {module} (the 'surface' extra): "
                            f"{install_hint('surface')}") from None


def check_las_header(path: Path) -> None:
    """Bad input when the header's VLR count or point-data offset cannot fit the file.

    laspy reads the VLRs one by one up to the count the header gives, so a corrupt count
    (up to 2^32) makes it spin instead of failing: these two fields are checked first.
    """
    with path.open("rb") as stream:
        head = stream.read(LAS_HEADER_FIELDS)
    if len(head) < LAS_HEADER_FIELDS or head[:4] != b"LASF":
        return  # laspy names what is wrong
    header_size, offset, n_vlrs = struct.unpack_from("<HII", head, 94)
    if offset > path.stat().st_size or n_vlrs * VLR_HEADER_BYTES > max(offset - header_size, 0):
        raise BadInputError(f"--reference-surface {path}: not a readable LAS/LAZ file (corrupt header: {n_vlrs} "
                            f"VLRs and point data at byte {offset} in a {path.stat().st_size}-byte file)")


def read_cloud(path: Path) -> tuple[Array, CRS | None]:
    """(n, 3) x, y, z of a LAS/LAZ file and its CRS (None when it names none)."""
    laspy = import_extra("laspy")
    check_las_header(path)
    try:
        las = laspy.read(str(path))
        points = np.column_stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)]).astype(np.float64)
        crs = las.header.parse_crs()
    except (laspy.errors.LaspyException, OSError, ValueError, EOFError) as exc:
        raise BadInputError(f"--reference-surface {path}: not a readable LAS/LAZ file ({describe(exc)})") from None
    return points, crs


def median_within(tree: Any, heights: Array, queries: Array, radius: float) -> Array:
    """The median height of the tree's points within ``radius`` of each query (NaN with none).

    Vectorised over the nearest :data:`NEIGHBOURS`; a query with that many inside the
    radius is redone with every point in it, so the answer is exact.
    """
    k = min(NEIGHBOURS, len(heights))
    distances, indices = tree.query(queries, k=k, distance_upper_bound=radius)
    distances, indices = distances.reshape(len(queries), k), indices.reshape(len(queries), k)
    inside = np.isfinite(distances)
    values = np.where(inside, heights[np.minimum(indices, len(heights) - 1)], np.nan)
    result = np.full(len(queries), np.nan)
    some = inside.any(axis=1)
    result[some] = np.nanmedian(values[some], axis=1)
    if k < len(heights):
        for row in np.flatnonzero(inside[:, -1]):
            result[row] = np.median(heights[tree.query_ball_point(queries[row], radius)])
    return result


def load_cloud(path: Path, given_crs: str | None, radius_m: float) -> ReferenceSurface:
    """A point cloud: the median height of its points within ``radius_m`` horizontally."""
    from scipy.spatial import cKDTree

    points, file_crs = read_cloud(path)
    crs, crs_from = surface_crs(path, file_crs, given_crs)
    if not crs.is_projected:
        raise BadInputError(f"--reference-surface {path}: a point cloud needs a projected CRS (easting, northing) "
                            f"for its horizontal radius, not {crs.name}; reproject it")
    points = points[np.all(np.isfinite(points), axis=1)]
    if not len(points):
        raise BadInputError(f"--reference-surface {path}: the cloud holds no point")
    radius = radius_m / unit_factor(crs, 0)
    z_factor = height_factors(crs)[0]

    def heights(x: Array, y: Array) -> Array:
        queries = np.column_stack([x, y])
        finite = np.all(np.isfinite(queries), axis=1)
        result = np.full(len(queries), np.nan)
        if not finite.any():
            return result
        low, high = queries[finite].min(axis=0) - radius, queries[finite].max(axis=0) + radius
        near = points[np.all((points[:, :2] >= low) & (points[:, :2] <= high), axis=1)]  # the tree holds only these
        if len(near):
            result[finite] = median_within(cKDTree(near[:, :2]), near[:, 2], queries[finite], radius) * z_factor
        return result

    return ReferenceSurface(path, "cloud", crs, crs_from, heights,
                            f"LAS/LAZ point cloud of {len(points)} points, median height within {radius_m:g} m")


def read_dem(path: Path) -> tuple[Array, Any, CRS | None]:
    """Band 1 of a GeoTIFF as float heights (NaN at nodata), its affine transform and CRS."""
    rasterio = import_extra("rasterio")
    from pyproj import CRS

    try:
        with rasterio.open(path) as source:
            band = source.read(1, masked=True).astype(np.float64)
            transform = source.transform
            crs = CRS.from_wkt(source.crs.to_wkt()) if source.crs else None
    except (rasterio.errors.RasterioError, OSError, ValueError) as exc:
        raise BadInputError(f"--reference-surface {path}: not a readable GeoTIFF ({describe(exc)})") from None
    return np.ma.filled(band, np.nan), transform, crs


def load_dem(path: Path, given_crs: str | None) -> ReferenceSurface:
    """A DEM: the bilinear height between the four cell centres around a position; nodata leaves it uncovered."""
    from scipy.ndimage import map_coordinates

    grid, transform, file_crs = read_dem(path)
    crs, crs_from = surface_crs(path, file_crs, given_crs)
    if not np.isfinite(grid).any():
        raise BadInputError(f"--reference-surface {path}: the DEM holds only nodata")
    a, b, c, d, e, f = tuple((~transform)[:6])  # world x, y to pixel col, row
    z_factor = height_factors(crs)[0]

    def heights(x: Array, y: Array) -> Array:
        col = a * np.asarray(x, float) + b * np.asarray(y, float) + c
        row = d * np.asarray(x, float) + e * np.asarray(y, float) + f
        # cell centres sit at (i + 0.5, j + 0.5) in pixel coordinates
        coordinates = np.vstack([row - 0.5, col - 0.5])
        return np.asarray(map_coordinates(grid, coordinates, order=1, mode="constant", cval=np.nan),
                          dtype=np.float64) * z_factor

    rows, cols = grid.shape
    return ReferenceSurface(path, "dem", crs, crs_from, heights,
                            f"GeoTIFF DEM of {cols} x {rows} cells, bilinear height")


def load_surface(path: Path, given_crs: str | None = None, radius_m: float = DEFAULT_RADIUS_M) -> ReferenceSurface:
    """A reference surface from a LAS/LAZ or GeoTIFF file; a missing, unknown or corrupt file is bad input."""
    if not path.is_file():
        raise BadInputError(f"--reference-surface {path}: no such file")
    suffix = path.suffix.lower()
    if suffix in CLOUD_SUFFIXES:
        return load_cloud(path, given_crs, radius_m)
    if suffix in DEM_SUFFIXES:
        return load_dem(path, given_crs)
    raise BadInputError(f"--reference-surface {path}: expected a .las, .laz, .tif or .tiff file")


@dataclass(frozen=True)
class SurfaceComparison:
    """dz (metres, delivery minus reference; NaN where no reference lies below) of every point, and its E, N."""

    dz: Array
    east_north: Array
    notes: list[str]

    @property
    def covered(self) -> NDArray[np.bool_]:
        """The points with a reference height below them."""
        return np.isfinite(self.dz)


def to_surface_crs(surface: ReferenceSurface, lat: Array, lon: Array, h: Array) -> tuple[Array, Array, Array, str]:
    """WGS84 geodetic positions to x, y and height in metres in the surface's CRS, and the pyproj pipeline used."""
    from pyproj import Transformer
    from pyproj.exceptions import ProjError

    try:
        transformer = Transformer.from_crs(WGS84_3D, surface.crs, always_xy=True)
        x, y, z = transformer.transform(np.asarray(lon, float), np.asarray(lat, float), np.asarray(h, float),
                                        errcheck=True)
    except ProjError as exc:
        raise BadInputError(f"--reference-surface {surface.path}: cannot transform the delivery's points to "
                            f"{surface.crs.name}: {describe(exc)}") from None
    return (np.asarray(x, float), np.asarray(y, float), np.asarray(z, float) * height_factors(surface.crs)[1],
            transformer.description or "")


def compare_surface(surface: ReferenceSurface, lat: Array, lon: Array, h: Array,
                    east_north: Array) -> SurfaceComparison:
    """dz of every point the surface covers; no covered point at all is bad input."""
    x, y, z, pipeline = to_surface_crs(surface, lat, lon, h)
    reference = surface.heights(x, y)
    dz = z - reference
    if not np.isfinite(dz).any():
        raise BadInputError(f"--reference-surface {surface.path}: none of the delivery's {len(z)} 3D points lies "
                            f"over the surface (is {surface.crs.name} its CRS?)")
    notes = [DATUM_NOTE]
    if "ballpark" in pipeline.lower():
        notes.append(f"reference surface: PROJ's transformation to {surface.crs.name} is a ballpark one "
                     f"({pipeline}); its heights are compared as if on the delivery's vertical datum")
    if len(surface.crs.axis_info) <= 2:
        notes.append(f"reference surface: {surface.crs.name} has no vertical axis; the delivery's ellipsoidal "
                     "heights are compared with the surface's heights as they are")
    return SurfaceComparison(dz, np.asarray(east_north, float), notes)


def nmad(values: Array) -> float:
    """1.4826 times the median absolute deviation from the median."""
    return float(NMAD_FACTOR * np.median(np.abs(values - np.median(values))))


def map_sample(east_north: Array, dz: Array) -> list[list[float]]:
    """Evenly spaced (E, N, dz) rows, at most :data:`MAP_POINTS`, for the report's map."""
    n = len(dz)
    index = np.unique(np.linspace(0, n - 1, min(n, MAP_POINTS)).round().astype(int))
    return np.column_stack([east_north[index, :2], dz[index]]).round(4).tolist()


def surface_summary(surface: ReferenceSurface, comparison: SurfaceComparison, compared_as: str) -> dict[str, Any]:
    """The ``surface_*`` summary keys and ``survey_surface`` (dz as vertical residuals)."""
    covered = comparison.covered
    dz = comparison.dz[covered]
    vertical = np.column_stack([np.zeros_like(dz), np.zeros_like(dz), dz])
    return {
        "surface_file": str(surface.path),
        "surface_kind": surface.kind,
        "surface_description": surface.description,
        "surface_crs": surface.crs.to_string(),
        "surface_crs_from": surface.crs_from,
        "surface_compared_as": compared_as,
        "surface_n": len(dz),
        "surface_n_uncovered": int((~covered).sum()),
        "surface_dz_median_m": float(np.median(dz)),
        "surface_dz_rmse_m": rms(dz),
        "surface_dz_nmad_m": nmad(dz),
        "surface_dz_p5_m": float(np.percentile(dz, 5)),
        "surface_dz_p95_m": float(np.percentile(dz, 95)),
        "survey_surface": survey_statistics(vertical, None, "3D points against the reference surface (dz only)"
                                            ).to_dict(),
        "surface_map": map_sample(comparison.east_north[covered], dz),
    }


def evaluate_surface(path: Path, given_crs: str | None, radius_m: float, enu: Array, frame: LocalFrame,
                     compared_as: str) -> tuple[dict[str, Any], list[str]]:
    """The surface summary and notes for 3D points at (n, 3) ENU metres of ``frame``."""
    surface = load_surface(path, given_crs, radius_m)
    lat, lon, h = frame.geodetic(enu)
    comparison = compare_surface(surface, lat, lon, h, enu)
    return surface_summary(surface, comparison, compared_as), comparison.notes
