"""The one tolerant comparison of numbers that come out of an optimiser.

Bundle adjustment, mapping, PnP refinement and LAPACK are repeatable on one machine but
not across CPUs: Eigen, Ceres and OpenBLAS choose their SIMD kernels (AVX2, AVX-512) per
machine, so the last bits of their floats differ. Measured on AVX-512 machines against
outputs kept on another: in ``remap --train-only``'s ``stability.json`` 77 floats differ, by
at most 1.6e-8 absolute and 4.7e-6 relative (the components of a near-identity Sim3
rotation, about 3e-3 in size); its per-image errors by about 1e-11 relative. The other kept
outputs matched to the byte there.

Two floats are equal when ``|a - b| <= ABS_TOL + REL_TOL * max(|a|, |b|)``:
- ``REL_TOL = 1e-6``: 1e5 times the relative difference seen between machines on the
  per-image errors, and a thousand times finer than the 1e-3 difference a change of
  behaviour makes (``tests/test_tolerance.py`` plants one).
- ``ABS_TOL = 1e-7``: for the quantities that sit near zero, such as the components of a
  near-identity rotation (unit quaternion) or of a near-zero translation, whose relative
  difference means nothing: six times the 1.6e-8 seen. 1e-7 of a degree, metre or unit
  quaternion is far below any figure the tool reports (it rounds to 1e-4 and coarser).
  (The issue's suggested 1e-9 would have failed the measured 1.6e-8.)

Everything else must be equal exactly: the same keys in the same order, the same strings,
ints, booleans and nulls, lists of the same length. A failure names the first path that
differs and both values.
"""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

REL_TOL = 1e-6
ABS_TOL = 1e-7


def floats_close(a: float, b: float, rel: float = REL_TOL, abs_: float = ABS_TOL) -> bool:
    """True when two floats agree within the stated tolerance (NaN equals NaN, infinities exactly)."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= abs_ + rel * max(abs(a), abs(b))


def first_difference(fresh: Any, kept: Any, path: str = "$", rel: float = REL_TOL,
                     abs_: float = ABS_TOL) -> str | None:
    """Where ``fresh`` first differs from ``kept`` (``path: fresh != kept``), None when they agree."""
    if isinstance(kept, bool) or isinstance(fresh, bool) or kept is None or fresh is None:
        same = type(fresh) is type(kept) and fresh == kept
    elif isinstance(kept, float) or isinstance(fresh, float):
        numbers = all(isinstance(v, int | float) for v in (fresh, kept))
        same = numbers and floats_close(float(fresh), float(kept), rel, abs_)
    elif isinstance(kept, dict):
        if not isinstance(fresh, dict) or list(fresh) != list(kept):
            return f"{path}: keys {_short(list(fresh) if isinstance(fresh, dict) else fresh)} != {_short(list(kept))}"
        for key in kept:
            found = first_difference(fresh[key], kept[key], f"{path}.{key}", rel, abs_)
            if found is not None:
                return found
        return None
    elif isinstance(kept, list):
        if not isinstance(fresh, list) or len(fresh) != len(kept):
            return f"{path}: {_short(fresh)} != {_short(kept)} (lengths differ)"
        for index, (a, b) in enumerate(zip(fresh, kept, strict=True)):
            found = first_difference(a, b, f"{path}[{index}]", rel, abs_)
            if found is not None:
                return found
        return None
    else:
        same = type(fresh) is type(kept) and fresh == kept
    return None if same else f"{path}: {fresh!r} != {kept!r}"


def _short(value: Any, limit: int = 200) -> str:
    """A value's repr, cut to ``limit`` characters for a readable failure."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}..."


def assert_same_data(fresh: Any, kept: Any, what: str = "output") -> None:
    """Fail with the first differing path and both values unless ``fresh`` equals ``kept`` as data."""
    found = first_difference(fresh, kept)
    assert found is None, f"{what} differs at {found} (fresh != kept; tolerance rel {REL_TOL}, abs {ABS_TOL})"


def csv_cell(text: str) -> Any:
    """A CSV cell as the value it holds: int, float, or the string itself."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            continue
    return text


def parse_output(name: str, text: str) -> Any:
    """A kept output file as data: JSON as parsed, a CSV as its rows of typed cells."""
    if name.endswith(".csv"):
        return [{key: csv_cell(value) for key, value in row.items()} for row in csv.DictReader(io.StringIO(text))]
    return json.loads(text)
