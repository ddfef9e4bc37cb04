"""Batch ``check`` over 20 workspaces: wall time with 1 worker (in-process) and with 2 worker processes.

Each workspace is a noise-free synthetic scene (pycolmap's synthesize_dataset, one PINHOLE
camera, no database), so every check does real work: the hold-out score re-localises
10% of the views against the trusted points. The 20 workspaces are hard-linked copies of
one scene (checks only read their inputs; each writes its own holdout_check.json).

    python benchmarks/bench_batch.py [--images 300] [--points 8000] [--workspaces 20] [--repeat 1]

The target is a speed-up of at least 1.8x with 2 workers. On a machine whose cores are
shared with other work the measured figure is lower; the script prints the load average.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pycolmap

from colmap_holdout.delivery.batch import CheckJob, Target, run_batch
from colmap_holdout.delivery.check import OUTPUT_NAME, CheckParameters
from colmap_holdout.io.parallel import InlineExecutor, ProcessExecutor


def synthetic_model(folder: Path, num_images: int, num_points: int) -> None:
    """A synthetic scene written as a binary model (the options of tests/conftest.py)."""
    options = pycolmap.SyntheticDatasetOptions()
    options.num_rigs = 1
    options.num_cameras_per_rig = 1
    options.num_frames_per_rig = num_images
    options.num_points3D = num_points
    options.camera_model_id = pycolmap.CameraModelId.PINHOLE
    options.camera_params = [1280.0, 1280.0, 512.0, 384.0]
    pycolmap.set_random_seed(0)
    folder.mkdir(parents=True)
    pycolmap.synthesize_dataset(options).write_binary(str(folder))


def make_workspaces(root: Path, count: int, num_images: int, num_points: int) -> list[Path]:
    """One scene, hard-linked into ``count`` workspace folders."""
    first = root / "ws00"
    synthetic_model(first / "sparse" / "0", num_images, num_points)
    workspaces = [first]
    for index in range(1, count):
        folder = root / f"ws{index:02d}"
        shutil.copytree(first, folder, copy_function=os.link)
        workspaces.append(folder)
    return workspaces


def timed(jobs: list[CheckJob], workers: int) -> tuple[float, list[str]]:
    """Wall time of one batch and its verdicts."""
    executor = InlineExecutor() if workers == 1 else ProcessExecutor(workers)
    start = time.perf_counter()
    rows = run_batch(jobs, executor)
    return time.perf_counter() - start, [row.verdict for row in rows]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=300)
    parser.add_argument("--points", type=int, default=8000)
    parser.add_argument("--workspaces", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_batch_") as scratch:
        workspaces = make_workspaces(Path(scratch), args.workspaces, args.images, args.points)
        jobs = [CheckJob(Target(ws, ws / OUTPUT_NAME), CheckParameters()) for ws in workspaces]
        timed(jobs[:1], 1)  # warm the file cache
        results: dict[int, list[float]] = {1: [], 2: []}
        verdicts: dict[int, list[str]] = {}
        for _ in range(args.repeat):
            for workers in (1, 2):
                seconds, verdicts[workers] = timed(jobs, workers)
                results[workers].append(seconds)
        assert verdicts[1] == verdicts[2], "the two runs disagree"
        best = {workers: min(times) for workers, times in results.items()}
        speedup = best[1] / best[2]
        print(f"{args.workspaces} workspaces of {args.images} images x {args.points} points "
              f"(verdicts: {sorted(set(verdicts[1]))}); load average {os.getloadavg()[0]:.2f} "
              f"on {os.cpu_count()} cores")
        print(f"1 worker : {best[1]:.2f} s  ({', '.join(f'{t:.2f}' for t in results[1])})")
        print(f"2 workers: {best[2]:.2f} s  ({', '.join(f'{t:.2f}' for t in results[2])})")
        print(f"speed-up : {speedup:.2f}x (target >= 1.8x)")
    return 0 if speedup >= 1.8 else 1


if __name__ == "__main__":
    sys.exit(main())
