"""Benchmark of ``sweep --mode variants`` on temple_ring: machinery overhead and the feature-sharing cache.

Each round runs, side by side in this process:

- **bare**: the same work by hand: ``extract_features`` once per distinct extraction of
  the five default variants, then per variant a file copy of that database, the matcher
  (``variant_pipeline.match``: the option objects and one ``match_exhaustive`` or
  ``match_sequential`` call) and ``pycolmap.incremental_mapping`` with the same seeded
  options, with none of the sweep's planning, staging, copying through SQLite, rows or
  tables;
- **sweep**: the library's variant sweep (``plan_variants`` + ``execute_variants``,
  in-process), which also scores, aligns and measures the proxies of every variant.

Reported:

- the sweep's build time (its wall time less its evaluate stages) over the bare time
  (target: within 1.05x; the ratio is the median of per-round ratios, rounds
  interleaved so machine load hits both alike). On a shared machine the per-round
  ratios scatter with the load of the other users, so also:
- the machinery's own share within the sweep: its build time less the time spent inside
  the pycolmap calls (its extract, match and map stages), over that pycolmap time. This
  does not depend on the load, since both sides are the same run;
- the cache check: the sweep's extract + copy + match + map stages against the sum of
  its distinct extractions plus its matchings and mappings, and against what five
  separate extractions would have cost.

Usage: python benchmarks/bench_variants.py [--rounds 3] [--images DIR] [--count N]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pycolmap

from colmap_holdout.experiments.sweep import SweepParameters
from colmap_holdout.experiments.variant_pipeline import (
    camera_setup,
    extract,
    extraction_key,
    match,
)
from colmap_holdout.experiments.variant_sweep import (
    VariantSettings,
    execute_variants,
    plan_variants,
    resolve_variant_input,
)
from colmap_holdout.experiments.variants import DEFAULT_VARIANTS
from colmap_holdout.io.reconstruct import incremental_options
from colmap_holdout.remap.mapping import colmap_log_level

REPO = Path(__file__).resolve().parent.parent
IMAGES = REPO.parent / "shared" / "data" / "temple_ring" / "images"
SEED = 42
TARGET = 1.05


def bare_round(images: Path, scratch: Path) -> dict[str, float]:
    """The five variants by hand; seconds per stage (extraction once per distinct option set)."""
    camera = camera_setup(None)
    times = {"extract": 0.0, "copy": 0.0, "match": 0.0, "map": 0.0}
    extracted: dict[str, Path] = {}
    started = time.perf_counter()
    for variant in DEFAULT_VARIANTS:
        key = extraction_key(variant, camera)
        if key not in extracted:
            t = time.perf_counter()
            extracted[key] = scratch / f"{key}.db"
            extract(extracted[key], images, variant, camera, 1)
            times["extract"] += time.perf_counter() - t
        folder = scratch / variant.name
        (folder / "sparse").mkdir(parents=True)
        t = time.perf_counter()
        shutil.copyfile(extracted[key], folder / "database.db")
        times["copy"] += time.perf_counter() - t
        t = time.perf_counter()
        match(folder / "database.db", variant, SEED)
        times["match"] += time.perf_counter() - t
        t = time.perf_counter()
        options = incremental_options(SEED, 1)
        options.triangulation.random_seed = SEED
        pycolmap.incremental_mapping(folder / "database.db", images, folder / "sparse", options=options)
        times["map"] += time.perf_counter() - t
    times["wall"] = time.perf_counter() - started
    times["n_extractions"] = len(extracted)
    return times


def sweep_round(images: Path, scratch: Path) -> dict[str, float]:
    """The library's variant sweep of the same five variants; its wall time and stage totals."""
    params = SweepParameters(mode="variants", levels=(), seed=SEED, threads=1)
    started = time.perf_counter()
    plan = plan_variants(resolve_variant_input(None, None, images), params, VariantSettings(), scratch / "sweep")
    result = execute_variants(plan)
    wall = time.perf_counter() - started
    totals = result.summary["stage_totals_s"]
    statuses = [row["status"] for row in result.rows]
    if any(s not in ("ok", "no_error") for s in statuses):  # no_error: temple has no GNSS, no reference here
        print(f"warning: sweep statuses {statuses}", file=sys.stderr)
    return {"wall": wall, **{key[:-2]: float(value) for key, value in totals.items()},
            "n_extractions": float(result.summary["n_extractions"])}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--images", type=Path, default=IMAGES)
    parser.add_argument("--count", type=int, default=0, help="use only the first N images (0: all)")
    args = parser.parse_args()
    if not args.images.is_dir():
        print(f"skipped: {args.images} not found", file=sys.stderr)
        return 0
    with tempfile.TemporaryDirectory(prefix="bench_variants_images_") as folder:
        images = Path(folder) / "images"
        images.mkdir()
        chosen = sorted(p for p in args.images.iterdir() if p.is_file())
        for path in chosen[:args.count] if args.count else chosen:
            (images / path.name).symlink_to(path.resolve())
        return run_rounds(images, args.rounds)


