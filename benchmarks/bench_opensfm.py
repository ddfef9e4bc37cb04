#!/usr/bin/env python3
"""Reading an OpenSfM dataset against its floor, and load + score from OpenSfM files against COLMAP files.

    python benchmarks/bench_opensfm.py [--images 3000] [--obs-per-image 334] [--repeats 3]

The model is the synthetic strip (``synthetic_strip.py``: 3,000 images, 1M observations by
default), written once as COLMAP binary files and once as an OpenSfM dataset by the test-only
writer (``tests/io/opensfm_writer.py``) as a ``perspective`` camera with no distortion, which
reads back as SIMPLE_RADIAL (k = 0); the COLMAP copy gets that camera too. Timed in interleaved
rounds, the order of the parts reversed every other round, best round kept (the machine is
shared: best-of-N is the figure least disturbed by other work); each clock stops before what
the part built is freed:

- ``floor``: the fastest parse of the files the reader reads there is: ``orjson.loads`` of
  reconstruction.json and of the 3,000 ``exif/*.exif`` files (the garbage collector paused;
  the parsed reconstruction freed inside the clock, as the reader frees it) plus pyarrow's
  CSV reader of the four columns of tracks.csv that are used, on a second thread while the
  JSON is parsed (with its reader threads: as the reader runs it); the old floor (``json.load``
  of reconstruction.json plus ``np.loadtxt`` of the numeric columns of tracks.csv, no exif/)
  is printed beside it;
- ``read``: ``load_workspace`` of the dataset (cameras, poses, the observation table in
  COLMAP pixels, exif/ positions);
- ``load+score colmap`` / ``load+score opensfm``: ``load_workspace`` then ``score_workspace``,
  what a ``score`` call costs (for COLMAP, pycolmap's read and the decoding of images.bin and
  points3D.bin; for OpenSfM, the text files);
- ``score colmap`` / ``score opensfm``: ``score_workspace`` alone on each workspace loaded
  beforehand (printed, not judged: the COLMAP side decodes its tables inside it, the OpenSfM
  side built them while reading).

``--parsers`` also times each parser that was weighed for the two files (json and orjson,
with and without the collector paused; numpy, pyarrow and, when installed, pandas for
tracks.csv): the measurement behind the choice in docs/opensfm.md.

Targets: load+score opensfm <= 1.5x load+score colmap; read <= 1.5x the floor. It checks that
both copies give the same held-out set and confidence, and exits non-zero when it cannot run
(orjson or pyarrow missing: ``pip install colmap-holdout[fast]``) or when they differ.
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import math
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
from synthetic_strip import strip_reconstruction

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "io"))
from opensfm_writer import write_dataset  # noqa: E402

from colmap_holdout.holdout.score import ScoreParameters, score_workspace  # noqa: E402
from colmap_holdout.io.opensfm.jsonfile import paused_gc  # noqa: E402
from colmap_holdout.io.opensfm.tracks import arrow_table  # noqa: E402
from colmap_holdout.io.workspace import load_workspace  # noqa: E402

TARGET = 1.5


def floor_fast(dataset: Path) -> Any:
    """orjson.loads (collector paused) of reconstruction.json and of every exif/*.exif, while pyarrow's CSV
    reader parses image, track, x and y on a second thread (as the reader overlaps them); the parsed
    reconstruction is freed inside the clock, as the reader frees it (it keeps only what it builds from it)."""
    import orjson
    import pyarrow as pa

    with ThreadPoolExecutor(max_workers=1) as pool, paused_gc():
        tracks = pool.submit(lambda: arrow_table((dataset / "tracks.csv").read_bytes(), 11, pa.string()))
        data = orjson.loads((dataset / "reconstruction.json").read_bytes())
        del data
        exif = [orjson.loads(path.read_bytes()) for path in sorted((dataset / "exif").glob("*.exif"))]
        return exif, tracks.result()


def floor_numpy(dataset: Path) -> Any:
    """json.load + np.loadtxt of the numeric columns of tracks.csv (the floor before orjson and pyarrow)."""
    with (dataset / "reconstruction.json").open() as handle:
        data = json.load(handle)
    return data, np.loadtxt(dataset / "tracks.csv", delimiter="\t", skiprows=1, usecols=range(1, 11))


def parser_candidates(dataset: Path) -> dict[str, Callable[[], Any]]:
    """Each way of parsing the two files that was weighed (``--parsers``); pandas only when installed."""
    import orjson
    import pyarrow as pa

    from colmap_holdout.io.opensfm.tracks import numpy_rows

    json_bytes = (dataset / "reconstruction.json").read_bytes()
    tracks = (dataset / "tracks.csv").read_bytes()
    body = tracks.partition(b"\n")[2]

    def paused(parse: Callable[[], Any]) -> Callable[[], Any]:
        def run() -> Any:
            with paused_gc():
                return parse()
        return run

    candidates: dict[str, Callable[[], Any]] = {
        "reconstruction.json: json.loads": lambda: json.loads(json_bytes),
        "reconstruction.json: json.loads, collector paused": paused(lambda: json.loads(json_bytes)),
        "reconstruction.json: orjson.loads": lambda: orjson.loads(json_bytes),
        "reconstruction.json: orjson.loads, collector paused": paused(lambda: orjson.loads(json_bytes)),
        "tracks.csv: numpy (np.loadtxt, the fallback)": lambda: numpy_rows(body, 11, dataset, b"v2", None),
        "tracks.csv: pyarrow.csv (four columns)": lambda: arrow_table(tracks, 11, pa.string()),
    }
    if importlib.util.find_spec("pandas") is not None:
        import io

        import pandas

        candidates["tracks.csv: pandas.read_csv (C engine, four columns)"] = lambda: pandas.read_csv(
            io.BytesIO(tracks), sep="\t", skiprows=1, header=None, usecols=[0, 1, 3, 4], quoting=3, engine="c",
            dtype={0: str, 1: str, 3: "float64", 4: "float64"})
    return candidates


def compare_parsers(dataset: Path, repeats: int) -> None:
    """Print each candidate parser's best wall and CPU time, interleaved over ``repeats`` rounds."""
    candidates = parser_candidates(dataset)
    best: dict[str, tuple[float, float]] = {}
    for _ in range(repeats):
        for name, run in candidates.items():
            gc.collect()
            start, cpu = time.perf_counter(), time.process_time()
            built = run()
            wall, used = time.perf_counter() - start, time.process_time() - cpu
            del built
            old = best.get(name, (math.inf, math.inf))
            best[name] = (min(old[0], wall), min(old[1], used))
    print("parsers weighed (best of the rounds; CPU time counts every thread):")
    for name, (wall, used) in best.items():
        print(f"  {name:56s} {wall:7.3f} s   CPU {used:7.3f} s")


def timed(run: Callable[[], Any]) -> float:
    """Seconds of one call, after collecting the garbage the previous part left; what it built is freed after."""
    gc.collect()
    start = time.perf_counter()
    built = run()
    seconds = time.perf_counter() - start
    del built
    return seconds


def require_fast_parsers() -> None:
    """Exit 2 when the benchmark cannot run: its floor and the reader's fast path need orjson and pyarrow."""
    missing = [name for name in ("orjson", "pyarrow") if importlib.util.find_spec(name) is None]
    if missing:
        raise SystemExit(f"bench_opensfm: {' and '.join(missing)} not installed (pip install colmap-holdout[fast])")


def same_scores(colmap: Any, opensfm: Any) -> None:
    """Exit 1 when the two copies do not give the same held-out set and confidence."""
    for key in ("held_out", "confidence", "n_trusted_points"):
        if colmap.summary[key] != opensfm.summary[key]:
            raise SystemExit(f"bench_opensfm: {key} differs between the COLMAP and the OpenSfM copy")


def verdict(name: str, ratio: float) -> str:
    return f"{name} = {ratio:.2f}  (target <= {TARGET}: {'met' if ratio <= TARGET else 'NOT met'})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=3000)
    parser.add_argument("--obs-per-image", type=int, default=334)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parsers", action="store_true", help="also time each parser that was weighed")
    args = parser.parse_args()
    require_fast_parsers()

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
        same_scores(score_workspace(loaded["colmap"], params), score_workspace(loaded["opensfm"], params))
        parts: dict[str, Callable[[], Any]] = {
            "floor (orjson + pyarrow csv + exif)": lambda: floor_fast(root / "dataset"),
            "old floor (json.load + np.loadtxt)": lambda: floor_numpy(root / "dataset"),
            "read (load_workspace)": lambda: load_workspace(root / "dataset"),
            "score colmap": lambda: score_workspace(loaded["colmap"], params),
            "score opensfm": lambda: score_workspace(loaded["opensfm"], params),
            "load+score colmap": lambda: (w := load_workspace(root / "colmap"), score_workspace(w, params)),
            "load+score opensfm": lambda: (w := load_workspace(root / "dataset"), score_workspace(w, params)),
        }
        times: dict[str, list[float]] = {name: [] for name in parts}
        for round_index in range(args.repeats):
            for name, run in list(parts.items())[:: 1 if round_index % 2 == 0 else -1]:
                times[name].append(timed(run))
        best = {name: min(values) for name, values in times.items()}
        for name, value in best.items():
            print(f"{name:36s} best {value:7.3f} s   median {float(np.median(times[name])):7.3f} s")
        print(verdict("load+score opensfm / colmap", best["load+score opensfm"] / best["load+score colmap"]))
        floor = best["floor (orjson + pyarrow csv + exif)"]
        print(verdict("read / floor               ", best["read (load_workspace)"] / floor))
        print(f"score opensfm / colmap      = {best['score opensfm'] / best['score colmap']:.2f}  (tables built "
              "while reading against tables decoded inside score; not judged)")
        if args.parsers:
            compare_parsers(root / "dataset", args.repeats)


if __name__ == "__main__":
    main()
