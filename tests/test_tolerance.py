"""The tolerant comparison catches a change of behaviour and ignores the last bits.

A difference planted in one float of a kept output (in tmp_path) fails at 1e-3 relative,
naming the path, and passes at 1e-10; anything that is not a float must match exactly.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from tolerance import assert_same_data, first_difference, parse_output

KEPT = Path(__file__).resolve().parent / "golden" / "outputs"


def planted(tmp_path: Path, name: str, relative: float) -> tuple[Any, Any]:
    """The kept ``stability.json`` and a copy written to tmp_path with one float scaled by ``1 + relative``."""
    kept = parse_output(name, (KEPT / name).read_text())
    changed = json.loads(json.dumps(kept))
    changed["summary"]["median_rot_err_deg"] *= 1 + relative
    copy = tmp_path / name
    copy.write_text(json.dumps(changed, indent=2))
    return parse_output(name, copy.read_text()), kept


def test_a_planted_difference_of_1e_3_fails_and_names_the_path(tmp_path: Path) -> None:
    fresh, kept = planted(tmp_path, "stability.json", 1e-3)
    with pytest.raises(AssertionError, match=r"\$\.summary\.median_rot_err_deg: "):
        assert_same_data(fresh, kept, "stability.json")
    found = first_difference(fresh, kept)
    assert found is not None and str(kept["summary"]["median_rot_err_deg"]) in found


def test_a_difference_of_1e_10_passes(tmp_path: Path) -> None:
    fresh, kept = planted(tmp_path, "stability.json", 1e-10)
    assert fresh["summary"]["median_rot_err_deg"] != kept["summary"]["median_rot_err_deg"]
    assert_same_data(fresh, kept, "stability.json")


def test_the_sim3_rotation_difference_seen_across_cpus_passes() -> None:
    kept = parse_output("stability.json", (KEPT / "stability.json").read_text())
    fresh = json.loads(json.dumps(kept))
    fresh["summary"]["sim3"]["rotation_xyzw"][0] += 1e-8  # measured between an AVX2 and an AVX-512 machine
    assert_same_data(fresh, kept)


@pytest.mark.parametrize(("fresh", "kept", "where"), [
    ({"a": 1, "b": 2}, {"b": 2, "a": 1}, "$: keys"),
    ({"a": "x"}, {"a": "y"}, "$.a: 'x' != 'y'"),
    ({"a": 3}, {"a": 4}, "$.a: 3 != 4"),
    ({"a": True}, {"a": 1}, "$.a: True != 1"),
    ({"a": None}, {"a": 0.0}, "$.a: None != 0.0"),
    ({"a": [1.0, 2.0]}, {"a": [1.0]}, "$.a: "),
    ({"a": [{"b": 1.0}]}, {"a": [{"b": 1.1}]}, "$.a[0].b: 1.0 != 1.1"),
    ([{"x": 1}], [{"x": "1"}], "$[0].x: 1 != '1'"),
])
def test_everything_but_floats_must_match_exactly(fresh: Any, kept: Any, where: str) -> None:
    found = first_difference(fresh, kept)
    assert found is not None and found.startswith(where), found


def test_csv_cells_are_typed() -> None:
    rows = parse_output("t.csv", "level,confidence,name\n2,0.5,a\n3,,b\n")
    assert rows == [{"level": 2, "confidence": 0.5, "name": "a"}, {"level": 3, "confidence": "", "name": "b"}]
