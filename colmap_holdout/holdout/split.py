"""The deterministic, seeded hold-out split (SPEC: "Hold-out split")."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from pathlib import Path

from colmap_holdout.errors import BadInputError

DEFAULT_FRACTION = 0.10
DEFAULT_SEED = 42


def split_key(seed: int, name: str) -> str:
    """The sort key of an image: ``sha256(f"{seed}:{name}")`` as a hex digest."""
    return hashlib.sha256(f"{seed}:{name}".encode()).hexdigest()


def holdout_count(n_images: int, fraction: float) -> int:
    """``max(1, round(fraction * N))``, with Python's round-half-to-even."""
    return max(1, round(fraction * n_images))


def hashed_holdout(names: Iterable[str], fraction: float = DEFAULT_FRACTION,
                   seed: int = DEFAULT_SEED) -> list[str]:
    """The held-out names: the first ``holdout_count`` images in hash order."""
    if not 0.0 < fraction < 1.0:
        raise BadInputError(f"--fraction must be between 0 and 1 (exclusive), got {fraction}")
    unique = sorted(set(names))
    if len(unique) < 2:
        raise BadInputError(f"a hold-out split needs at least 2 registered images, got {len(unique)}")
    ordered = sorted(unique, key=lambda name: split_key(seed, name))
    return ordered[: holdout_count(len(unique), fraction)]


def read_holdout_list(path: Path) -> list[str]:
    """Image names from a file, one per line; blank lines and ``#`` comments are skipped."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read --holdout-list {path}: {exc}") from exc
    return [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def explicit_holdout(requested: Sequence[str], registered: Iterable[str]) -> list[str]:
    """Validate an explicit hold-out set against the registered images."""
    registered_set = set(registered)
    chosen = sorted(set(requested))
    if not chosen:
        raise BadInputError("the explicit hold-out set is empty")
    unknown = [name for name in chosen if name not in registered_set]
    if unknown:
        raise BadInputError(
            f"held-out image {unknown[0]!r} is not registered in the scored model"
            + (f" (and {len(unknown) - 1} more)" if len(unknown) > 1 else "")
        )
    if len(chosen) >= len(registered_set):
        raise BadInputError("the explicit hold-out set leaves no retained image")
    return chosen


def choose_holdout(registered: Sequence[str], fraction: float, seed: int,
                   explicit: Sequence[str] = ()) -> list[str]:
    """The explicit set when one is given, otherwise the hashed split."""
    if explicit:
        return explicit_holdout(explicit, registered)
    return hashed_holdout(registered, fraction, seed)
