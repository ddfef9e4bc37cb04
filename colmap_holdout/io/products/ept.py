"""Entwine Point Tiles (a WebODM "all assets" download's ``entwine_pointcloud/``), read tile by tile.

``ept.json`` gives the octree's cube (``bounds``), the data's extent (``boundsConforming``),
the point count, the schema (X, Y, Z scales) and the ``srs``; ``ept-hierarchy/D-X-Y-Z.json``
maps each node to its point count (-1: its subtree is in its own file), and
``ept-data/D-X-Y-Z.laz`` holds the node's points. A node at depth D is its parent's cube
halved (X -> 2X or 2X + 1, and so on); each point sits in exactly one node. Only the nodes
whose cube comes within the radius of a query are read (their children lie inside them),
each as a LAZ file through the LAS reader.
"""

from __future__ import annotations

import gzip
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.io.products.cloud import CloudHeader, CloudPoints, stack_classes, stack_points
from colmap_holdout.io.products.find import EPT_FILE
from colmap_holdout.io.products.las import las_chunks_near, open_las
from colmap_holdout.io.products.near import NearQueries, near_queries

Array = NDArray[np.float64]
STORED_DTYPE = "int32-scaled"
Key = tuple[int, int, int, int]
ROOT: Key = (0, 0, 0, 0)


def ept_file(path: Path) -> Path:
    """The ``ept.json`` of a path that is the file itself or the folder holding it."""
    path = Path(path)
    return path / EPT_FILE if path.is_dir() else path


def malformed(path: Path, what: str, reason: str) -> BadInputError:
    return BadInputError(f"{what} {path}: not a readable Entwine Point Tiles ept.json ({reason})")


def numbers(metadata: dict[str, Any], key: str, count: int, path: Path, what: str) -> list[float]:
    """``metadata[key]`` as ``count`` finite numbers, else bad input."""
    value = metadata.get(key)
    if not isinstance(value, list) or len(value) != count or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value):
        raise malformed(path, what, f"'{key}' is not a list of {count} numbers")
    return [float(v) for v in value]


def load_metadata(path: Path, what: str) -> dict[str, Any]:
    """``ept.json`` checked for what this reader needs: bounds, points, schema, a laszip dataType, a hierarchyType."""
    if not path.is_file():
        raise BadInputError(f"{what} {path}: no such file")
    try:
        metadata = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise malformed(path, what, describe(exc)) from None
    if not isinstance(metadata, dict):
        raise malformed(path, what, "not a JSON object")
    cube = numbers(metadata, "bounds", 6, path, what)
    if not all(cube[i] < cube[i + 3] for i in range(3)):
        raise malformed(path, what, "'bounds' is not [xmin, ymin, zmin, xmax, ymax, zmax]")
    if "boundsConforming" in metadata:
        numbers(metadata, "boundsConforming", 6, path, what)
    points = metadata.get("points")
    if not isinstance(points, int) or isinstance(points, bool) or points < 0:
        raise malformed(path, what, "'points' is not a count")
    if metadata.get("dataType") != "laszip":
        raise malformed(path, what, f"dataType {metadata.get('dataType')!r}: only 'laszip' tiles are read")
    if metadata.get("hierarchyType", "json") not in ("json", "gzip"):
        raise malformed(path, what, f"hierarchyType {metadata.get('hierarchyType')!r} is not 'json' or 'gzip'")
    schema = metadata.get("schema")
    if not isinstance(schema, list) or not all(isinstance(d, dict) for d in schema):
        raise malformed(path, what, "'schema' is not a list of dimensions")
    names = {d.get("name") for d in schema}
    if not {"X", "Y", "Z"} <= names:
        raise malformed(path, what, "the schema has no X, Y and Z")
    srs = metadata.get("srs", {})
    if not isinstance(srs, dict):
        raise malformed(path, what, "'srs' is not an object")
    return metadata


def ept_crs(metadata: dict[str, Any], path: Path, what: str) -> Any:
    """The CRS of ``srs``: its WKT, else authority:horizontal (with the vertical code, a compound CRS); None without."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    srs = metadata.get("srs") or {}
    try:
        if srs.get("wkt"):
            return CRS.from_wkt(srs["wkt"])
        if srs.get("authority") and srs.get("horizontal"):
            horizontal = f"{srs['authority']}:{srs['horizontal']}"
            if srs.get("vertical"):
                return CRS.from_user_input(f"{horizontal}+{srs['vertical']}")
            return CRS.from_user_input(horizontal)
    except (CRSError, TypeError, ValueError) as exc:
        raise malformed(path, what, f"its srs is not a CRS: {describe(exc)}") from None
    return None


def header_of(path: Path, metadata: dict[str, Any], what: str) -> CloudHeader:
    extent = metadata.get("boundsConforming", metadata["bounds"])
    scales = [float(d.get("scale", 1.0)) for d in metadata["schema"] if d.get("name") in ("X", "Y", "Z")]
    return CloudHeader(path, ept_crs(metadata, path, what), max(scales), STORED_DTYPE, int(metadata["points"]),
                       (float(extent[0]), float(extent[1]), float(extent[3]), float(extent[4])))


def ept_header(path: Path, *, what: str = "product") -> CloudHeader:
    """An EPT's header from its ``ept.json``, without reading a tile."""
    path = ept_file(path)
    return header_of(path, load_metadata(path, what), what)


