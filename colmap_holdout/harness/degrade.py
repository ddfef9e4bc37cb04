"""The degradation harness (SPEC "Degradation harness"): pruned and corrupted database copies.

Both functions read the input database through a read-only connection only, build the
new workspace in a staging folder beside ``output`` and rename it into place at the
end. Each writes a record of what it did (``holdout_subsample.json`` or
``holdout_corrupt.json``) beside the output database.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.random import default_rng
from numpy.typing import NDArray

from colmap_holdout.db import image_ids_by_name, open_readonly, prune_copy, staged_folder
from colmap_holdout.db.connection import database_error
from colmap_holdout.db.copy import copy_database_reading, link_images, open_output
from colmap_holdout.db.schema import read_colmap_database
from colmap_holdout.db.tables import (
    no_verified_pairs,
    require_verified_pairs,
    rewrite_inliers,
    verified_inlier_counts,
    verified_pair_ids,
)
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.opensfm import reject_without_database
from colmap_holdout.io.output import write_json_atomic
from colmap_holdout.io.result import STATUS_OK, Result

DATABASE_NAME = "database.db"
SUBSAMPLE_RECORD = "holdout_subsample.json"
CORRUPT_RECORD = "holdout_corrupt.json"


@dataclass(frozen=True)
class Source:
    """The input of a degradation: a database, and the workspace it came from (if any)."""

    database: Path
    workspace: Path | None = None

    @classmethod
    def resolve(cls, workspace: Path | None, database_path: Path | None) -> Source:
        """``--database_path`` if given, else ``WORKSPACE/database.db`` (an OpenSfM/ODM folder has none)."""
        if database_path is None:
            reject_without_database(workspace, "this command")
            if workspace is None:
                raise BadInputError("give a WORKSPACE folder or --database_path")
            if not workspace.is_dir():
                raise BadInputError(f"workspace not found: {workspace}")
            database_path = workspace / DATABASE_NAME
        if not database_path.is_file():
            raise BadInputError(f"database not found: {database_path}")
        return cls(database_path, workspace)

    def inputs(self) -> dict[str, Any]:
        """The JSON ``inputs`` block."""
        return {"workspace": str(self.workspace) if self.workspace else None, "database": str(self.database),
                "database_bytes": self.database.stat().st_size}


def check_database(source: Source) -> None:
    """Reject a database that is not COLMAP's, or that another process holds locked."""
    with read_colmap_database(source.database):
        pass


def check_input(source: Source) -> tuple[list[str], dict[str, int], int]:
    """Sorted image names, ``name -> id`` and the verified-pair count; rejects unusable input."""
    with read_colmap_database(source.database) as connection:
        ids = image_ids_by_name(connection)
        n_verified = require_verified_pairs(connection, source.database)
    if not ids:
        raise BadInputError(f"the database has no images: {source.database}")
    return sorted(ids), ids, n_verified


# --- D1: sparsity ---------------------------------------------------------------------

def check_every(every: int, offset: int) -> None:
    """``every >= 1`` and ``0 <= offset < every``."""
    if every < 1:
        raise BadInputError(f"--every must be at least 1, got {every}")
    if not 0 <= offset < every:
        raise BadInputError(f"--offset must be in [0, --every), got {offset} with --every {every}")


def subsample_names(names: list[str], every: int, offset: int = 0) -> list[str]:
    """The names at sorted indices ``offset, offset + every, ...``."""
    check_every(every, offset)
    kept = sorted(names)[offset::every]
    if not kept:
        raise BadInputError(f"--offset {offset} keeps no image of {len(names)}")
    return kept


def subsample_workspace(source: Source, output: Path, every: int, offset: int = 0,
                        force: bool = False) -> Result:
    """D1: a new workspace whose database holds every ``every``-th image (name order) and its rows."""
    check_every(every, offset)
    names, ids, n_verified = check_input(source)
    kept = subsample_names(names, every, offset)
    kept_set = set(kept)
    with staged_folder(output, force) as staging:
        counts = prune_copy(source.database, staging / DATABASE_NAME, (ids[name] for name in kept))
        link_images(source.workspace, staging)
        out = open_readonly(staging / DATABASE_NAME)
        try:
            n_verified_out = len(verified_pair_ids(out))
        finally:
            out.close()
        summary = {
            "every": every, "offset": offset, "n_images_input": len(names), "n_images_kept": len(kept),
            "n_verified_pairs_input": n_verified, "n_verified_pairs_kept": n_verified_out,
            "kept": kept, "dropped": [name for name in names if name not in kept_set],
            "rows_by_table": {table: {"input": a, "output": b} for table, (a, b) in counts.items()},
        }
        index = {name: i for i, name in enumerate(names)}
        rows = [{"name": name, "image_id": ids[name], "index": index[name]} for name in kept]
        notes = [] if n_verified_out else ["no verified pair survives the subsample: the mapper has nothing"]
        result = Result("subsample", source.inputs(), {"every": every, "offset": offset}, STATUS_OK, summary,
                        "images", rows, notes)
        write_json_atomic(staging / SUBSAMPLE_RECORD, result.to_dict())
    return result


