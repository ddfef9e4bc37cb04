"""Atomic, durable, overwrite-safe writing of result files (SPEC "Outputs").

Every output goes to a temporary file beside its destination, is fsynced, renamed into
place, and its folder is fsynced after the rename: after a power cut the destination holds
either the previous file or the complete new one, and the new one is there once the call
has returned. Folders (new workspaces) are fsynced as a whole by :func:`fsync_tree` before
they are renamed into place (``db/copy.py``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from colmap_holdout.durable import write_atomic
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


def write_text_atomic(path: Path, text: str) -> None:
    """Write UTF-8 text atomically and durably (see :func:`write_atomic`)."""
    data = text.encode("utf-8")
    write_atomic(path, lambda handle: handle.write(data))


def write_json_atomic(path: Path, document: dict[str, Any]) -> None:
    """Write a JSON document atomically."""
    write_text_atomic(path, to_json(document))
