#!/usr/bin/env python3
"""``score`` wall time against its unavoidable floor, on synthetic models of growing size.

    python benchmarks/bench_score.py [--sizes 100 300 1000 3000] [--repeats 5]

The floor is what any implementation must pay: loading the model with pycolmap plus
the PnP calls alone (on pre-gathered trusted correspondences). ``score`` is the whole
computation as the CLI runs it: load_workspace, score_workspace and the atomic JSON
write (the clock stops before the model is freed, as the floor's does); ``write s`` is
that write alone. The models and results live on tmpfs (``/dev/shm``) when there is one,
so that the write's two fsyncs, which on the shared machine's disk take milliseconds that
depend on everyone else's writes, do not decide a comparison of 20 ms figures
(``--scratch /tmp`` measures on the disk). The floor and ``score`` run in interleaved
rounds, their order alternating, and each keeps its best round (the machine is shared:
best-of-N is the figure least disturbed by other work); smaller models get more rounds
(15 at 1,000 images, 30 below). Target: score <= 1.2x the floor at every size, with
us/obs flat (the work beside PnP grows linearly with the observations).
Exits non-zero when a run fails.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pycolmap
from synthetic_strip import strip_reconstruction

from colmap_holdout.holdout.relocalize import estimate_pose, view_seed
from colmap_holdout.holdout.score import ScoreParameters, score_workspace
from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.holdout.trusted import allowed_rows, trusted_point_ids, view_correspondences
from colmap_holdout.io.observations import load_tables
from colmap_holdout.io.output import write_json_atomic
from colmap_holdout.io.workspace import load_workspace, registered_names


def floor_seconds(model: Path, params: ScoreParameters) -> tuple[float, float]:
    """(load time, PnP time) with the correspondences gathered outside the clock."""
    start = time.perf_counter()
    reconstruction = pycolmap.Reconstruction(model)
    load = time.perf_counter() - start
    held_out = hashed_holdout(registered_names(reconstruction), params.fraction, params.seed)
    images = [reconstruction.find_image_with_name(name) for name in held_out]
    observations, points = load_tables(reconstruction, model)
    trusted = trusted_point_ids(observations, [image.image_id for image in images], params.tau)
    mask = allowed_rows(points, trusted)
    jobs = [(image, view_correspondences(observations, points, image.image_id, mask)) for image in images]
    start = time.perf_counter()
    for image, correspondences in jobs:
        estimate_pose(correspondences, reconstruction.camera(image.camera_id), view_seed(params.seed, image.name),
                      params.max_error_px)
    return load, time.perf_counter() - start


def score_seconds(root: Path, params: ScoreParameters) -> tuple[float, float, float]:
    """Wall time of the whole score computation as the CLI runs it, of its JSON write alone, and its confidence."""
    start = time.perf_counter()
    workspace = load_workspace(root)
    result = score_workspace(workspace, params)
    written = time.perf_counter()
    write_json_atomic(root / "holdout_score.json", result.to_dict())
    end = time.perf_counter()  # before the model is freed: the floor's clock stops there too
    return end - start, end - written, float(result.summary["confidence"])


def cli_run(root: Path) -> tuple[float, float]:
    """Wall time (imports included) and peak RSS in MB of ``colmap-holdout score`` in a fresh process."""
    probe = (
        "import resource, subprocess, sys, time; t = time.perf_counter(); "
        "code = subprocess.call([sys.executable, '-m', 'colmap_holdout', 'score', sys.argv[1], '-q']); "
        "peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024; "
        "print(time.perf_counter() - t, peak, code)"
    )
    out = subprocess.run([sys.executable, "-c", probe, str(root)], capture_output=True, text=True, check=True)
    seconds, peak, code = out.stdout.split()
    if code != "0":
        raise SystemExit(f"score failed on {root} with exit code {code}")
    return float(seconds), float(peak)


TARGET = 1.2


def best_rounds(model: Path, root: Path, params: ScoreParameters,
                rounds: int) -> tuple[float, float, float, float, float]:
    """(load, pnp, score, write, confidence): the best of ``rounds`` interleaved rounds, the order alternating."""
    floors: list[tuple[float, float]] = []
    scores: list[tuple[float, float, float]] = []
    for round_index in range(rounds):
        for part in ("floor", "score") if round_index % 2 == 0 else ("score", "floor"):
            if part == "floor":
                floors.append(floor_seconds(model, params))
            else:
                scores.append(score_seconds(root, params))
    load, pnp = min(floors, key=sum)
    total, write, confidence = min(scores)
    return load, pnp, total, write, confidence


def default_scratch() -> str | None:
    """tmpfs (``/dev/shm``) when there is one: fsync there costs nothing, on a shared disk it costs milliseconds
    that vary with everyone else's writes; None: the system's temporary folder."""
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and os.access(shm, os.W_OK) else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 300, 1000, 3000])
    parser.add_argument("--repeats", type=int, default=5, help="best of N interleaved rounds (more for small models)")
    parser.add_argument("--scratch", default=default_scratch(),
                        help="where the models and results are written (default: /dev/shm when it exists)")
    args = parser.parse_args()
    params = ScoreParameters()
    print(f"models and results in {args.scratch or tempfile.gettempdir()}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'images':>7} {'obs':>9} {'load s':>8} {'pnp s':>7} {'floor s':>8} {'score s':>8} {'write s':>8} "
          f"{'ratio':>6} {'us/obs':>7} {'conf':>5} {'cli s':>6} {'peak MB':>8}")
    ratios: dict[int, float] = {}
    per_obs: dict[int, float] = {}
    with tempfile.TemporaryDirectory(dir=args.scratch) as scratch:
        for size in args.sizes:
            root = Path(scratch) / f"strip{size}"
            model = root / "sparse" / "0"
            model.mkdir(parents=True)
            reconstruction = strip_reconstruction(size)
            observations = reconstruction.compute_num_observations()
            reconstruction.write_binary(str(model))
            del reconstruction
            rounds = max(args.repeats, min(30, args.repeats * 3000 // size))
            load, pnp, total, write, confidence = best_rounds(model, root, params, rounds)
            floor = load + pnp
            cli_seconds, peak_mb = cli_run(root)
            if json.loads((root / "holdout_score.json").read_text())["status"] != "ok":
                raise SystemExit(f"score did not evaluate the {size}-image model")
            ratios[size], per_obs[size] = total / floor, 1e6 * total / observations
            print(f"{size:7d} {observations:9d} {load:8.3f} {pnp:7.3f} {floor:8.3f} {total:8.3f} {write:8.4f} "
                  f"{ratios[size]:6.2f} {per_obs[size]:7.2f} {confidence:5.2f} "
                  f"{cli_seconds:6.2f} {peak_mb:8.0f}", flush=True)
    worst = max(ratios.values())
    print(f"score / floor: {' '.join(f'{ratios[n]:.2f}' for n in args.sizes)} at {args.sizes} images "
          f"(target <= {TARGET}: {'met' if worst <= TARGET else 'NOT met'}); us/obs "
          f"{min(per_obs.values()):.2f}-{max(per_obs.values()):.2f}")


if __name__ == "__main__":
    main()