# --- D2: match corruption -------------------------------------------------------------

def corrupted_count(n_pairs: int, fraction: float) -> int:
    """``round(fraction * P)`` with Python's round-half-to-even."""
    if not 0.0 <= fraction <= 1.0:
        raise BadInputError(f"--fraction must be between 0 and 1, got {fraction}")
    return round(fraction * n_pairs)


def choose_pairs(pair_ids: list[int], fraction: float, seed: int) -> list[int]:
    """``round(fraction * P)`` of the verified pair ids, seeded, in ascending order."""
    if seed < 0:
        raise BadInputError(f"--seed must be non-negative, got {seed}")
    count = corrupted_count(len(pair_ids), fraction)
    ordered = sorted(pair_ids)
    chosen = default_rng(seed).choice(len(ordered), size=count, replace=False)
    return [ordered[int(i)] for i in np.sort(chosen)]


def permute_second_column(flat: NDArray[np.uint32], rng: np.random.Generator) -> int:
    """Shuffle, in place, which keypoint of image 2 each inlier points to; returns how many moved.

    ``flat`` is the blob layout: image 1 and image 2 keypoint indices alternate. The
    generator is consumed exactly as ``rng.permutation`` of the column would consume it.
    With two or more distinct keypoints in the column the result is never the identity.
    """
    second = flat[1::2]
    original = second.copy()
    rng.shuffle(second)
    moved = int(np.count_nonzero(second != original))
    if moved == 0 and len(second) > 1:
        second[:] = np.roll(original, 1)
        moved = int(np.count_nonzero(second != original))
    return moved


@dataclass(frozen=True)
class Corruption:
    """What :func:`corrupt_database` did."""

    n_verified_pairs: int
    n_inlier_matches: int
    chosen: list[int]
    done: list[tuple[int, int, int]]  # (pair, inliers, moved)


def corrupt_database(database: Path, counts: list[tuple[int, int]], fraction: float, seed: int,
                     source: Path) -> Corruption:
    """Shuffle the inliers of ``round(fraction * P)`` verified pairs of ``database``, a copy, in place.

    ``counts`` are its ``(pair_id, inliers)`` from :func:`verified_inlier_counts`, read
    while it was copied. The shuffles come from one generator seeded with ``[seed, 1]``
    (the pair choice uses ``seed``) and consumed in ascending pair order, so the same
    seed gives the same database. Each blob is rewritten in place, one at a time, in one
    transaction without a journal (the staging folder, not SQLite, is the unit of
    atomicity), so memory does not grow with the number of pairs. ``source`` names the
    input in errors.
    """
    if not counts:
        raise no_verified_pairs(source)
    inliers = dict(counts)
    chosen = choose_pairs(list(inliers), fraction, seed)
    rng = default_rng([seed, 1])
    connection = open_output(database)
    try:
        connection.execute("BEGIN")
        moved = rewrite_inliers(connection, [(pair, inliers[pair]) for pair in chosen],
                                lambda flat: permute_second_column(flat, rng))
        connection.execute("COMMIT")
    except sqlite3.Error as exc:
        raise database_error(source, exc, "write the copy of") from exc
    except BadInputError as exc:
        raise BadInputError(f"{exc}: {source}") from exc
    finally:
        connection.close()
    done = [(pair, inliers[pair], n) for pair, n in zip(chosen, moved, strict=True)]
    return Corruption(len(counts), sum(inliers.values()), chosen, done)


def corrupt_workspace(source: Source, output: Path, fraction: float, seed: int, force: bool = False) -> Result:
    """D2: a new workspace whose database has ``round(f * P)`` verified pairs' inliers permuted."""
    corrupted_count(0, fraction)
    if seed < 0:
        raise BadInputError(f"--seed must be non-negative, got {seed}")
    check_database(source)
    with staged_folder(output, force) as staging:
        target = staging / DATABASE_NAME
        counts = copy_database_reading(source.database, target, verified_inlier_counts)
        link_images(source.workspace, staging)
        c = corrupt_database(target, counts, fraction, seed, source.database)
        rows = [{"pair_id": pair, "n_inliers": count, "n_moved": moved} for pair, count, moved in c.done]
        summary = {
            "fraction": fraction, "seed": seed, "n_verified_pairs": c.n_verified_pairs, "n_chosen": len(c.chosen),
            "n_inlier_matches": c.n_inlier_matches, "n_inliers_chosen": sum(count for _, count, _ in c.done),
            "n_inliers_moved": sum(moved for _, _, moved in c.done), "chosen_pair_ids": c.chosen,
        }
        result = Result("corrupt", source.inputs(), {"fraction": fraction, "seed": seed}, STATUS_OK, summary,
                        "pairs", rows)
        write_json_atomic(staging / CORRUPT_RECORD, result.to_dict())
    return result
