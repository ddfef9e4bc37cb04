"""Reading sweep tables: captures, missing cells, and every kind of bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.stats.table import load_captures, require_columns


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_one_capture_per_file_named_by_stem(tmp_path: Path) -> None:
    table = write(tmp_path / "brighton.csv", "\ufefflevel, confidence ,error_m\n1,1.0,0.5\n2,,0.7\n\n3,nan,inf\n")
    (capture,) = load_captures([table])
    assert capture.name == "brighton" and capture.n_rows == 3 and capture.header == ("level", "confidence", "error_m")
    values = capture.numeric("confidence")
    assert values[0] == 1.0 and math.isnan(values[1]) and math.isnan(values[2])
    assert math.isnan(capture.numeric("error_m")[2])


def test_capture_column_splits_a_table(tmp_path: Path) -> None:
    table = write(tmp_path / "all.csv", "capture;level;error_m\nA;1;0.5\nB;1;2\nA;2;0.6\n;3;1\n")
    captures = load_captures([table])
    assert [(c.name, c.n_rows) for c in captures] == [("A", 2), ("B", 1), ("all", 1)]


def test_clashing_stems_take_the_folder_name(tmp_path: Path) -> None:
    first = write(tmp_path / "brighton" / "sweep.csv", "level,error_m\n1,0.5\n")
    second = write(tmp_path / "temple" / "sweep.csv", "level,error_m\n1,0.5\n")
    assert [c.name for c in load_captures([first, second])] == ["brighton/sweep", "temple/sweep"]


@pytest.mark.parametrize(("text", "message"), [
    ("", "empty table"),
    ("level,error_m\n", "no rows"),
    ("level,error_m,level\n1,2,3\n", "duplicate column 'level'"),
    ("level,error_m\n1,2,3\n", ":2: 3 cells for 2 columns"),
])
def test_malformed_tables(tmp_path: Path, text: str, message: str) -> None:
    table = write(tmp_path / "t.csv", text)
    with pytest.raises(BadInputError, match=message):
        load_captures([table])


def test_missing_file_column_and_non_numeric(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="table not found"):
        load_captures([tmp_path / "absent.csv"])
    (capture,) = load_captures([write(tmp_path / "t.csv", "level,error_m\n1,0.5\n2,big\n")])
    with pytest.raises(BadInputError, match="no column 'confidence'"):
        require_columns([capture], ["confidence"])
    with pytest.raises(BadInputError, match=r"t.csv:3: column 'error_m' is not numeric: 'big'"):
        capture.numeric("error_m")
