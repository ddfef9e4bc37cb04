#!/usr/bin/env python3
"""Elevation at surveyed points: what reading the products costs (SPEC "Speed and memory").

    python benchmarks/bench_elevation.py [--section laz ply geotiff interpolation] [--points 20000000] [--rounds 3]

Each section is one function, run by ``main`` in turn; the files are generated once into
``benchmarks/.cache`` (gitignored; a 20-million-point LAZ takes a few minutes to write) and
read from a warm file cache. Timed rounds alternate the reader and its baseline, and the
ratio is each round's, the median over the rounds (the machine is shared):

- ``laz``: :func:`read_cloud_near` of a 20-million-point LAZ (UTM 17N, 50 points per m^2,
  point format 3 as PDAL writes for ODM) for 1000 checkpoints at a 3 m radius, against
  laspy's own chunked read of the same file (every chunk decompressed, nothing kept).
  Target: at most 1.3x, and under 300 MB of peak memory above the start (in a fresh
  subprocess, the peak RSS, VmHWM reset just before the read, minus the RSS then).
- ``ply``: :func:`read_cloud_near` of a float32 PLY of as many points (COLMAP's fused.ply
  layout: x, y, z, normals, colours) against ``numpy.fromfile`` of its vertex block.
  Target: at most 1.3x.
- ``geotiff``: :func:`read_grid_near` of a 20,000 x 20,000 float32 DSM (tiled, deflate,
  as ODM writes it) for 100 checkpoints at a 1 m radius. Target: within 1 s and 100 MB.
- ``interpolation`` (``bench_elevation_interp.py``): 1000 checkpoints on a cloud of 50 points
  per m^2, once read: the TIN heights against the floor of one k-d tree query and one
  64-point Delaunay per checkpoint, measured in the same run. Target: at most 1.5x.

The script prints the figures and ratios and exits 1 when a target is missed or cannot run.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from bench_elevation_interp import bench_interpolation

from colmap_holdout.io.products import read_cloud_near, read_grid_near

CACHE = Path(__file__).resolve().parent / ".cache"
REPO = Path(__file__).resolve().parent.parent
CRS = "EPSG:32617"
EAST, NORTH = 500_000.0, 4_500_000.0
DENSITY = 50.0  # points per m^2
CHECKPOINTS = 1000
CLOUD_RADIUS_M = 3.0
GRID_CHECKPOINTS = 100
GRID_SIDE = 20_000
GRID_CELL_M = 0.05
GRID_RADIUS_M = 1.0
TARGET_RATIO = 1.3
TARGET_LAZ_MB = 300.0
TARGET_GRID_S = 1.0
TARGET_GRID_MB = 100.0
WRITE_CHUNK = 1_000_000


def terrain(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A smooth synthetic ground (metres), relative to the square's south-west corner."""
    return 200.0 + 0.02 * x - 0.01 * y + 2.0 * np.sin(x / 40.0) * np.cos(y / 55.0)


def side_m(points: int) -> float:
    return math.sqrt(points / DENSITY)


def strip_points(points: int, seed: int) -> Any:
    """The cloud in chunks of (x, y, z, class) in strips south to north, like a flight's or a tiler's order."""
    rng = np.random.default_rng(seed)
    side = side_m(points)
    strips = max(1, points // WRITE_CHUNK)
    for strip in range(strips):
        n = points // strips + (1 if strip < points % strips else 0)
        x = rng.uniform(0.0, side, n)
        y = rng.uniform(strip * side / strips, (strip + 1) * side / strips, n)
        z = terrain(x, y) + rng.normal(0.0, 0.02, n)
        yield EAST + x, NORTH + y, z, np.where(rng.random(n) < 0.6, 2, 1).astype(np.uint8)


def make_laz(points: int) -> Path:
    """A LAZ of ``points`` points (1 cm scale, point format 3, CRS as WKT), written once in chunks."""
    import laspy
    from pyproj import CRS as ProjCRS

    path = CACHE / f"cloud_{points}.laz"
    if path.is_file():
        return path
    CACHE.mkdir(exist_ok=True)
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.01, 0.01, 0.01])
    header.offsets = np.array([EAST, NORTH, 0.0])
    header.add_crs(ProjCRS.from_user_input(CRS))
    partial = path.with_suffix(".partial.laz")
    with laspy.open(str(partial), mode="w", header=header) as writer:
        for x, y, z, classes in strip_points(points, 0):
            record = laspy.ScaleAwarePointRecord.zeros(len(x), header=header)
            record.x, record.y, record.z = x, y, z
            record.classification = classes
            writer.write_points(record)
    partial.rename(path)
    return path


