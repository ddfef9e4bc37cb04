#!/usr/bin/env python3
"""What the depth profile costs against a warm-started full bundle adjustment of the same model, side by side.

    python benchmarks/bench_depth.py [--sizes 300] [--repeats 3]

Each size is a synthetic nadir survey (the builder of ``tests/accuracy/nadir_scene.py``):
a grid of straight-down cameras at 50 m over flat ground (15 x 20 cameras for 300 images,
25 x 40 for 1,000), 15 ground points per image, 0.5 px observation noise. One pycolmap bundle
adjustment of the noisy model with the focal length refined (default Ceres options, at most
100 iterations) gives the delivered model; it runs once, cold, and is printed for reference.
Then, in ``--repeats`` rounds whose order alternates (full BA first, then profile first):

- ``full BA``: the same full adjustment (focal length refined) warm-started from the
  delivered model, on the copy the profile's refits start from (centred at the origin);
- ``profile``: :func:`colmap_holdout.accuracy.points.depth.depth_profile` on the delivered model
  at k = 1 and the default factors 0.9 and 1.1 (three adjustments with the focal length
  fixed, each warm-started from the delivered model, and the measurements), with the
  camera GNSS part: after each refit a similarity fit of every camera centre to its true
  position (no further adjustment).

Each keeps its best round (the machine is shared: best-of-N is the figure least disturbed
by other work). ``ratio`` is profile / full BA in seconds; both being warm-started, they
differ in iterations (the refits at k = 0.9 and 1.1 start away from their optimum), so
``s/iter ratio``, the work per step, is printed beside it. Exits non-zero when a full
adjustment gives no usable solution.

Target: ratio <= 2.5.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pycolmap

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "accuracy"))
from nadir_scene import grid_centres, ground_points, true_reconstruction  # noqa: E402

from colmap_holdout.accuracy.points.depth import adjust_fixed_focal, depth_profile, with_focal_factors  # noqa: E402
from colmap_holdout.accuracy.points.depth_gnss import GnssAnchor  # noqa: E402
from colmap_holdout.io.observations import Observations, observations_from_objects  # noqa: E402

TARGET_RATIO = 2.5
GRIDS = {300: (15, 20), 1000: (25, 40)}
POINTS_PER_IMAGE = 15


def delivered_model(n_images: int) -> tuple[pycolmap.Reconstruction, np.ndarray, float, int]:
    """The noisy survey after its cold full adjustment, the true centres, and that adjustment's seconds and steps."""
    grid = GRIDS.get(n_images) or (int(np.sqrt(n_images)), int(np.ceil(n_images / int(np.sqrt(n_images)))))
    centres = grid_centres(50.0, grid=grid)
    half = (grid[0] * 5.0 + 20.0, grid[1] * 5.0 + 20.0)
    model = true_reconstruction(centres, ground_points(POINTS_PER_IMAGE * len(centres), 0, half), 0)
    start = time.perf_counter()
    iterations, _, usable = adjust_fixed_focal(model, seed=0, refine_focal=True)
    if not usable:
        raise SystemExit(f"{n_images} images: the full bundle adjustment gave no usable solution")
    return model, centres, time.perf_counter() - start, iterations


def warm_full_ba(model: pycolmap.Reconstruction) -> tuple[float, int]:
    """Seconds and steps of the full adjustment started from the delivered model (copied beforehand)."""
    copy = with_focal_factors(model, dict.fromkeys(model.cameras, 1.0))
    start = time.perf_counter()
    iterations, _, usable = adjust_fixed_focal(copy, seed=0, refine_focal=True)
    seconds = time.perf_counter() - start
    if not usable:
        raise SystemExit("the warm-started full bundle adjustment gave no usable solution")
    return seconds, iterations


def profile(model: pycolmap.Reconstruction, observations: Observations, anchor: GnssAnchor) -> tuple[float, int]:
    """Seconds and steps (all refits) of the depth profile with its camera GNSS part."""
    start = time.perf_counter()
    result = depth_profile(model, observations, anchor=anchor)
    seconds = time.perf_counter() - start
    return seconds, sum(run.iterations for run in (result.refit, *result.runs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[300])
    parser.add_argument("--repeats", type=int, default=3, help="best of N rounds, the order alternating")
    args = parser.parse_args()
    print(f"pycolmap {pycolmap.__version__}; best of {args.repeats} rounds; target ratio <= {TARGET_RATIO}")
    print(f"{'images':>7} {'observations':>13} {'cold BA s':>10} {'(iter)':>7} {'full BA s':>10} {'(iter)':>7} "
          f"{'s/iter':>7} {'profile s':>10} {'(iter)':>7} {'s/iter':>7} {'ratio':>6} {'s/iter ratio':>13}  target")
    for n_images in args.sizes:
        model, centres, cold_s, cold_iterations = delivered_model(n_images)
        observations = observations_from_objects(model)
        ids = sorted(model.reg_image_ids())
        anchor = GnssAnchor.of(model, [model.image(i).name for i in ids], centres[np.array(ids) - 1],
                               [True] * len(ids), 0.05)
        full: list[tuple[float, int]] = []
        profiled: list[tuple[float, int]] = []
        for round_index in range(args.repeats):
            for part in ("full", "profile") if round_index % 2 == 0 else ("profile", "full"):
                if part == "full":
                    full.append(warm_full_ba(model))
                else:
                    profiled.append(profile(model, observations, anchor))
        (full_s, full_iterations), (profile_s, profile_iterations) = min(full), min(profiled)
        ratio = profile_s / full_s
        per_step = (profile_s / max(profile_iterations, 1)) / (full_s / max(full_iterations, 1))
        print(f"{n_images:>7} {len(observations.point_ids):>13} {cold_s:>10.2f} {cold_iterations:>7} "
              f"{full_s:>10.2f} {full_iterations:>7} {full_s / max(full_iterations, 1):>7.3f} "
              f"{profile_s:>10.2f} {profile_iterations:>7} {profile_s / max(profile_iterations, 1):>7.3f} "
              f"{ratio:>6.2f} {per_step:>13.2f}  {'met' if ratio <= TARGET_RATIO else 'NOT met'}", flush=True)


if __name__ == "__main__":
    main()
