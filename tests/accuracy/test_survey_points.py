"""Survey point files (SPEC "Survey point files"): headed and headerless forms read the same points; bad input.

Each bad input is one BadInputError line naming the file and, where it has one, the line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from colmap_holdout.accuracy.control.gcps import GcpList
from colmap_holdout.accuracy.elevation.survey_points import (
    GCP_LIST,
    SURVEY_POINTS,
    checkpoint_file_kind,
    checkpoint_value_kind,
    read_checkpoint_file,
    read_survey_points,
)
from colmap_holdout.errors import BadInputError

#: (name, easting, northing, height, code) of four RTK shots in UTM 33N.
POINTS = [("cp01", 512301.125, 4512004.5, 101.234, "ROAD"), ("cp02", 512355.0, 4512080.25, 99.5, "VVA"),
          ("cp03", 512410.75, 4511990.0, 102.0, "CURB"), ("cp04", 512380.5, 4512050.125, 100.75, "GRASS")]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def bad_input(call: object, *args: object, **kwargs: object) -> str:
    """The one-line message of the BadInputError that ``call`` raises."""
    with pytest.raises(BadInputError) as caught:
        call(*args, **kwargs)  # type: ignore[operator]
    message = str(caught.value)
    assert "\n" not in message and message
    return message


def expected_arrays() -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, list[str]]:
    names, e, n, z, codes = zip(*POINTS, strict=True)
    return list(names), np.array(e), np.array(n), np.array(z), list(codes)


def assert_points(read: object, with_codes: bool = True) -> None:
    names, e, n, z, codes = expected_arrays()
    assert list(read.names) == names  # type: ignore[attr-defined]
    np.testing.assert_array_equal(read.e, e)  # type: ignore[attr-defined]
    np.testing.assert_array_equal(read.n, n)  # type: ignore[attr-defined]
    np.testing.assert_array_equal(read.z, z)  # type: ignore[attr-defined]
    if with_codes:
        assert list(read.codes) == codes  # type: ignore[attr-defined]


def test_headed_and_headerless_files_give_the_same_points(tmp_path: Path) -> None:
    headed = write(tmp_path, "headed.csv", "EPSG:32633\nName,Easting,Northing,Elevation,Code\n"
                   + "".join(f"{p},{e},{n},{z},{c}\n" for p, e, n, z, c in POINTS))
    reordered = write(tmp_path, "reordered.csv", "EPSG:32633\nh;Y;id;type;X\n"
                      + "".join(f"{z};{n};{p};{c};{e}\n" for p, e, n, z, c in POINTS))
    headerless = write(tmp_path, "pnezd.txt", "WGS84 UTM 33N\n# P N E Z D\n"
                       + "".join(f"{p} {n} {e} {z} {c}\n" for p, e, n, z, c in POINTS))
    tabbed = write(tmp_path, "tabbed.txt", "".join(f"{p}\t{n}\t{e}\t{z}\t{c}\n" for p, e, n, z, c in POINTS))
    for path in (headed, reordered, headerless):
        read = read_survey_points(path)
        assert_points(read)
        assert read.crs.to_epsg() == 32633 and read.crs_from == "file" and read.kind == SURVEY_POINTS
    assert read_survey_points(headed).header and read_survey_points(headed).delimiter == "comma"
    assert read_survey_points(reordered).columns == "ZNPDE" and read_survey_points(reordered).delimiter == "semicolon"
    assert not read_survey_points(headerless).header and read_survey_points(headerless).columns == "PNEZD"
    tab = read_survey_points(tabbed, checkpoint_crs="EPSG:32633")
    assert_points(tab)
    assert tab.delimiter == "tab" and tab.crs_from == "--checkpoint-crs"


def test_headerless_default_is_pnezd_and_a_whitespace_description_is_the_rest_of_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, "shots.txt", "EPSG:32633\n1 4512004.5 512301.125 101.234 edge of road, north\n"
                 "2 4512080.25 512355.0 99.5\n")
    read = read_survey_points(path)
    assert read.names == ("1", "2")
    assert read.e.tolist() == [512301.125, 512355.0] and read.n.tolist() == [4512004.5, 4512080.25]
    assert read.codes == ("edge of road, north", None)


def test_point_order_sets_the_columns_and_unnamed_points_are_numbered(tmp_path: Path) -> None:
    penzd = write(tmp_path, "penzd.txt", "EPSG:32633\n" + "".join(f"{p} {e} {n} {z} {c}\n" for p, e, n, z, c in POINTS))
    assert_points(read_survey_points(penzd, point_order="penzd"))
    enz = write(tmp_path, "enz.csv", "EPSG:32633\n" + "".join(f"{e},{n},{z}\n" for _, e, n, z, _ in POINTS))
    read = read_survey_points(enz, point_order="ENZ")
    assert read.names == ("pt1", "pt2", "pt3", "pt4") and read.codes == (None,) * 4
    np.testing.assert_array_equal(read.e, expected_arrays()[1])
    nez = write(tmp_path, "nez.csv", "EPSG:32633\n" + "".join(f"{n},{e},{z}\n" for _, e, n, z, _ in POINTS))
    np.testing.assert_array_equal(read_survey_points(nez).e, expected_arrays()[1])  # 3 columns default: NEZ
    # the same file read in the wrong order swaps E and N: the 10 km rule (the caller's) catches it
    swapped = read_survey_points(penzd)
    np.testing.assert_array_equal(swapped.e, expected_arrays()[2])


def test_comments_a_bom_and_quoted_fields_are_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.csv"
    path.write_bytes("\ufeff# exported from the controller\nEPSG:32633\n\nname,x,y,z,desc\n"
                     '"cp01",512301.125,4512004.5,101.234,"ROAD, paved"\n'.encode())
    read = read_survey_points(path)
    assert read.names == ("cp01",) and read.codes == ("ROAD, paved",) and read.z.tolist() == [101.234]
    padded = write(tmp_path, "padded.csv", "EPSG:32633,,,\ncp01,4512004.5,512301.125,101.234\n")
    assert read_survey_points(padded).crs.to_epsg() == 32633  # a spreadsheet's empty cells after the CRS


@pytest.mark.parametrize(("text", "kwargs", "words"), [
    ("EPSG:32633\nname,e,n,z\ncp1,1,2,3\n", {"point_order": "PENZ"}, ["--point-order PENZ", "header"]),
    ("EPSG:32633\ncp1 1 2 3\n", {"point_order": "PNX"}, ["--point-order", "'X'"]),
    ("EPSG:32633\ncp1 1 2 3\n", {"point_order": "PNE"}, ["--point-order", "lacks Z"]),
    ("EPSG:32633\ncp1,1,2,3\ncp2,1,2,high\n", {}, ["line 3", "'high' is not a number", "height"]),
    ("EPSG:32633\ncp1,1,2,3\ncp2,1,2,nan\n", {}, ["line 3", "non-finite"]),
    ("EPSG:32633\ncp1,1,2,3\ncp1,4,5,6\n", {}, ["line 3", "'cp1' is used twice", "line 2"]),
    ("cp1,1,2,3\n", {}, ["--checkpoint-crs"]),
    ("EPSG:32633\nname,e,n,elev\ncp1,1,2,3\n", {}, ["line 2", "'elev'"]),
    ("EPSG:32633\nname,e,n,code\ncp1,1,2,x\n", {}, ["line 2", "height"]),
    ("EPSG:32633\ncp1,1,2,3,a,b\n", {}, ["line 2", "6 columns"]),
    ("EPSG:32633\ncp1,1\n", {}, ["line 2", "2 columns"]),
    ("EPSG:32633\ncp1 1 2 3 fence, post\ncp2 1 2 3 wall, east\n", {"point_order": "PNEZ"}, ["line 2", "6 columns"]),
    ("EPSG:32633\n", {}, ["no point"]),
    ("EPSG:32633\nname,e,n,z\n", {}, ["no point"]),
    ("cp1,1,2,3\n", {"checkpoint_crs": "EPSG:999999"}, ["--checkpoint-crs", "unknown"]),
])
def test_bad_survey_files_are_one_line_of_bad_input(tmp_path: Path, text: str, kwargs: dict[str, str],
                                                    words: list[str]) -> None:
    path = write(tmp_path, "points.csv", text)
    message = bad_input(read_survey_points, path, **kwargs)
    assert "points.csv" in message or message.startswith(("--point-order", "--checkpoint-crs"))
    for word in words:
        assert word in message, message


def test_a_gcp_list_is_told_from_a_survey_point_file(tmp_path: Path) -> None:
    gcp_list = write(tmp_path, "gcp_list.txt", "EPSG:32633\n512301.1 4512004.5 101.2 1200.5 800.25 DJI_0001.JPG\n"
                     "512301.1 4512004.5 101.2 1300 700 DJI_0002.JPG\n512355 4512080 99.5 100 200 DJI_0002.JPG cp9\n")
    survey = write(tmp_path, "shots.txt", "EPSG:32633\ncp1 4512004.5 512301.1 101.2 fence post corner\n")
    headed = write(tmp_path, "headed.txt", "EPSG:32633\nname e n z\ncp1 512301.1 4512004.5 101.2\n")
    assert checkpoint_file_kind(gcp_list) == GCP_LIST
    assert checkpoint_file_kind(survey) == SURVEY_POINTS and checkpoint_file_kind(headed) == SURVEY_POINTS
    read = read_checkpoint_file(gcp_list)
    assert isinstance(read, GcpList) and read.what == "--checkpoints"
    assert sorted({o.gcp_name for o in read.observations}) == ["chk1", "cp9"]
    assert read_checkpoint_file(survey).names == ("cp1",)  # type: ignore[union-attr]
    assert "--point-order" in bad_input(read_checkpoint_file, gcp_list, point_order="NEZ")


def test_which_checkpoints_value_is_a_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "shots").write_text("x")
    assert checkpoint_value_kind("cp01,cp02") == "names"
    assert checkpoint_value_kind("gcp03") == "names"
    assert checkpoint_value_kind("shots") == "file"  # an existing file
    assert checkpoint_value_kind("missing.CSV") == "file"
    assert checkpoint_value_kind("survey.xyz") == "file"
    assert checkpoint_value_kind("points.txt") == "file"
    assert checkpoint_value_kind("data/rtk") == "file"
