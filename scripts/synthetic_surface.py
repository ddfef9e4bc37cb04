#!/usr/bin/env python3
"""Write a synthetic reference surface (GeoTIFF DEM, LAS or LAZ) for ``--reference-surface``.

The surface is a plane ``z = height + slope_e * dx + slope_n * dy`` over a square of
``--size`` metres centred on a WGS84 position, sampled every ``--cell`` metres in a
projected CRS (x, y, z in its metres; z as given, on whatever vertical datum you mean).
The tests write their surfaces with the same functions.

    python scripts/synthetic_surface.py flat.tif --centre 46.84266,-91.99400 --height 160 --crs EPSG:32615
    python scripts/synthetic_surface.py flat.laz --centre 46.84266,-91.99400 --height 160 --crs EPSG:32615
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def write_dem(path: Path, grid: Array, west: float, north: float, cell: float, crs: str | None,
              nodata: float | None = None) -> Path:
    """A single-band float GeoTIFF; ``grid[row, col]`` has its top-left corner at (west + col, north - row) cells."""
    import rasterio
    from rasterio.transform import Affine

    profile = {"driver": "GTiff", "width": grid.shape[1], "height": grid.shape[0], "count": 1, "dtype": "float64",
               "transform": Affine(cell, 0.0, west, 0.0, -cell, north), "nodata": nodata}
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as target:
        target.write(grid.astype(np.float64), 1)
    return path


def write_cloud(path: Path, xyz: Array, crs: str | None) -> Path:
    """A LAS 1.4 file (LAZ when the name ends .laz) at millimetre resolution, with the CRS as WKT when given."""
    import laspy
    from pyproj import CRS

    header = laspy.LasHeader(point_format=6, version="1.4")
    header.offsets = xyz.min(axis=0)
    header.scales = np.array([0.001, 0.001, 0.001])
    if crs is not None:
        header.add_crs(CRS.from_user_input(crs))
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.write(str(path))
    return path


def plane_grid(centre_x: float, centre_y: float, size: float, cell: float, height: float, slope_e: float = 0.0,
               slope_n: float = 0.0) -> tuple[Array, Array, Array]:
    """Cell-centre x, y (1D) and the plane's heights on them (rows from north to south)."""
    half = size / 2
    xs = np.arange(centre_x - half + cell / 2, centre_x + half, cell)
    ys = np.arange(centre_y + half - cell / 2, centre_y - half, -cell)
    ex, ny = np.meshgrid(xs - centre_x, ys - centre_y)
    return xs, ys, height + slope_e * ex + slope_n * ny


def write_plane(path: Path, centre_x: float, centre_y: float, size: float, cell: float, height: float,
                crs: str | None, slope_e: float = 0.0, slope_n: float = 0.0) -> Path:
    """The plane as a DEM (.tif/.tiff) or as a cloud of its cell centres (.las/.laz)."""
    xs, ys, grid = plane_grid(centre_x, centre_y, size, cell, height, slope_e, slope_n)
    if path.suffix.lower() in (".tif", ".tiff"):
        return write_dem(path, grid, float(xs[0] - cell / 2), float(ys[0] + cell / 2), cell, crs)
    gx, gy = np.meshgrid(xs, ys)
    return write_cloud(path, np.column_stack([gx.ravel(), gy.ravel(), grid.ravel()]), crs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("output", type=Path, help=".tif, .tiff, .las or .laz")
    parser.add_argument("--centre", required=True, help="LAT,LON (WGS84) of the square's centre")
    parser.add_argument("--crs", required=True, help="a projected CRS in metres, e.g. EPSG:32615")
    parser.add_argument("--height", type=float, required=True, help="the plane's height at the centre (m)")
    parser.add_argument("--size", type=float, default=400.0, help="side of the square (m)")
    parser.add_argument("--cell", type=float, default=1.0, help="cell size / point spacing (m)")
    parser.add_argument("--slope", default="0,0", help="SLOPE_E,SLOPE_N (m per m)")
    args = parser.parse_args()
    from pyproj import Transformer

    lat, lon = (float(v) for v in args.centre.split(","))
    slope_e, slope_n = (float(v) for v in args.slope.split(","))
    x, y = Transformer.from_crs("EPSG:4326", args.crs, always_xy=True).transform(lon, lat)
    write_plane(args.output, x, y, args.size, args.cell, args.height, args.crs, slope_e, slope_n)
    print(f"wrote {args.output}: {args.size:g} m square at {args.cell:g} m in {args.crs}")
    print(f"  height {args.height:g} m at its centre ({x:.3f}, {y:.3f})")


if __name__ == "__main__":
    main()
