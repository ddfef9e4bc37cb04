"""The fast parsers of a delivery (orjson, pyarrow's CSV reader) give the tables the standard ones give.

pyarrow reads a plainly well-formed tracks.csv; on anything it would read differently from
numpy it declines and the numpy parser reads the file (with its errors). Each case below
either gives numpy's rows exactly or is declined; the common ones are really read by pyarrow.
"""

from __future__ import annotations

import gc
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import require_data
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from opensfm_writer import write_dataset, write_odm_project

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.opensfm import jsonfile
from colmap_holdout.io.opensfm.jsonfile import paused_gc, read_json, standard_json
from colmap_holdout.io.opensfm.tracks import TrackRows, arrow_rows, numpy_rows, positions_in
from colmap_holdout.io.workspace import Workspace, load_workspace
from colmap_holdout.sample import sample_workspace

HEADER = b"OPENSFM_TRACKS_VERSION_v2\n"


def line(image: bytes = b"a.jpg", track: bytes = b"1", x: bytes = b"0.5", y: bytes = b"0.25") -> bytes:
    return b"\t".join([image, track, b"0", x, y, b"0.001", b"1", b"2", b"3", b"-1", b"-1"]) + b"\n"


#: Files pyarrow reads (the common shapes of real files, and a few odd but unambiguous ones).
READ_BY_ARROW = {
    "plain": HEADER + line() + line(b"b.jpg", b"2"),
    "string_track_ids": HEADER + line(track=b"t1") + line(track=b"2"),
    "zero_padded_track": HEADER + line(track=b"007") + line(track=b"-0"),
    "hex_track_id": HEADER + line(track=b"0x10"),  # text to numpy; pyarrow would read 16 as an integer
    "spaced_track": HEADER + line(track=b" 5"),
    "nan_and_inf": HEADER + line(x=b"nan", y=b"-Infinity"),
    "exponents": HEADER + line(x=b"1e-3", y=b"1E400"),
    "blank_line": HEADER + line() + b"\n" + line(b"b.jpg"),
    "spaces_in_name": HEADER + line(image=b" a b.jpg "),
    "quotes_in_name": HEADER + line(image=b'"a".jpg'),
    "utf8_name": HEADER + line(image="é.jpg".encode()),
    "no_final_newline": HEADER + line()[:-1],
    "v1": b"OPENSFM_TRACKS_VERSION_v1\na.jpg\t1\t0\t0.5\t0.25\t0.001\t1\t2\t3\n",
}
#: Files pyarrow declines: numpy reads them or names the bad line.
DECLINED = {
    "signed_track": HEADER + line(track=b"+5"),
    "huge_track": HEADER + line(track=b"99999999999999999999"),
    "empty_x": HEADER + line(x=b""),
    "latin1_name": HEADER + line(image=b"\xe9.jpg"),
    "short_line": HEADER + line() + b"a.jpg\t1\t0\t0.5\n",
    "long_line": HEADER + line()[:-1] + b"\tx\n",
    "nul_byte": HEADER + line(image=b"a\x00.jpg"),
    "v1_rows_in_v2": HEADER + b"a.jpg\t1\t0\t0.5\t0.25\t0.001\t1\t2\t3\n",
    "hex_float": HEADER + line(x=b"0x1p3"),
    "only_blank_lines": HEADER + b"\n\n",
}


def columns_of(data: bytes) -> int:
    return 11 if data.startswith(HEADER) else 9


def rows_as_records(rows: TrackRows) -> list[tuple[str, str, str, str]]:
    """Each row as (image, track, x, y), the floats as exact hex."""
    tracks = rows.track_ids if isinstance(rows.track_ids, list) else [str(v) for v in rows.track_ids.to_pylist()]
    return [(rows.image_names[i], tracks[t], float(x).hex(), float(y).hex())
            for i, t, (x, y) in zip(rows.image_codes, rows.track_codes, rows.xy, strict=True)]


def numpy_outcome(data: bytes) -> list[tuple[str, str, str, str]] | str:
    try:
        return rows_as_records(numpy_rows(data.partition(b"\n")[2], columns_of(data), Path("tracks.csv"),
                                          data.partition(b"\n")[0].strip(), None))
    except BadInputError as exc:
        return f"bad input: {exc}"


@pytest.mark.parametrize("name", sorted(READ_BY_ARROW))
def test_arrow_reads_what_numpy_reads(name: str) -> None:
    pytest.importorskip("pyarrow")
    data = READ_BY_ARROW[name]
    fast = arrow_rows(data, columns_of(data))
    assert fast is not None, "pyarrow declined a well-formed file"
    assert rows_as_records(fast) == numpy_outcome(data)


@pytest.mark.parametrize("name", sorted(DECLINED))
def test_arrow_declines_what_it_would_read_otherwise(name: str) -> None:
    pytest.importorskip("pyarrow")
    data = DECLINED[name]
    assert arrow_rows(data, columns_of(data)) is None


FIELD = st.sampled_from([b"a.jpg", b"b c.jpg", b"", b"1", b"+1", b" 2", b"007", b"-3", b"x1", b"1.5", b"nan",
                         b"inf", b"1e5", b".5", b"5.", b" 0.5", b"\xc3\xa9", b"\xe9", b"1_0", b"0x10", b"\"q\""])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(FIELD, FIELD, FIELD, FIELD, st.booleans()), min_size=1, max_size=6))
def test_arrow_agrees_with_numpy_or_declines(fields: list[tuple[bytes, bytes, bytes, bytes, bool]]) -> None:
    pytest.importorskip("pyarrow")
    data = HEADER + b"".join(line(*row[:4]) + (b"\n" if row[4] else b"") for row in fields)
    fast = arrow_rows(data, 11)
    if fast is not None:
        assert rows_as_records(fast) == numpy_outcome(data)


