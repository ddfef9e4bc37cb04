"""Benchmark of the degradation harness and of remap's overhead.

1. Builds synthetic COLMAP databases (pycolmap 4.x schema, >= 300 images, up to >= 1M
   inlier matches) and times ``corrupt`` (f = 0.5) and ``subsample`` (every 2) against a
   plain copy of the database file. Each operation runs in a fresh subprocess so its
   peak resident memory (ru_maxrss) is its own; two sizes show whether memory grows with
   the number of pairs.
2. Times ``remap`` (copy, mapping, Sim3 comparison, JSON) against a bare
   ``pycolmap.incremental_mapping`` call with the same seeded options, on the cached
   real workspaces of the test suite (tests/.cache), if present.

Usage: python benchmarks/bench_db.py [--images 300] [--neighbours 20] [--inliers 180] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pycolmap

from colmap_holdout.db.schema import pair_id

REPO = Path(__file__).resolve().parent.parent
CHILD = r"""
import json, resource, sys, time
from pathlib import Path
from colmap_holdout.harness.degrade import Source, corrupt_workspace, subsample_workspace
op, database, output = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
if op == "corrupt":
    corrupt_workspace(Source(database), output, 0.5, 0)
elif op == "subsample":
    subsample_workspace(Source(database), output, 2)
else:
    import os, shutil
    output.mkdir()
    shutil.copyfile(database, output / "database.db")
    if op == "copy+fsync":
        with open(output / "database.db", "rb") as handle:
            os.fsync(handle.fileno())
