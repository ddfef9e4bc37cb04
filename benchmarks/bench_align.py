#!/usr/bin/env python3
"""What the consensus fit and its K-fold CV add to ``align``, against the least-squares path, in one run.

    python benchmarks/bench_align.py [--sizes 300 1000 3000] [--repeats 5]

Timings are interleaved over the rounds (each round runs every part once) and the best
round is kept; ``added med`` is the median round, for a shared machine.

Each size is a synthetic survey: the strip builder's model with its cameras re-posed on a
serpentine grid (30 flight lines, gentle height changes, so the centres are not collinear),
and GNSS positions from a known similarity plus 0.5 m noise per axis, three of them
10 km off. Timed on the same arrays, best of N:

- ``least squares``: the paper's path (the fit on every image, the drop-20% refit, the
  split fit and their residuals);
- ``consensus``: LO-RANSAC plus the refit rounds; ``cv``: the K-fold CV (K consensus fits);
- ``added``: :func:`consensus_and_cv` as ``align`` calls it (both, their survey statistics and
  the residual shapes);
- ``shapes``: :func:`consensus_shapes` alone (runs, autocorrelation, timing offset, dome and
  the per-image rows), on capture times 2 s apart along the serpentine;
- ``align``: the whole ``align_workspace`` (model load and GNSS file included).

Targets: ``added`` <= 0.5 s and ``shapes`` <= 0.05 s at 3,000 images.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap
from synthetic_strip import strip_reconstruction

from colmap_holdout.accuracy.align import AlignParameters, align_workspace, consensus_and_cv
from colmap_holdout.accuracy.cameras.consensus import ConsensusOptions, choose_sigma, consensus_fit
from colmap_holdout.accuracy.cameras.crossval import cross_validate
from colmap_holdout.accuracy.cameras.shapes import consensus_shapes
from colmap_holdout.accuracy.gnss import GnssFix, LocalFrame
from colmap_holdout.accuracy.gnss.capture_time import CaptureTimes
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.sim3 import fit_similarity, residual_vectors, robust_refit
from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.io.workspace import load_workspace

FRAME = LocalFrame(47.3769, 8.5417, 450.0)
LINES = 30
TARGET_S = 0.5
SHAPES_TARGET_S = 0.05


def serpentine_model(root: Path, n_images: int) -> dict[str, np.ndarray]:
    """Write ``root/sparse/0`` with the cameras on a serpentine grid; return the centres by name."""
    reconstruction = strip_reconstruction(n_images, obs_per_image=30)
    per_line = -(-n_images // LINES)
    centres: dict[str, np.ndarray] = {}
    for image_id in reconstruction.reg_image_ids():
        image = reconstruction.image(image_id)
        line, step = divmod(image_id - 1, per_line)
        x = step if line % 2 == 0 else per_line - 1 - step
        centre = np.array([float(x), 3.0 * line, 0.2 * np.sin(x / 7.0) + 0.05 * line])
        reconstruction.frame(image.frame_id).set_cam_from_world(
            image.camera_id, pycolmap.Rigid3d(pycolmap.Rotation3d(), -centre))
        centres[image.name] = centre
    (root / "sparse" / "0").mkdir(parents=True)
    reconstruction.write_binary(str(root / "sparse" / "0"))
    return centres


def gnss_positions(centres: dict[str, np.ndarray]) -> np.ndarray:
    """ENU metres: 8 m per unit, rotated 30 deg, plus N(0, 0.5 m) per axis; three images 10 km off."""
    rng = np.random.default_rng(0)
    angle = np.radians(30.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0, 0, 1]])
    points = np.array([centres[n] for n in sorted(centres)])
    enu = 8.0 * points @ rotation.T + np.array([5.0, -3.0, 80.0]) + rng.normal(0.0, 0.5, points.shape)
    for index in (len(enu) // 7, len(enu) // 2, len(enu) - 5):
        enu[index] += [10_000.0, 0.0, 0.0]
    return enu


def write_gnss(path: Path, names: list[str], enu: np.ndarray) -> Path:
    """``name lat lon h`` lines."""
    lat, lon, h = FRAME.geodetic(enu)
    path.write_text("".join(f"{n} {float(a)!r} {float(o)!r} {float(z)!r}\n"
                            for n, a, o, z in zip(names, lat, lon, h, strict=True)))
    return path


def seconds(function: Callable[[], Any]) -> float:
    """One wall time of ``function()``."""
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def least_squares_path(centres: np.ndarray, enu: np.ndarray, train: np.ndarray) -> None:
    """The paper's fits as ``align`` runs them: all images, the drop-20% refit, the split."""
    full = fit_similarity(centres, enu)
    residual_vectors(full, centres, enu)
    robust_refit(centres, enu, full)
    split = fit_similarity(centres[train], enu[train])
    residual_vectors(split, centres, enu)


