"""Writers of exact synthetic products for the tests: LAS/LAZ (laspy), PLY (plyfile), GeoTIFF (rasterio), EPT.

Each writes what it is given and nothing else, so a test can compare a reader's answer
with a direct computation on the same arrays. The EPT is a real Entwine Point Tiles
layout (ept.json, ept-hierarchy/ with one subtree file, ept-data/ LAZ tiles): each point
sits in exactly one node, the node of its depth whose cube holds it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
UTM_17N = "EPSG:32617"


def write_las(path: Path, xyz: Array, crs: str | None = UTM_17N, classification: NDArray[np.integer] | None = None,
              scale: float = 0.001, point_format: int = 3) -> Path:
    """A LAS file (LAZ when the name ends .laz) of ``xyz`` at ``scale``, its CRS as WKT when given."""
    import laspy
    from pyproj import CRS

    header = laspy.LasHeader(point_format=point_format, version="1.4" if point_format >= 6 else "1.2")
    header.scales = np.array([scale, scale, scale])
    header.offsets = np.floor(xyz.min(axis=0))
    if crs is not None:
        header.add_crs(CRS.from_user_input(crs))
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    if classification is not None:
        las.classification = classification
    las.write(str(path))
    return path


def write_ply(path: Path, xyz: Array, dtype: str = "f4", classification: NDArray[np.integer] | None = None,
              text: bool = False) -> Path:
    """A PLY of vertices x, y, z (float32 ``f4`` or float64 ``f8``), normals and colours as COLMAP writes them."""
    import plyfile

    fields = [("x", dtype), ("y", dtype), ("z", dtype), ("nx", "f4"), ("ny", "f4"), ("nz", "f4"),
              ("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if classification is not None:
        fields.append(("classification", "u1"))
    vertices = np.zeros(len(xyz), dtype=fields)
    vertices["x"], vertices["y"], vertices["z"], vertices["nz"] = xyz[:, 0], xyz[:, 1], xyz[:, 2], 1.0
    if classification is not None:
        vertices["classification"] = classification
    plyfile.PlyData([plyfile.PlyElement.describe(vertices, "vertex")], text=text).write(str(path))
    return path


def write_geotiff(path: Path, grid: NDArray[np.floating], west: float, north: float, cell: float,
                  crs: str | None = UTM_17N, nodata: float | None = -9999.0, tiled: bool = False) -> Path:
    """A single-band float32 GeoTIFF; ``grid[row, col]``'s top-left corner at (west + col, north - row) cells."""
    import rasterio
    from rasterio.transform import Affine

    profile = {"driver": "GTiff", "width": grid.shape[1], "height": grid.shape[0], "count": 1, "dtype": "float32",
               "transform": Affine(cell, 0.0, west, 0.0, -cell, north), "nodata": nodata}
    if tiled:
        profile.update(tiled=True, blockxsize=16, blockysize=16, compress="deflate")
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as target:
        target.write(grid.astype(np.float32), 1)
    return path


def node_of(xyz: Array, cube: list[float], depth: int) -> NDArray[np.int64]:
    """(n, 3) X, Y, Z indices of the depth-``depth`` node whose cube holds each point."""
    low, size = np.array(cube[:3]), (cube[3] - cube[0]) / 2 ** depth
    return np.clip(np.floor((xyz - low) / size).astype(np.int64), 0, 2 ** depth - 1)


def write_ept(folder: Path, xyz: Array, classification: NDArray[np.integer], crs: str = UTM_17N,
              depths: int = 3, scale: float = 0.001) -> dict[str, int]:
    """An Entwine Point Tiles folder of ``xyz``: point i in a node of depth ``i % depths``.

    The depth-1 node ``1-0-0-0`` (when it has points) keeps its subtree in its own
    hierarchy file (count -1 in the root's). Returns the hierarchy (node -> count).
    """
    import laspy
    from pyproj import CRS

    low, high = xyz.min(axis=0), xyz.max(axis=0)
    side = float((high - low).max()) + 1.0
    cube = [float(low[0]) - 0.5, float(low[1]) - 0.5, float(low[2]) - 0.5,
            float(low[0]) - 0.5 + side, float(low[1]) - 0.5 + side, float(low[2]) - 0.5 + side]
    offset = [round((cube[i] + cube[i + 3]) / 2, 3) for i in range(3)]
    depth = np.arange(len(xyz)) % depths
    keys = np.empty(len(xyz), dtype=object)
    for d in range(depths):
        mine = depth == d
        index = node_of(xyz[mine], cube, d)
        keys[mine] = [f"{d}-{x}-{y}-{z}" for x, y, z in index]
    (folder / "ept-data").mkdir(parents=True)
    (folder / "ept-hierarchy").mkdir()
    hierarchy: dict[str, int] = {}
    for key in sorted(set(keys)):
        mine = keys == key
        header = laspy.LasHeader(point_format=6, version="1.4")
        header.scales, header.offsets = np.array([scale] * 3), np.array(offset)
        las = laspy.LasData(header)
        las.x, las.y, las.z = xyz[mine, 0], xyz[mine, 1], xyz[mine, 2]
        las.classification = classification[mine]
        las.write(str(folder / "ept-data" / f"{key}.laz"))
        hierarchy[key] = int(mine.sum())
    for key in hierarchy:  # every node's parent has points (as Entwine fills from the root down)
        d, x, y, z = (int(v) for v in key.split("-"))
        assert d == 0 or f"{d - 1}-{x // 2}-{y // 2}-{z // 2}" in hierarchy, key
    subtree = {k: v for k, v in hierarchy.items() if k == "1-0-0-0" or (k.startswith("2-") and all(
        int(v_) // 2 == 0 for v_ in k.split("-")[1:]))}
    root = {k: v for k, v in hierarchy.items() if k not in subtree}
    if "1-0-0-0" in subtree:
        root["1-0-0-0"] = -1
        (folder / "ept-hierarchy" / "1-0-0-0.json").write_text(json.dumps(subtree))
    else:
        root.update(subtree)
    (folder / "ept-hierarchy" / "0-0-0-0.json").write_text(json.dumps(root))
    wkt = CRS.from_user_input(crs).to_wkt()
    metadata = {
        "bounds": cube, "boundsConforming": [*low.tolist(), *high.tolist()], "dataType": "laszip",
        "hierarchyType": "json", "points": len(xyz), "span": 128, "version": "1.1.0",
        "schema": [{"name": axis, "type": "signed", "size": 4, "scale": scale, "offset": offset[i]}
                   for i, axis in enumerate("XYZ")] + [{"name": "Classification", "type": "unsigned", "size": 1}],
        "srs": {"authority": "EPSG", "horizontal": crs.split(":")[1], "wkt": wkt},
    }
    (folder / "ept.json").write_text(json.dumps(metadata))
    return hierarchy
