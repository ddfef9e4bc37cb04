#!/usr/bin/env python3
"""Reading an OpenSfM dataset against its floor, and ``score`` from OpenSfM files against COLMAP files.

    python benchmarks/bench_opensfm.py [--images 3000] [--obs-per-image 334] [--repeats 3]

The model is the synthetic strip (``synthetic_strip.py``: 3,000 images, 1M observations by
default), written once as COLMAP binary files and once as an OpenSfM dataset by the test-only
writer (``tests/io/opensfm_writer.py``) as a ``perspective`` camera with no distortion, which
reads back as SIMPLE_RADIAL (k = 0); the COLMAP copy gets that camera too. Timed in interleaved rounds, best round kept:

- ``floor``: ``json.load`` of reconstruction.json plus one vectorised numpy parse of
  tracks.csv (``np.loadtxt`` of its numeric columns, the faster of the two numpy parses tried);
- ``read``: ``load_workspace`` of the dataset (cameras, poses, the observation table in
  COLMAP pixels, exif/ positions);
- ``score colmap`` / ``score opensfm``: ``score_workspace`` on each copy, loaded beforehand
  (for COLMAP it includes decoding images.bin and points3D.bin into the tables; the OpenSfM
  tables were built while reading);
- ``load+score colmap`` / ``load+score opensfm``: the same with ``load_workspace`` (what a
  ``score`` call costs, text parsing included).

Targets: read <= 1.5x floor; score opensfm <= 1.5x score colmap (both printed with and
without the load).
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
from synthetic_strip import strip_reconstruction

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "io"))
from opensfm_writer import write_dataset  # noqa: E402

from colmap_holdout.holdout.score import ScoreParameters, score_workspace  # noqa: E402
from colmap_holdout.io.workspace import load_workspace  # noqa: E402

TARGET = 1.5


def floor_loadtxt(dataset: Path) -> Any:
    """json.load + np.loadtxt of the numeric columns of tracks.csv."""
    with (dataset / "reconstruction.json").open() as handle:
        data = json.load(handle)
    table = np.loadtxt(dataset / "tracks.csv", delimiter="\t", skiprows=1, usecols=range(1, 11))
    return data, table


def floor_split(dataset: Path) -> Any:
    """json.load + one numpy array of every field (bytes split), numeric columns converted."""
    with (dataset / "reconstruction.json").open() as handle:
        data = json.load(handle)
    body = (dataset / "tracks.csv").read_bytes().split(b"\n", 1)[1].rstrip(b"\n")
    fields = np.array(body.replace(b"\n", b"\t").split(b"\t")).reshape(-1, 11)
    return data, fields[:, 3:5].astype(np.float64)


def timed(run: Callable[[], Any]) -> float:
    """Seconds of one call, after collecting the garbage the previous part left."""
    gc.collect()
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=3000)
    parser.add_argument("--obs-per-image", type=int, default=334)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        reconstruction = strip_reconstruction(args.images, args.obs_per_image)
        camera = reconstruction.cameras[1]  # the camera the reader gives back for a k1 = k2 = 0 perspective
        camera.model, camera.params = pycolmap.CameraModelId.SIMPLE_RADIAL, [*camera.params[[0, 2, 3]], 0.0]
        (root / "colmap" / "sparse" / "0").mkdir(parents=True)
        reconstruction.write_binary(str(root / "colmap" / "sparse" / "0"))
        gnss = {reconstruction.image(i).name: (47.0 + 1e-5 * i, 8.0, 500.0) for i in reconstruction.reg_image_ids()}
        write_dataset(reconstruction, root / "dataset", gnss, projection="perspective")
        n_obs = reconstruction.compute_num_observations()
        size_mb = sum(p.stat().st_size for p in (root / "dataset").rglob("*") if p.is_file()) / 1e6
        print(f"model: {reconstruction.num_reg_images()} shots, {reconstruction.num_points3D()} points, "
              f"{n_obs} observations; dataset {size_mb:.0f} MB")
        del reconstruction

        params = ScoreParameters()
        loaded = {"colmap": load_workspace(root / "colmap"), "opensfm": load_workspace(root / "dataset")}
        parts: dict[str, Callable[[], Any]] = {
            "floor (json.load + np.loadtxt)": lambda: floor_loadtxt(root / "dataset"),
            "floor (json.load + numpy split)": lambda: floor_split(root / "dataset"),
            "read (load_workspace)": lambda: load_workspace(root / "dataset"),
            "score colmap": lambda: score_workspace(loaded["colmap"], params),
            "score opensfm": lambda: score_workspace(loaded["opensfm"], params),
            "load+score colmap": lambda: score_workspace(load_workspace(root / "colmap"), params),
            "load+score opensfm": lambda: score_workspace(load_workspace(root / "dataset"), params),
        }
        times: dict[str, list[float]] = {name: [] for name in parts}
        for _ in range(args.repeats):
            for name, run in parts.items():
                times[name].append(timed(run))
        best = {name: min(values) for name, values in times.items()}
        for name, value in best.items():
            print(f"{name:34s} best {value:7.3f} s   median {float(np.median(times[name])):7.3f} s")
        floor = min(best["floor (json.load + np.loadtxt)"], best["floor (json.load + numpy split)"])
        read_ratio = best["read (load_workspace)"] / floor
        score_ratio = best["score opensfm"] / best["score colmap"]
        total_ratio = best["load+score opensfm"] / best["load+score colmap"]
        print(f"read / floor           = {read_ratio:.2f}  (target <= {TARGET}: "
              f"{'met' if read_ratio <= TARGET else 'NOT met'})")
        print(f"score opensfm / colmap = {score_ratio:.2f}  (target <= {TARGET}: "
              f"{'met' if score_ratio <= TARGET else 'NOT met'})")
        print(f"load+score opensfm / colmap = {total_ratio:.2f}  (text files against binary ones: "
              f"{'within' if total_ratio <= TARGET else 'NOT within'} {TARGET})")


if __name__ == "__main__":
    main()
