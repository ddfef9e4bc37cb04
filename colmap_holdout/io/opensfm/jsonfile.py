"""Reading a delivery's JSON files: orjson when it is installed, the standard parser otherwise.

orjson parses a large reconstruction.json two to three times faster and gives the same
objects; a document it refuses (NaN or Infinity, which Python's json writes and reads,
integers beyond 64 bits, a byte-order mark, invalid UTF-8, a syntax error) is handed to
the standard parser, which reads it or names the error exactly as it always has. While a
delivery is read (:func:`colmap_holdout.io.opensfm.read_delivery`), the cyclic garbage collector
is paused by :func:`paused_gc`: building hundreds of thousands
of dicts and lists would otherwise make it walk the growing tree again and again (it
frees nothing there, since a parsed document holds no cycles), which costs more than the
parse itself.
"""

from __future__ import annotations

import gc
import importlib
import importlib.util
import json
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from colmap_holdout.errors import BadInputError

#: orjson's module when it is installed (without it, the standard parser reads every file alike, only slower).
ORJSON: Any = importlib.import_module("orjson") if importlib.util.find_spec("orjson") is not None else None


@contextmanager
def paused_gc() -> Iterator[None]:
    """The cyclic garbage collector off for the block (reference counting still frees everything)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def standard_json(data: bytes, path: Path) -> Any:
    """``data`` by Python's json, read as ``Path.read_text`` would give it; bad input names the place."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BadInputError(f"cannot read {path}: {exc}") from exc
    text = text.replace("\r\n", "\n").replace("\r", "\n")  # read_text's universal newlines
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise BadInputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}); "
                            "truncated?") from None


def parse_json(data: bytes, path: Path) -> Any:
    """The document in ``data``: orjson's parse when it accepts it, else the standard one."""
    if ORJSON is not None:
        try:
            return ORJSON.loads(data)
        except ORJSON.JSONDecodeError:
            pass  # the standard parser reads it (NaN, big integers) or names the error
    return standard_json(data, path)


def read_json(path: Path) -> Any:
    """A JSON file; unreadable or malformed is bad input naming the file and the place."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise BadInputError(f"cannot read {path}: {exc}") from exc
    return parse_json(data, path)