def make_ply(points: int) -> Path:
    """A float32 PLY in COLMAP's fused.ply layout, in UTM coordinates (its float32 steps: 0.5 m in northing)."""
    import plyfile

    path = CACHE / f"cloud_{points}.ply"
    if path.is_file():
        return path
    CACHE.mkdir(exist_ok=True)
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
                      ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    vertices = np.zeros(points, dtype)
    start = 0
    for x, y, z, _ in strip_points(points, 1):
        block = vertices[start:start + len(x)]
        block["x"], block["y"], block["z"], block["nz"] = x, y, z, 1.0
        start += len(x)
    rng = np.random.default_rng(2)
    vertices[:] = vertices[rng.permutation(points)]  # fused.ply is in image order: take none for granted
    partial = path.with_suffix(".partial.ply")
    plyfile.PlyData([plyfile.PlyElement.describe(vertices, "vertex")]).write(str(partial))
    partial.rename(path)
    return path


def make_dsm(side: int) -> Path:
    """A ``side`` x ``side`` float32 GeoTIFF (256 x 256 tiles, deflate, nodata -9999), written by tile rows."""
    import rasterio
    from rasterio.transform import Affine
    from rasterio.windows import Window

    path = CACHE / f"dsm_{side}.tif"
    if path.is_file():
        return path
    CACHE.mkdir(exist_ok=True)
    profile = {"driver": "GTiff", "width": side, "height": side, "count": 1, "dtype": "float32", "crs": CRS,
               "transform": Affine(GRID_CELL_M, 0.0, EAST, 0.0, -GRID_CELL_M, NORTH + side * GRID_CELL_M),
               "nodata": -9999.0, "tiled": True, "blockxsize": 256, "blockysize": 256, "compress": "deflate",
               "predictor": 3, "BIGTIFF": "YES"}
    partial = path.with_suffix(".partial.tif")
    rng = np.random.default_rng(3)
    with rasterio.open(partial, "w", **profile) as target:
        for row in range(0, side, 256):
            rows = min(256, side - row)
            x = (np.arange(side) + 0.5) * GRID_CELL_M
            y = (side - row - np.arange(rows)[:, None] - 0.5) * GRID_CELL_M
            band = (terrain(x[None, :], y) + rng.normal(0.0, 0.01, (rows, side))).astype(np.float32)
            target.write(band, 1, window=Window(0, row, side, rows))
    partial.rename(path)
    return path


def checkpoints(n: int, side: float, seed: int) -> np.ndarray:
    """``n`` checkpoints spread over the square, 10 m inside its edges."""
    rng = np.random.default_rng(seed)
    return np.column_stack([EAST + rng.uniform(10.0, side - 10.0, n), NORTH + rng.uniform(10.0, side - 10.0, n)])


def rounds(first: Callable[[], Any], second: Callable[[], Any], count: int) -> list[tuple[float, ...]]:
    """Per round, the wall and CPU times (s) of ``first`` then ``second``, alternating (after one warm-up each)."""
    first()
    second()
    times = []
    for _ in range(count):
        row: list[float] = []
        for function in (first, second):
            wall, cpu = time.perf_counter(), time.process_time()
            function()
            row += [time.perf_counter() - wall, time.process_time() - cpu]
        times.append(tuple(row))
    return times


def ratio_report(label: str, times: list[tuple[float, ...]], target: float) -> bool:
    """Print the times and the median per-round wall ratio (and CPU's); True when the wall ratio meets ``target``."""
    wall = [ours / base for ours, _, base, _ in times]
    cpu = [ours / base for _, ours, _, base in times]
    ratio = float(np.median(wall))
    met = ratio <= target
    ours, base = [t[0] for t in times], [t[2] for t in times]
    print(f"  {label}: ours {min(ours):.3f} s (median {np.median(ours):.3f}), baseline {min(base):.3f} s "
          f"(median {np.median(base):.3f})")
    print(f"    wall ratio {ratio:.2f} (rounds {', '.join(f'{r:.2f}' for r in wall)}; best/best "
          f"{min(ours) / min(base):.2f}); CPU ratio {np.median(cpu):.2f}; target <= {target}: "
          f"{'met' if met else 'MISSED'}")
    return met