elapsed = time.perf_counter() - start
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": elapsed, "rss_before_kib": before, "rss_peak_kib": after}))
"""


def build_database(path: Path, n_images: int, neighbours: int, n_inliers: int, n_keypoints: int = 1000) -> dict:
    """A synthetic database: every image matched to its next ``neighbours`` images."""
    pycolmap.Database.open(str(path)).close()  # pycolmap's own 4.x schema
    rng = np.random.default_rng(0)
    connection = sqlite3.connect(path)
    connection.execute("PRAGMA journal_mode = DELETE")
    connection.execute("INSERT INTO cameras VALUES (1, 1, 1024, 768, ?, 0)",
                       (np.array([1000.0, 512.0, 384.0, 0.0]).tobytes(),))
    connection.execute("INSERT INTO rigs VALUES (1, 1, 0)")
    for image_id in range(1, n_images + 1):
        connection.execute("INSERT INTO images VALUES (?, ?, 1)", (image_id, f"img_{image_id:05d}.jpg"))
        connection.execute("INSERT INTO frames VALUES (?, 1)", (image_id,))
        connection.execute("INSERT INTO frame_data VALUES (?, ?, 1, 0)", (image_id, image_id))
        keypoints = rng.random((n_keypoints, 6), dtype=np.float32) * 1000
        connection.execute("INSERT INTO keypoints VALUES (?, ?, 6, ?)", (image_id, n_keypoints, keypoints.tobytes()))
        descriptors = rng.integers(0, 255, (n_keypoints, 128), dtype=np.uint8)
        connection.execute("INSERT INTO descriptors VALUES (?, 0, ?, 128, ?)",
                           (image_id, n_keypoints, descriptors.tobytes()))
    n_pairs = 0
    total = 0
    for first in range(1, n_images + 1):
        for second in range(first + 1, min(n_images, first + neighbours) + 1):
            matches = np.stack([rng.permutation(n_keypoints)[:n_inliers],
                                rng.permutation(n_keypoints)[:n_inliers]], axis=1).astype(np.uint32)
            pid = pair_id(first, second)
            connection.execute("INSERT INTO matches VALUES (?, ?, 2, ?)", (pid, n_inliers, matches.tobytes()))
            connection.execute(
                "INSERT INTO two_view_geometries (pair_id, rows, cols, data, config, F, E, H) "
                "VALUES (?, ?, 2, ?, 2, ?, ?, ?)",
                (pid, n_inliers, matches.tobytes(), np.eye(3).tobytes(), np.eye(3).tobytes(), np.eye(3).tobytes()))
            n_pairs += 1
            total += n_inliers
    connection.commit()
    connection.close()
    return {"images": n_images, "pairs": n_pairs, "inlier_matches": total, "bytes": path.stat().st_size}


def run_child(op: str, database: Path, scratch: Path) -> dict:
    output = Path(tempfile.mkdtemp(dir=scratch)) / "out"
    answer = subprocess.run([sys.executable, "-c", CHILD, op, str(database), str(output)], check=True,
                            capture_output=True, text=True, cwd=REPO)
    shutil.rmtree(output.parent)
    return dict(json.loads(answer.stdout.strip().splitlines()[-1]))


def bench_degrade(scratch: Path, n_images: int, neighbours: int, n_inliers: int, repeats: int) -> None:
    """Each round runs every operation once, in turn, so a slow spell of the machine hits them alike.

    The ratio to a plain copy is the median over rounds of each round's own ratio.
    """
    ops = ("copy", "copy+fsync", "corrupt", "subsample")
    for scale in (neighbours // 2, neighbours):
        database = scratch / f"synthetic_{scale}.db"
        info = build_database(database, n_images, scale, n_inliers)
        print(f"\nsynthetic database: {info['images']} images, {info['pairs']} pairs, "
              f"{info['inlier_matches']:,} inlier matches, {info['bytes'] / 1e6:.1f} MB")
        run_child("copy", database, scratch)  # warm the page cache and the imports
        rounds = [{op: run_child(op, database, scratch) for op in ops} for _ in range(repeats)]
        for op in ops:
            runs = [r[op] for r in rounds]
            seconds = statistics.median(r["seconds"] for r in runs)
            ratios = sorted(r[op]["seconds"] / r["copy"]["seconds"] for r in rounds)
            peak = max(r["rss_peak_kib"] for r in runs) / 1024
            base = max(r["rss_before_kib"] for r in runs) / 1024
            print(f"  {op:10s} {seconds:7.3f} s  ratio to copy {statistics.median(ratios):5.2f}x "
                  f"(rounds {ratios[0]:.2f}-{ratios[-1]:.2f})  peak RSS {peak:6.1f} MiB "
                  f"(after imports {base:6.1f} MiB, +{peak - base:5.1f})")
        database.unlink()


def bench_remap(scratch: Path, repeats: int) -> None:
    from colmap_holdout.io.workspace import load_workspace
    from colmap_holdout.remap.mapping import MappingSettings, colmap_log_level, incremental_pipeline_options
    from colmap_holdout.remap.stability import RemapInput, RemapParameters, remap_workspace

    workspaces = sorted((REPO / "tests" / ".cache").glob("*-*"))
    if not workspaces:
        print("\nremap: no cached workspace under tests/.cache (run the tests once); skipped")
        return
    for workspace in workspaces:
        bare, ours = [], []
        for k in range(repeats):
            run = scratch / workspace.name / f"bare{k}"
            (run / "sparse").mkdir(parents=True)
            shutil.copyfile(workspace / "database.db", run / "database.db")
            options = incremental_pipeline_options(MappingSettings(seed=42, num_threads=2), (), None)
            with colmap_log_level(2):
                start = time.perf_counter()
                pycolmap.incremental_mapping(run / "database.db", run, run / "sparse", options=options)
                bare.append(time.perf_counter() - start)
                start = time.perf_counter()
                reference = load_workspace(workspace)
                remap_workspace(RemapInput(workspace / "database.db", reference, None, workspace),
                                scratch / workspace.name / f"ours{k}", RemapParameters(seed=42, num_threads=2))
                ours.append(time.perf_counter() - start)
        b, o = statistics.median(bare), statistics.median(ours)
        print(f"\nremap on {workspace.name}: bare incremental_mapping {b:.2f} s, remap {o:.2f} s (medians), "
              f"overhead {o / b:.3f}x median, {min(ours) / min(bare):.3f}x best-of-{repeats}\n"
              f"  runs: bare {[round(x, 2) for x in bare]}, remap {[round(x, 2) for x in ours]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--images", type=int, default=300)
    parser.add_argument("--neighbours", type=int, default=20)
    parser.add_argument("--inliers", type=int, default=180)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-remap", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_db.") as folder:
        scratch = Path(folder)
        bench_degrade(scratch, args.images, args.neighbours, args.inliers, args.repeats)
        if not args.skip_remap:
            bench_remap(scratch, args.repeats)


if __name__ == "__main__":
    main()
