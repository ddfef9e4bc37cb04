#!/usr/bin/env python3
"""What the control similarity and its leave-one-out add for N GCPs (SPEC "Survey control").

    python benchmarks/bench_control.py [--sizes 10 50 200] [--repeats 20]

Each size is a synthetic survey: N points spread over a 500 m block with 30 m of relief,
mapped by a known similarity into ENU metres, with 5 cm of noise per axis and one point
shifted 3 m (a control outlier). Timed on the same arrays, best of the repeats (and the
median, for a shared machine):

- ``control fit``: :func:`control_fit` (the leave-one-out outlier rounds, then the fit);
- ``cross-validation``: :func:`leave_one_out` over every point (the GCP CV);
- ``swap test``: :func:`columns_swapped` (two more leave-one-out passes);
- ``added``: the three together, as ``align`` runs them under the control similarity.

Target: ``added`` <= 50 ms at 50 GCPs.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from colmap_holdout.accuracy.control.similarity import columns_swapped, control_fit, leave_one_out


def survey(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model points, their survey (ENU metres) and the survey with X and Y swapped."""
    rng = np.random.default_rng(seed)
    enu = np.column_stack([rng.uniform(-250, 250, n), rng.uniform(-250, 250, n), rng.uniform(0, 30, n)])
    rotation = Rotation.from_euler("zyx", [40, 3, -2], degrees=True).as_matrix()
    model = (enu - np.array([10.0, -5.0, 2.0])) @ rotation / 0.37  # the inverse of a similarity, model units
    target = enu + rng.normal(0.0, 0.05, size=(n, 3))
    target[0, 0] += 3.0
    return model, target, target[:, [1, 0, 2]]


def timed(function: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Best and median wall time (ms)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(1000 * (time.perf_counter() - start))
    return min(times), float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 50, 200])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    print(f"{'GCPs':>6} {'control fit':>12} {'cross-val.':>11} {'swap test':>10} {'added':>9} {'added med':>10}"
          "   (ms; outliers found)")
    for n in args.sizes:
        model, target, swapped = survey(n)
        fit = control_fit(model, target, None)

        def added_part(model: np.ndarray = model, target: np.ndarray = target,
                       swapped: np.ndarray = swapped) -> object:
            return control_fit(model, target, None), leave_one_out(model, target), columns_swapped(model, target,
                                                                                                  swapped)
        parts = [timed(lambda m=model, t=target: control_fit(m, t, None), args.repeats),
                 timed(lambda m=model, t=target: leave_one_out(m, t), args.repeats),
                 timed(lambda m=model, t=target, w=swapped: columns_swapped(m, t, w), args.repeats)]
        added = timed(added_part, args.repeats)
        print(f"{n:>6} {parts[0][0]:>12.1f} {parts[1][0]:>11.1f} {parts[2][0]:>10.1f} {added[0]:>9.1f} "
              f"{added[1]:>10.1f}   ({fit.outliers})")


if __name__ == "__main__":
    main()
