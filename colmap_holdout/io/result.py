"""The one result container every command returns, and its JSON form (SPEC "JSON field names")."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pycolmap

from colmap_holdout.meta import CAVEAT, __version__

SCHEMA_VERSION = "1.0"
TOOL_NAME = "colmap-holdout"

STATUS_OK = "ok"
STATUS_NO_EVALUABLE = "no_evaluable_views"
STATUS_ERROR = "error"


def tool_info() -> dict[str, str]:
    """Name and versions of the tool and of pycolmap."""
    return {"name": TOOL_NAME, "version": __version__, "pycolmap": str(pycolmap.__version__)}


PLAIN_TYPES = frozenset({int, str, bool, type(None)})
KEY_TYPES = frozenset({str})


def json_safe(value: Any) -> Any:
    """Replace non-finite floats with None, recursively, so the JSON is strict."""
    if type(value) in PLAIN_TYPES:
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        if PLAIN_TYPES.issuperset(map(type, value.values())) and KEY_TYPES.issuperset(map(type, value)):
            return dict(value)  # a flat row of plain values (checked at C speed): nothing to replace
        return {str(k): v if type(v) in PLAIN_TYPES else json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [v if type(v) in PLAIN_TYPES else json_safe(v) for v in value]
    return value


@dataclass
class Result:
    """Info, summary and per-item rows of one command run."""

    command: str
    inputs: dict[str, Any]
    parameters: dict[str, Any]
    status: str
    summary: dict[str, Any]
    rows_key: str
    rows: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The stable JSON document."""
        document = {
            "schema_version": SCHEMA_VERSION,
            "tool": tool_info(),
            "command": self.command,
            "inputs": self.inputs,
            "parameters": self.parameters,
            "status": self.status,
            "summary": self.summary,
            self.rows_key: self.rows,
            "caveat": CAVEAT,
            "notes": self.notes,
        }
        return dict(json_safe(document))
