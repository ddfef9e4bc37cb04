"""sha256 of every input file a check read (the delivery's models, database, GNSS and GCP files)."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path


def sha256_file(path: Path) -> str:
    """The hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def input_hashes(model_folders: Iterable[Path], database_path: Path | None,
                 extra: Iterable[Path | None] = ()) -> dict[str, str]:
    """sha256 of every file of every model, the database (and its WAL) and the GNSS/GCP files."""
    paths: list[Path] = []
    for folder in model_folders:
        paths += sorted(p for p in folder.iterdir() if p.is_file())
    if database_path is not None:
        paths.append(database_path)
        wal = database_path.with_name(database_path.name + "-wal")
        if wal.is_file():
            paths.append(wal)
    paths += [p for p in extra if p is not None and p.is_file()]
    return {str(path.resolve()): sha256_file(path) for path in paths}
