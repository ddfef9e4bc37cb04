"""Atomic, durable, overwrite-safe writing of result files (SPEC "Outputs").

Every output goes to a temporary file beside its destination, is fsynced, renamed into
place, and its folder is fsynced after the rename: after a power cut the destination holds
either the previous file or the complete new one, and the new one is there once the call
has returned. Folders (new workspaces) are fsynced as a whole by :func:`fsync_tree` before
they are renamed into place (``db/copy.py``).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from colmap_holdout.errors import BadInputError

#: One compact, strict encoder for table rows (json.dumps would build one per call).
ROW_ENCODER = json.JSONEncoder(allow_nan=False)


def is_row_list(value: Any) -> bool:
    """A list of flat records (the per-view, per-image or per-level table of a result)."""
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


#: What json's C encoder writes between two rows of a table, and between them on separate lines.
ROW_BOUNDARY = "}, {"
LINE_BOUNDARY = "},\n    {"


def encode_rows(rows: list[dict[str, Any]]) -> str:
    """A table's rows, one compact JSON object per line, indented by four spaces.

    The whole table goes through json's C encoder in one call, and is then split at
    the row boundaries. The split is trusted only when it finds exactly one boundary
    between each two rows, which no row then contains (not in a string, not in a
    nested value); otherwise each row is encoded on its own.
    """
    pieces = ROW_ENCODER.encode(rows)[1:-1].split(ROW_BOUNDARY)
    if len(pieces) == len(rows):
        return "    " + LINE_BOUNDARY.join(pieces)
    return ",\n".join(f"    {ROW_ENCODER.encode(row)}" for row in rows)


def to_json(document: dict[str, Any]) -> str:
    """Deterministic JSON text, fields in schema order, indented, one table row per line.

    Rows are encoded by json's C encoder, one line each: indenting thousands of rows
    field by field takes json's pure-Python path and is ~10x slower.
    """
    parts = []
    for key, value in document.items():
        if is_row_list(value):
            text = f"[\n{encode_rows(value)}\n  ]"
        else:
            text = json.dumps(value, indent=2, allow_nan=False).replace("\n", "\n  ")
        parts.append(f"  {json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


def resolve_output(default: Path, explicit: Path | None, force: bool) -> Path:
    """The path to write: the default is replaced on rerun; an explicit one needs ``--force``."""
    if explicit is None:
        return default
    if (explicit.exists() or explicit.is_symlink()) and not force:
        raise BadInputError(f"output exists: {explicit} (use --force to replace it)")
    return explicit


def current_umask() -> int:
    """The process umask (read by setting it, then restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def fsync_folder(folder: Path) -> None:
    """fsync a folder, so that the names created, renamed or removed in it survive a power cut."""
    descriptor = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def fsync_file(path: Path) -> None:
    """fsync a file's content (written by someone else: SQLite, pycolmap, shutil)."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def fsync_tree(root: Path) -> None:
    """fsync every regular file under ``root``, then every folder, bottom up, ``root`` last.

    Symlinks are not followed (a link's own name is covered by its folder's fsync). Call it
    on a finished staging folder before renaming it into place, then fsync the parent.
    """
    for folder, _subfolders, files in os.walk(root, topdown=False):
        for name in files:
            path = Path(folder) / name
            if not path.is_symlink():
                fsync_file(path)
        fsync_folder(Path(folder))


def write_atomic(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """``write`` a temporary file in the same folder; fsync it, rename it over ``path``, fsync the folder.

    A symlink at ``path`` is replaced, never followed, so nothing is written outside
    the chosen folder.
    """
    folder = path.parent
    if not folder.is_dir():
        raise BadInputError(f"output folder does not exist: {folder}")
    descriptor, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(descriptor, 0o666 & ~current_umask())  # mkstemp's 0600 would hide results from the team
        with os.fdopen(descriptor, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
        fsync_folder(folder)
    except OSError as exc:
        Path(temporary).unlink(missing_ok=True)
        raise BadInputError(f"cannot write {path}: {exc.strerror or exc}") from exc
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """Write UTF-8 text atomically and durably (see :func:`write_atomic`)."""
    data = text.encode("utf-8")
    write_atomic(path, lambda handle: handle.write(data))


def write_json_atomic(path: Path, document: dict[str, Any]) -> None:
    """Write a JSON document atomically."""
    write_text_atomic(path, to_json(document))
