#!/usr/bin/env python3
"""What the depth profile costs against one full bundle adjustment of the same model, side by side.

    python benchmarks/bench_depth.py [--sizes 300 1000]

Each size is a synthetic nadir survey (the builder of ``tests/accuracy/nadir_scene.py``):
a grid of straight-down cameras at 50 m over flat ground (15 x 20 cameras for 300 images,
25 x 40 for 1,000), 15 ground points per image, 0.5 px observation noise. ``full BA`` is
one pycolmap bundle adjustment of the noisy model with the focal length refined (default
Ceres options, at most 100 iterations): the delivery's own final adjustment, which gives
the delivered model. ``profile`` is :func:`colmap_holdout.accuracy.points.depth.depth_profile`
on that delivered model at k = 1 and the default factors 0.9 and 1.1 (three adjustments
with the focal length fixed, each warm-started from the delivered model, and the
measurements), with the camera GNSS part: after each refit a similarity fit of every
camera centre to its true position (no further adjustment).
Each is timed once (the machine is shared); ``ratio`` is profile / full BA. The full BA
of a nadir block crawls along the focal-depth valley (it may use all 100 iterations), so
the seconds per iteration are printed too: they compare the work per step.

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

from colmap_holdout.accuracy.points.depth import adjust_fixed_focal, depth_profile  # noqa: E402
from colmap_holdout.accuracy.points.depth_gnss import GnssAnchor  # noqa: E402
from colmap_holdout.io.observations import observations_from_objects  # noqa: E402

TARGET_RATIO = 2.5
GRIDS = {300: (15, 20), 1000: (25, 40)}
POINTS_PER_IMAGE = 15


def measure(n_images: int) -> tuple[float, float, int, int, int]:
    """Seconds of the full BA and of the profile, their iterations, and the observation count."""
    grid = GRIDS.get(n_images) or (int(np.sqrt(n_images)), int(np.ceil(n_images / int(np.sqrt(n_images)))))
    centres = grid_centres(50.0, grid=grid)
    half = (grid[0] * 5.0 + 20.0, grid[1] * 5.0 + 20.0)
    model = true_reconstruction(centres, ground_points(POINTS_PER_IMAGE * len(centres), 0, half), 0)
    start = time.perf_counter()
    iterations, _, usable = adjust_fixed_focal(model, seed=0, refine_focal=True)
    full_s = time.perf_counter() - start
    if not usable:
        raise RuntimeError(f"{n_images} images: the full bundle adjustment gave no usable solution")
    observations = observations_from_objects(model)
    ids = sorted(model.reg_image_ids())
    anchor = GnssAnchor.of(model, [model.image(i).name for i in ids], centres[np.array(ids) - 1],
                           [True] * len(ids), 0.05)
    start = time.perf_counter()
    profile = depth_profile(model, observations, anchor=anchor)
    profile_s = time.perf_counter() - start
    refits = (profile.refit, *profile.runs)
    return full_s, profile_s, iterations, sum(run.iterations for run in refits), len(observations.point_ids)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 1000])
    args = parser.parse_args()
    print(f"pycolmap {pycolmap.__version__}; target ratio <= {TARGET_RATIO}")
    print(f"{'images':>7} {'observations':>13} {'full BA s':>10} {'(iter)':>7} {'s/iter':>7} {'profile s':>10} "
          f"{'(iter)':>7} {'s/iter':>7} {'ratio':>6}  target")
    for n_images in args.sizes:
        full_s, profile_s, full_iterations, profile_iterations, n_obs = measure(n_images)
        ratio = profile_s / full_s
        print(f"{n_images:>7} {n_obs:>13} {full_s:>10.2f} {full_iterations:>7} {full_s / full_iterations:>7.3f} "
              f"{profile_s:>10.2f} {profile_iterations:>7} {profile_s / max(profile_iterations, 1):>7.3f} "
              f"{ratio:>6.2f}  {'met' if ratio <= TARGET_RATIO else 'NOT met'}", flush=True)


if __name__ == "__main__":
    main()
