"""JSON output: one row per line through json's C encoder, the same text as encoding row by row."""

from __future__ import annotations

import json
import math
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from colmap_holdout.io.output import ROW_ENCODER, encode_rows, to_json
from colmap_holdout.io.result import json_safe


def row_by_row(rows: list[dict[str, Any]]) -> str:
    return ",\n".join(f"    {ROW_ENCODER.encode(row)}" for row in rows)


TRICKY_ROWS = [
    [{"pair_id": 1, "n_moved": 0}],
    [{"name": "a}, {b"}, {"name": "c"}],  # the row boundary inside a string
    [{"name": '"}, {"'}, {"n": 1}],  # ... next to escaped quotes
    [{"nested": [{"x": 1}, {"y": 2}]}, {"z": None}],  # ... inside a nested value
    [{"empty": {}}, {}, {"unicode": "Brighton \u00e9 \u2192"}],
    [{"f": 0.1, "b": True, "none": None}] * 3,
]


def test_tricky_rows_encode_as_row_by_row() -> None:
    for rows in TRICKY_ROWS:
        assert encode_rows(rows) == row_by_row(rows)
        assert [json.loads(line.rstrip(",")) for line in encode_rows(rows).splitlines()] == rows


scalars = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False, allow_infinity=False),
                    st.text(alphabet="{}[], \":ab\\\u00e9", max_size=12))
rows_strategy = st.lists(st.dictionaries(st.text(alphabet="{}, \"k", max_size=4), scalars, max_size=4),
                         min_size=1, max_size=6)


@settings(max_examples=300, deadline=None)
@given(rows_strategy)
def test_any_rows_encode_as_row_by_row(rows: list[dict[str, Any]]) -> None:
    assert encode_rows(rows) == row_by_row(rows)


def test_document_round_trips_with_rows_one_per_line() -> None:
    rows = [{"pair_id": 2147483649 + i, "n_inliers": 10 * i, "n_moved": i} for i in range(500)]
    document = {"schema_version": "1.0", "summary": {"chosen_pair_ids": [r["pair_id"] for r in rows]}, "pairs": rows}
    text = to_json(document)
    assert json.loads(text) == document
    lines = text.splitlines()
    assert lines[lines.index('  "pairs": [') + 1] == '    {"pair_id": 2147483649, "n_inliers": 0, "n_moved": 0},'


def test_json_safe_replaces_non_finite_floats_and_keys_in_flat_rows() -> None:
    assert json_safe({"a": 1, "b": "x", "c": None, "d": True}) == {"a": 1, "b": "x", "c": None, "d": True}
    assert json_safe({"a": math.nan, "b": -math.inf, "c": 2.5}) == {"a": None, "b": None, "c": 2.5}
    assert json_safe({1: 2, "k": [math.inf, 3]}) == {"1": 2, "k": [None, 3]}
    row = {"a": 1}
    assert json_safe(row) == row and json_safe(row) is not row  # a copy: the caller's row is never aliased