def peak_memory_mb(code: str) -> dict[str, float]:
    """Run ``code`` in a fresh interpreter; it prints a JSON object, to which the peak RSS above its start is added.

    ``code`` calls ``reset()`` before the measured part: it notes the RSS and resets the
    peak (``/proc/self/clear_refs``), so the peak (VmHWM) afterwards is the measured part's.
    """
    script = ("import json, sys\n"
              "def status(key):\n"
              "    with open('/proc/self/status') as f:\n"
              "        return next(int(line.split()[1]) * 1024 for line in f if line.startswith(key + ':'))\n"
              "def reset():\n"
              "    global start\n"
              "    with open('/proc/self/clear_refs', 'w') as f:\n"
              "        f.write('5')\n"
              "    start = status('VmRSS')\n"
              + code +
              "\nresult['peak_above_start_mb'] = (status('VmHWM') - start) / 1e6\n"
              "print(json.dumps(result))\n")
    answer = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=REPO, check=False)
    if answer.returncode:
        raise RuntimeError(f"memory probe failed: {answer.stderr.strip()[-500:]}")
    return dict(json.loads(answer.stdout.strip().splitlines()[-1]))


def laspy_chunked_read(path: Path) -> int:
    """laspy's own chunked read of the whole file: every chunk decompressed, nothing kept."""
    import laspy

    from colmap_holdout.io.products.las import CHUNK_POINTS

    count = 0
    with laspy.open(str(path)) as reader:
        for chunk in reader.chunk_iterator(CHUNK_POINTS):
            count += len(chunk)
    return count


def bench_laz(points: int, count: int) -> bool:
    """The LAZ section: ratio to laspy's chunked read, and peak memory above the start."""
    start = time.perf_counter()
    path = make_laz(points)
    print(f"laz: {path.name}, {path.stat().st_size / 1e6:.0f} MB ({time.perf_counter() - start:.1f} s to make or "
          f"find); {CHECKPOINTS} checkpoints, radius {CLOUD_RADIUS_M:g} m")
    queries = checkpoints(CHECKPOINTS, side_m(points), 10)
    kept = read_cloud_near(path, queries, CLOUD_RADIUS_M)
    print(f"  kept {len(kept.xyz)} of {kept.n_total} points; resolution {kept.resolution} m")
    times = rounds(lambda: read_cloud_near(path, queries, CLOUD_RADIUS_M), lambda: laspy_chunked_read(path), count)
    met = ratio_report("read_cloud_near / laspy chunked read", times, TARGET_RATIO)
    memory = peak_memory_mb(
        "import numpy as np\n"
        "from pathlib import Path\n"
        f"sys.path.insert(0, {str(REPO)!r})\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})\n"
        "from bench_elevation import checkpoints, side_m, CHECKPOINTS, CLOUD_RADIUS_M\n"
        "from colmap_holdout.io.products import read_cloud_near\n"
        "import laspy, lazrs, scipy.spatial, pyproj\n"
        f"queries = checkpoints(CHECKPOINTS, side_m({points}), 10)\n"
        "reset()\n"
        f"kept = read_cloud_near(Path({str(path)!r}), queries, CLOUD_RADIUS_M)\n"
        "result = {'kept': len(kept.xyz)}\n")
    ok = memory["peak_above_start_mb"] < TARGET_LAZ_MB
    print(f"  peak memory above the start: {memory['peak_above_start_mb']:.0f} MB (kept {memory['kept']:.0f} "
          f"points); target < {TARGET_LAZ_MB:g} MB: {'met' if ok else 'MISSED'}")
    return met and ok


def vertex_block(path: Path) -> tuple[np.dtype[Any], int, int]:
    """The vertex dtype, count and byte offset of a binary PLY whose only element is its vertices."""
    import plyfile

    vertices = plyfile.PlyData.read(str(path), mmap="r")["vertex"].data
    return vertices.dtype, len(vertices), path.stat().st_size - len(vertices) * vertices.dtype.itemsize