def node_name(key: Key) -> str:
    return "-".join(str(k) for k in key)


def parse_key(text: Any, path: Path, what: str) -> Key:
    try:
        depth, x, y, z = (int(part) for part in str(text).split("-"))
    except ValueError:
        raise malformed(path, what, f"hierarchy key {text!r} is not D-X-Y-Z") from None
    if depth < 0 or min(x, y, z) < 0 or max(x, y, z) >= 2 ** depth:
        raise malformed(path, what, f"hierarchy key {text!r} lies outside its depth")
    return depth, x, y, z


def load_hierarchy(root: Path, key: Key, gzipped: bool, what: str) -> dict[Key, int]:
    """One hierarchy file: node key -> point count (-1: a subtree in its own file)."""
    name = root / "ept-hierarchy" / (node_name(key) + (".json.gz" if gzipped else ".json"))
    if not name.is_file():
        raise BadInputError(f"{what} {root / EPT_FILE}: its hierarchy file {name.relative_to(root)} is missing")
    try:
        raw = gzip.decompress(name.read_bytes()) if gzipped else name.read_bytes()
        nodes = json.loads(raw.decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, EOFError) as exc:
        raise malformed(name, what, describe(exc)) from None
    if not isinstance(nodes, dict):
        raise malformed(name, what, "not a JSON object")
    hierarchy: dict[Key, int] = {}
    for text, count in nodes.items():
        if not isinstance(count, int) or isinstance(count, bool) or count < -1:
            raise malformed(name, what, f"node {text}: {count!r} is not a point count")
        hierarchy[parse_key(text, name, what)] = count
    return hierarchy


def node_box(cube: list[float], key: Key) -> tuple[float, float, float, float]:
    """The node's horizontal extent (xmin, ymin, xmax, ymax): the cube split 2^depth times."""
    depth, x, y, _ = key
    width, height = (cube[3] - cube[0]) / 2 ** depth, (cube[4] - cube[1]) / 2 ** depth
    return cube[0] + x * width, cube[1] + y * height, cube[0] + (x + 1) * width, cube[1] + (y + 1) * height


def children(key: Key) -> Iterator[Key]:
    depth, x, y, z = key
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                yield depth + 1, 2 * x + dx, 2 * y + dy, 2 * z + dz


def tiles_near(root: Path, metadata: dict[str, Any], near: NearQueries | None, what: str) -> list[Key]:
    """The nodes with points whose cube comes within the radius of a query (every node for None), root first."""
    cube = metadata["bounds"]
    gzipped = metadata.get("hierarchyType", "json") == "gzip"
    hierarchy = load_hierarchy(root, ROOT, gzipped, what)
    if ROOT not in hierarchy:
        raise BadInputError(f"{what} {root / EPT_FILE}: its hierarchy has no root node 0-0-0-0")
    found, stack = [], [ROOT]
    while stack:
        key = stack.pop()
        if near is not None and not near.box_is_near(*node_box(cube, key)):
            continue
        if hierarchy.get(key) == -1:
            hierarchy.update({k: v for k, v in load_hierarchy(root, key, gzipped, what).items()
                              if k != key or v != -1})
            if hierarchy.get(key, -1) == -1:
                raise BadInputError(f"{what} {root / EPT_FILE}: the hierarchy file of node {node_name(key)} "
                                    "does not give its count")
        if hierarchy.get(key, 0) > 0:
            found.append(key)
        stack.extend(child for child in children(key) if child in hierarchy)
    return sorted(found)


def read_ept_near(path: Path, queries_xy: Array | None, radius: float, *, what: str = "product") -> CloudPoints:
    """An EPT's points within ``radius`` of some query (all with ``queries_xy`` None), reading only the tiles near."""
    path = ept_file(path)
    metadata = load_metadata(path, what)
    header = header_of(path, metadata, what)
    near = None if queries_xy is None else near_queries(queries_xy, radius)
    parts, classes = [], []
    for key in tiles_near(path.parent, metadata, near, what):
        tile = path.parent / "ept-data" / f"{node_name(key)}.laz"
        if not tile.is_file():
            raise BadInputError(f"{what} {path}: its tile ept-data/{tile.name} is missing")
        with open_las(tile, what) as reader:
            for xyz, classification in las_chunks_near(reader, near):
                parts.append(xyz)
                classes.append(classification)
    return CloudPoints.of(header, stack_points(parts), stack_classes(classes))
