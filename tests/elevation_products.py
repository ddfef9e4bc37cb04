"""Delivered products of the real bundled sample for the elevation tests: its 3D points as LAZ, PLY, EPT and a DSM.

The sample's 3D points are mapped through align's GNSS similarity into WGS84 and then UTM
15N (ellipsoidal heights), as a dense cloud of a georeferenced delivery would hold them;
the DSM is their linear interpolation (scipy) on a 0.25 m grid, nodata outside their hull.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pycolmap
from georeferenced import UTM, Sample
from pyproj import CRS, Transformer

from colmap_holdout.sample import sample_workspace

sys.path.insert(0, str(Path(__file__).resolve().parent / "io"))
import product_files  # noqa: E402

#: The DSM's cell size in metres.
DSM_CELL_M = 0.25


def sample_points_utm(sample: Sample) -> np.ndarray:
    """(n, 3) UTM 15N easting, northing, ellipsoidal height of the sample's 3D points."""
    reconstruction = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    xyz = np.array([p.xyz for p in reconstruction.points3D.values()], dtype=np.float64)
    lat, lon, h = sample.frame.geodetic(sample.similarity.apply(xyz))
    e, n, z = Transformer.from_crs("EPSG:4979", UTM, always_xy=True).transform(lon, lat, h)
    return np.column_stack([e, n, z])


def write_laz(path: Path, xyz: np.ndarray, crs: str | None = UTM, classification: np.ndarray | None = None,
              scale: float = 0.001) -> Path:
    """A LAS 1.4 (LAZ by the suffix) of the points, with the CRS's WKT when given (``tests/io/product_files.py``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return product_files.write_las(path, xyz, crs, classification, scale, point_format=6)


def write_ply(path: Path, xyz: np.ndarray, dtype: str = "f4") -> Path:
    """A binary PLY of the points as COLMAP's fused.ply holds them (float32 by default, normals and colours)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return product_files.write_ply(path, xyz, dtype)


def write_dsm(path: Path, xyz: np.ndarray, crs: str = UTM, cell: float = DSM_CELL_M) -> Path:
    """A float32 GeoTIFF DSM: the points' linear interpolation at the cell centres, nodata -9999 outside."""
    import rasterio
    from rasterio.transform import from_origin
    from scipy.interpolate import griddata

    west, south = xyz[:, :2].min(axis=0) - cell
    east, north = xyz[:, :2].max(axis=0) + cell
    cols, rows = int(np.ceil((east - west) / cell)), int(np.ceil((north - south) / cell))
    centres_e = west + (np.arange(cols) + 0.5) * cell
    centres_n = north - (np.arange(rows) + 0.5) * cell
    grid_e, grid_n = np.meshgrid(centres_e, centres_n)
    heights = griddata(xyz[:, :2], xyz[:, 2], (grid_e, grid_n), method="linear")
    heights = np.where(np.isfinite(heights), heights, -9999.0).astype(np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    with rasterio.open(path, "w", driver="GTiff", width=cols, height=rows, count=1, dtype="float32",
                       crs=crs, transform=from_origin(west, north, cell, cell), nodata=-9999.0) as dsm:
        dsm.write(heights, 1)
    return path


def write_ept(folder: Path, xyz: np.ndarray, crs: str = UTM) -> Path:
    """Entwine Point Tiles with one node (0-0-0-0) holding every point: ``folder/ept.json`` and its tiles."""
    low, high = xyz.min(axis=0), xyz.max(axis=0)
    centre, half = (low + high) / 2, float((high - low).max()) / 2 + 1.0
    write_laz(folder / "ept-data" / "0-0-0-0.laz", xyz, crs)
    (folder / "ept-hierarchy").mkdir(parents=True, exist_ok=True)
    (folder / "ept-hierarchy" / "0-0-0-0.json").write_text(json.dumps({"0-0-0-0": len(xyz)}))
    metadata = {
        "bounds": [*(centre - half).tolist(), *(centre + half).tolist()],
        "boundsConforming": [*low.tolist(), *high.tolist()], "dataType": "laszip", "hierarchyType": "json",
        "points": len(xyz), "span": 128, "version": "1.0.0",
        "schema": [{"name": axis, "type": "signed", "size": 4, "scale": 0.001, "offset": float(centre[i])}
                   for i, axis in enumerate("XYZ")],
        "srs": {"authority": "EPSG", "horizontal": crs.split(":")[1], "wkt": CRS.from_user_input(crs).to_wkt()}}
    (folder / "ept.json").write_text(json.dumps(metadata))
    return folder / "ept.json"