def run_rounds(images: Path, count: int) -> int:
    """Interleaved bare and sweep rounds, then the figures and ratios."""
    ratios, shares, rounds = [], [], []
    with colmap_log_level(2):
        for index in range(count):
            with tempfile.TemporaryDirectory(prefix="bench_variants_") as tmp:
                scratch = Path(tmp)
                (scratch / "bare").mkdir()
                order = ("bare", "sweep") if index % 2 == 0 else ("sweep", "bare")
                measured = {}
                for kind in order:
                    run = bare_round if kind == "bare" else sweep_round
                    measured[kind] = run(images, scratch / kind if kind == "bare" else scratch)
            bare, sweep = measured["bare"], measured["sweep"]
            build = sweep["wall"] - sweep["evaluate"]
            ratio = build / bare["wall"]
            inside = sweep["extract"] + sweep["match"] + sweep["map"]
            shares.append((build - inside) / inside)
            ratios.append(ratio)
            rounds.append((bare, sweep))
            print(f"round {index + 1}: bare {bare['wall']:.2f} s (extract {bare['extract']:.2f}, copy "
                  f"{bare['copy']:.3f}, match {bare['match']:.2f}, map {bare['map']:.2f}; "
                  f"{bare['n_extractions']:.0f} extractions) | sweep {sweep['wall']:.2f} s (extract "
                  f"{sweep['extract']:.2f}, copy {sweep['copy']:.3f}, match {sweep['match']:.2f}, map "
                  f"{sweep['map']:.2f}, evaluate {sweep['evaluate']:.2f}; {sweep['n_extractions']:.0f} "
                  f"extractions) | build/bare {ratio:.3f}x | machinery {100 * shares[-1]:.2f}% of its pycolmap time")
    median = statistics.median(ratios)
    print(f"overhead: sweep build time / bare pycolmap calls = {median:.3f}x (median of {len(ratios)} rounds; "
          f"target <= {TARGET}x): {'OK' if median <= TARGET else 'OVER'}; per-round {min(ratios):.3f}.."
          f"{max(ratios):.3f}x")
    share = statistics.median(shares)
    print(f"overhead within the sweep: (build - pycolmap stages) / pycolmap stages = {100 * share:.2f}% "
          f"(median of {len(shares)} rounds; 1.05x target: {'OK' if 1 + share <= TARGET else 'OVER'})")
    bare, sweep = rounds[-1]
    stages = sweep["extract"] + sweep["copy"] + sweep["match"] + sweep["map"]
    budget = bare["extract"] + bare["match"] + bare["map"]
    per_extraction = bare["extract"] / bare["n_extractions"]
    unshared = per_extraction * len(DEFAULT_VARIANTS) + bare["match"] + bare["map"]
    print(f"cache: sweep stages {stages:.2f} s (extract + copy + match + map) vs distinct extractions + "
          f"matchings + mappings {budget:.2f} s = {stages / budget:.3f}x; {sweep['n_extractions']:.0f} "
          f"extractions for {len(DEFAULT_VARIANTS)} variants; without sharing about {unshared:.2f} s "
          f"({unshared / budget:.2f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