def measure(root: Path, gnss_path: Path, size: int, repeats: int) -> str:
    """One size's row: every timing interleaved over ``repeats`` rounds, best (and median added) kept."""
    by_name = serpentine_model(root, size)
    names = sorted(by_name)
    enu = gnss_positions(by_name)
    gnss = write_gnss(gnss_path, names, enu)
    centres = np.array([by_name[n] for n in names])
    held = set(hashed_holdout(names))
    train = np.array([n not in held for n in names])
    fixes = [GnssFix(n, 0.0, 0.0, 0.0, "file") for n in names]
    options = ConsensusOptions()
    threshold = choose_sigma(fixes, options).threshold_m
    consensus = consensus_fit(centres, enu, threshold, options.seed)
    capture = CaptureTimes({name: 2.0 * index for index, name in enumerate(names)}, "benchmark")
    workspace = load_workspace(root)
    params = AlignParameters(ReferenceOptions(gnss_file=gnss))
    tasks = {
        "lsq": lambda: least_squares_path(centres, enu, train),
        "consensus": lambda: consensus_fit(centres, enu, threshold, options.seed),
        "cv": lambda: cross_validate(centres, enu, names, threshold, options.seed),
        "added": lambda: consensus_and_cv(centres, enu, names, fixes, options, capture),
        "shapes": lambda: consensus_shapes(consensus, names, enu, capture),
        "align": lambda: align_workspace(workspace, params),
    }
    times: dict[str, list[float]] = {key: [] for key in tasks}
    for _ in range(repeats):
        for key, task in tasks.items():
            times[key].append(seconds(task))
    best = {key: min(values) for key, values in times.items()}
    found = align_workspace(workspace, params).summary["n_outliers"]
    verdict = "met" if best["added"] <= TARGET_S else "MISSED"
    shapes_verdict = "met" if best["shapes"] <= SHAPES_TARGET_S else "MISSED"
    return (f"{size:7d} {best['lsq']:7.4f} {best['consensus']:11.4f} {best['cv']:7.4f} {best['added']:8.4f} "
            f"{float(np.median(times['added'])):10.4f} {best['added'] / best['lsq']:9.1f} {best['shapes']:8.4f} "
            f"{float(np.median(times['shapes'])):10.4f} {best['align']:8.3f} {found:8d} {verdict:>7} "
            f"{shapes_verdict:>7}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 1000, 3000])
    parser.add_argument("--repeats", type=int, default=5, help="best of N runs")
    args = parser.parse_args()
    print(f"{'images':>7} {'lsq s':>7} {'consensus s':>11} {'cv s':>7} {'added s':>8} {'added med':>10} "
          f"{'added/lsq':>9} {'shapes s':>8} {'shapes med':>10} {'align s':>8} {'outliers':>8} {'target':>7} "
          f"{'shapes':>7}")
    with tempfile.TemporaryDirectory() as scratch:
        for size in args.sizes:
            print(measure(Path(scratch) / f"grid{size}", Path(scratch) / f"gnss{size}.txt", size, args.repeats),
                  flush=True)


if __name__ == "__main__":
    main()