def bench_ply(points: int, count: int) -> bool:
    """The PLY section: ratio to numpy.fromfile of the vertex block."""
    start = time.perf_counter()
    path = make_ply(points)
    print(f"ply: {path.name}, {path.stat().st_size / 1e6:.0f} MB ({time.perf_counter() - start:.1f} s to make or "
          f"find); {CHECKPOINTS} checkpoints, radius {CLOUD_RADIUS_M:g} m")
    dtype, n, offset = vertex_block(path)
    queries = checkpoints(CHECKPOINTS, side_m(points), 11)
    kept = read_cloud_near(path, queries, CLOUD_RADIUS_M)
    print(f"  kept {len(kept.xyz)} of {kept.n_total} points; {kept.stored_dtype}, resolution {kept.resolution} m")
    times = rounds(lambda: read_cloud_near(path, queries, CLOUD_RADIUS_M),
                   lambda: np.fromfile(path, dtype=dtype, count=n, offset=offset), count)
    return ratio_report("read_cloud_near / numpy.fromfile of the vertex block", times, TARGET_RATIO)


def bench_geotiff(count: int) -> bool:
    """The GeoTIFF section: 100 checkpoints on a 20,000 x 20,000 float32 DSM, time and memory."""
    start = time.perf_counter()
    path = make_dsm(GRID_SIDE)
    print(f"geotiff: {path.name}, {path.stat().st_size / 1e6:.0f} MB ({time.perf_counter() - start:.1f} s to make "
          f"or find); {GRID_CHECKPOINTS} checkpoints, radius {GRID_RADIUS_M:g} m")
    side = GRID_SIDE * GRID_CELL_M
    memory = peak_memory_mb(
        "import time\n"
        "from pathlib import Path\n"
        f"sys.path.insert(0, {str(REPO)!r})\n"
        f"sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})\n"
        "from bench_elevation import checkpoints, GRID_CHECKPOINTS, GRID_RADIUS_M\n"
        "from colmap_holdout.io.products import read_grid_near\n"
        "import rasterio, pyproj\n"
        f"queries = checkpoints(GRID_CHECKPOINTS, {side!r}, 12)\n"
        "reset()\n"
        "began = time.perf_counter()\n"
        f"grid = read_grid_near(Path({str(path)!r}), queries, GRID_RADIUS_M)\n"
        "result = {'seconds': time.perf_counter() - began, 'windows': sum(w is not None for w in grid.windows)}\n")
    queries = checkpoints(GRID_CHECKPOINTS, side, 12)
    times = []
    for _ in range(count):
        began = time.perf_counter()
        read_grid_near(path, queries, GRID_RADIUS_M)
        times.append(time.perf_counter() - began)
    seconds = float(np.median(times))
    ok_time = memory["seconds"] < TARGET_GRID_S and seconds < TARGET_GRID_S
    ok_memory = memory["peak_above_start_mb"] < TARGET_GRID_MB
    print(f"  fresh process: {memory['seconds']:.3f} s for {memory['windows']:.0f} windows; warm: median "
          f"{seconds:.3f} s (best {min(times):.3f}); target < {TARGET_GRID_S:g} s: {'met' if ok_time else 'MISSED'}")
    print(f"  peak memory above the start: {memory['peak_above_start_mb']:.0f} MB; target < {TARGET_GRID_MB:g} MB: "
          f"{'met' if ok_memory else 'MISSED'}")
    return ok_time and ok_memory


#: The sections, in the order they run: the readers, then the heights once the points are read.
SECTIONS = ("laz", "ply", "geotiff", "interpolation")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--section", nargs="+", choices=list(SECTIONS), default=list(SECTIONS))
    parser.add_argument("--points", type=int, default=20_000_000, help="points of the LAZ and the PLY")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    sections: dict[str, Callable[[], bool]] = {
        "laz": lambda: bench_laz(args.points, args.rounds),
        "ply": lambda: bench_ply(args.points, args.rounds),
        "geotiff": lambda: bench_geotiff(args.rounds),
        "interpolation": lambda: bench_interpolation(repeats=args.rounds),
    }
    missed = []
    for name in args.section:
        try:
            if not sections[name]():
                missed.append(name)
        except (ImportError, OSError, RuntimeError) as exc:
            print(f"{name}: cannot run: {exc}")
            missed.append(name)
    print("all targets met" if not missed else f"missed or could not run: {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
