#!/usr/bin/env python3
"""What ``--reference-surface`` costs: reading the surface and the dz of every 3D point, LAZ against GeoTIFF.

    python benchmarks/bench_surface.py [--cloud-points 1000000] [--queries 20000 100000] [--repeats 3]

A square ground of sloping terrain in UTM 15N (the sample's zone), written once as a LAZ
cloud (``--cloud-points``, 0.001 m scale) and as a GeoTIFF DEM at the same spacing, with
the scripts/synthetic_surface.py writers. Timed, best of N:

- ``load``: :func:`load_surface` (the file read; a cloud's KD-tree is built at lookup);
- ``dz``: :func:`compare_surface` for ``--queries`` random points over the surface
  (the pyproj transform, the cloud's crop and KD-tree or the DEM's bilinear lookup).

Target: a 1,000,000-point LAZ and 100,000 points of a delivery within 10 s in all.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pyproj import Transformer

from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.points.surface import compare_surface, load_surface

CRS = "EPSG:32615"
CENTRE = (46.84266, -91.99400)
SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "synthetic_surface.py"


def writers() -> Any:
    spec = importlib.util.spec_from_file_location("synthetic_surface", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def best(function: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cloud-points", type=int, default=1_000_000)
    parser.add_argument("--queries", type=int, nargs="+", default=[20_000, 100_000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    script = writers()
    side = int(math.sqrt(args.cloud_points))
    cell, size = 0.5, side * 0.5
    x0, y0 = Transformer.from_crs("EPSG:4326", CRS, always_xy=True).transform(CENTRE[1], CENTRE[0])
    frame = LocalFrame(CENTRE[0], CENTRE[1], 150.0)
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        paths = {kind: script.write_plane(folder / f"ground.{kind}", x0, y0, size, cell, 150.0, CRS, 0.02, -0.01)
                 for kind in ("laz", "tif")}
        print(f"surface: {side} x {side} = {side * side} points at {cell} m ({size:g} m square); "
              f"LAZ {paths['laz'].stat().st_size / 1e6:.2f} MB, GeoTIFF {paths['tif'].stat().st_size / 1e6:.2f} MB")
        print(f"{'surface':>8} {'load s':>8} " + " ".join(f"{f'dz {n} s':>12}" for n in args.queries)
              + f" {'total s':>9}")
        for kind, path in paths.items():
            load = best(lambda path=path: load_surface(path), args.repeats)
            surface = load_surface(path)
            cells = []
            for n in args.queries:
                enu = np.column_stack([rng.uniform(-size / 2.2, size / 2.2, (n, 2)), rng.normal(0.0, 1.0, n)])
                lat, lon, h = frame.geodetic(enu)
                cells.append(best(lambda lat=lat, lon=lon, h=h, enu=enu, surface=surface:
                                  compare_surface(surface, lat, lon, h, enu), args.repeats))
            print(f"{kind:>8} {load:8.2f} " + " ".join(f"{t:12.2f}" for t in cells) + f" {load + cells[-1]:9.2f}")


if __name__ == "__main__":
    main()