def tables_of(workspace: Workspace) -> list[np.ndarray]:
    assert workspace.delivery is not None and workspace.delivery.tables is not None
    observations, points = workspace.delivery.tables
    poses = [workspace.reconstruction.image(i).cam_from_world().matrix()
             for i in sorted(workspace.reconstruction.reg_image_ids())]
    return [observations.image_ids, observations.point_ids, observations.xy, points.ids, points.xyz, np.array(poses),
            np.array(sorted((k, *span) for k, span in observations.spans.items()))]


def without_optional_parsers(monkeypatch: pytest.MonkeyPatch) -> None:
    """As if neither orjson nor pyarrow were installed."""
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setattr(jsonfile, "ORJSON", None)


@pytest.mark.parametrize("kind", ["opensfm", "odm"])
def test_tables_are_equal_with_and_without_the_fast_parsers(kind: str, tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pyarrow")
    pytest.importorskip("orjson")
    reconstruction = load_workspace(sample_workspace()).reconstruction
    if kind == "odm":
        root = write_odm_project(reconstruction, tmp_path / "p")
        tracks = root / "opensfm" / "tracks.csv"
    else:
        write_dataset(reconstruction, tmp_path / "d")
        root, tracks = tmp_path / "d", tmp_path / "d" / "tracks.csv"
    assert arrow_rows(tracks.read_bytes(), 11) is not None  # the fast path is the one taken
    fast = tables_of(load_workspace(root))
    with monkeypatch.context() as patch:
        without_optional_parsers(patch)
        slow = tables_of(load_workspace(root))
    assert len(fast[0]) == reconstruction.compute_num_observations()
    for got, expected in zip(fast, slow, strict=True):
        assert got.dtype == expected.dtype and np.array_equal(got, expected)


def test_berlin_tables_are_equal_with_and_without_the_fast_parsers(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pyarrow")
    data = require_data("opensfm_berlin")
    fast = tables_of(load_workspace(data))
    with monkeypatch.context() as patch:
        without_optional_parsers(patch)
        slow = tables_of(load_workspace(data))
    assert len(fast[0]) == 3082
    for got, expected in zip(fast, slow, strict=True):
        assert np.array_equal(got, expected)


DOCUMENTS: list[Any] = [
    [{"cameras": {"c": {"focal": 0.85, "width": 4000}}, "shots": {"a.jpg": {"rotation": [0.1, -2e-17, 3.0]}}}],
    {"floats": [0.1, 1e-320, 5e-324, 1.7976931348623157e308, -0.0, 123456789.123456789, 2.5e-8]},
    {"ints": [0, -1, 2**63 - 1, -(2**63)], "unicode": "é\u2603\U0001f600", "escaped": "a\"b\\c\n", "nested": [[[]]]},
]


@pytest.mark.parametrize("document", DOCUMENTS)
def test_orjson_and_the_standard_parser_give_the_same_objects(document: Any, tmp_path: Path) -> None:
    orjson = pytest.importorskip("orjson")
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(document))
    parsed = read_json(path)
    assert parsed == json.loads(path.read_text()) == orjson.loads(path.read_bytes())
    assert json.dumps(parsed) == json.dumps(document)  # the same floats to the last bit, the same key order


@pytest.mark.parametrize("keys", [["7", "007", "-0", "0", "12", "x"], ["9999999999999999999", "5"], ["a", "b"]],
                         ids=["mixed", "beyond-int64", "text"])
def test_track_ids_find_their_points_as_the_dict_does(keys: list[str]) -> None:
    pa = pytest.importorskip("pyarrow")
    tracks = [7, 0, 12, 5, 13, -3]
    expected = positions_in([str(t) for t in tracks], keys)
    assert positions_in(pa.array(tracks, type=pa.int64()), keys).tolist() == expected.tolist()
    assert positions_in(pa.array([str(t) for t in tracks]), keys).tolist() == expected.tolist()
    assert expected.tolist() == [keys.index(str(t)) if str(t) in keys else -1 for t in tracks]


def test_documents_orjson_refuses_are_read_or_named_by_the_standard_parser(tmp_path: Path) -> None:
    path = tmp_path / "nan.json"
    path.write_text('{"x": NaN, "big": 123456789012345678901234567890, "dup": 1, "dup": 2}')
    document = read_json(path)
    assert math.isnan(document["x"]) and document["big"] == 123456789012345678901234567890 and document["dup"] == 2
    truncated = tmp_path / "cut.json"
    truncated.write_bytes(b'[{"shots": {\r\n"a": [1,')
    with pytest.raises(BadInputError) as fast:
        read_json(truncated)
    with pytest.raises(BadInputError) as slow:
        standard_json(truncated.read_bytes(), truncated)
    assert str(fast.value) == str(slow.value) == (f"{truncated}: not valid JSON (Expecting value at line 2, "
                                                  "column 9); truncated?")
    latin1 = tmp_path / "latin1.json"
    latin1.write_bytes(b'{"name": "\xe9"}')
    with pytest.raises(BadInputError, match="cannot read .*latin1.json: 'utf-8' codec can't decode"):
        read_json(latin1)


def test_the_collector_is_paused_only_inside() -> None:
    assert gc.isenabled()
    with paused_gc():
        assert not gc.isenabled()
        with paused_gc():
            assert not gc.isenabled()
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(ValueError), paused_gc():
        raise ValueError
    assert gc.isenabled()
