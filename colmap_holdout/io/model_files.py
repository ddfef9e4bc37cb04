"""Finding and sanity-checking COLMAP model folders before pycolmap reads them."""

from __future__ import annotations

import struct
from pathlib import Path

from colmap_holdout.errors import BadInputError

REQUIRED_STEMS = ("cameras", "images", "points3D")
#: Smallest possible record of each binary file, to reject truncated or garbage counts
#: before pycolmap tries to allocate them.
MIN_RECORD_BYTES = {"cameras": 24, "images": 73, "points3D": 51, "frames": 16, "rigs": 12}


def model_format(folder: Path) -> str | None:
    """``"bin"`` or ``"txt"`` if ``folder`` holds a COLMAP model, else None."""
    for ext in ("bin", "txt"):
        if all((folder / f"{stem}.{ext}").is_file() for stem in REQUIRED_STEMS):
            return ext
    return None


def check_binary_counts(folder: Path) -> None:
    """Reject binary files whose leading record count cannot fit in the file."""
    for stem, min_bytes in MIN_RECORD_BYTES.items():
        path = folder / f"{stem}.bin"
        if not path.is_file():
            continue
        size = path.stat().st_size
        with path.open("rb") as handle:
            head = handle.read(8)
        if len(head) < 8:
            raise BadInputError(f"truncated model file: {path}")
        (count,) = struct.unpack("<Q", head)
        if 8 + count * min_bytes > size:
            raise BadInputError(f"truncated or corrupt model file: {path} (claims {count} records)")


def find_model_folders(sparse: Path) -> list[tuple[int, Path]]:
    """The numbered models under ``sparse/`` (or ``sparse`` itself as model 0), by folder number."""
    if model_format(sparse):
        return [(0, sparse)]
    found = []
    for child in sparse.iterdir():
        if child.is_dir() and child.name.isdigit() and model_format(child):
            found.append((int(child.name), child))
    return sorted(found)
