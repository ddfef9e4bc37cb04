"""The residual shapes through ``align`` and ``check``: a synthetic model flown as a lawnmower, GNSS in a text
file with a time column, planted faults read back; the time column's parsing and bad input; EXIF times."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, synthetic_reconstruction
from helpers import assert_one_line_error, run_cli
from test_align import FRAME, TRUE_ROTATION, TRUE_SCALE, TRUE_TRANSLATION
from test_consensus import move_centre
from test_shapes import Flight, lawnmower, noise

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.gnss.capture_time import SOURCE_FILE_TIME, parse_exif_datetime, parse_time_field
from colmap_holdout.accuracy.gnss.exif import read_capture_times
from colmap_holdout.accuracy.gnss.textfile import parse_rows
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.findings.external import external_finding, outlier_headline
from colmap_holdout.delivery.findings.finding import FAIL
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.workspace import load_workspace

BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"


def flown_workspace(root: Path, flight: Flight, model_offset: np.ndarray | None = None) -> list[str]:
    """A synthetic model whose camera centres (model units) are the flight's positions; its image names."""
    reconstruction = synthetic_reconstruction(len(flight.names), 100)
    names = sorted(reconstruction.image(i).name for i in reconstruction.reg_image_ids())
    true = flight.enu + (model_offset if model_offset is not None else 0.0)
    for name, position in zip(names, true, strict=True):
        move_centre(reconstruction, name, ((position - TRUE_TRANSLATION) @ TRUE_ROTATION) / TRUE_SCALE)
    (root / "sparse" / "0").mkdir(parents=True)
    reconstruction.write_binary(str(root / "sparse" / "0"))
    return names


def write_timed_gnss(path: Path, names: list[str], enu: np.ndarray, times: np.ndarray) -> Path:
    """``name,lat,lon,alt,time`` with a header naming the time column."""
    lat, lon, h = FRAME.geodetic(enu)
    path.write_text("name,lat,lon,alt,time\n" + "".join(
        f"{n},{float(la)!r},{float(lo)!r},{float(hh)!r},{1370354400.0 + float(t)!r}\n"
        for n, la, lo, hh, t in zip(names, lat, lon, h, times, strict=True)))
    return path


def test_tag_delay_read_back_through_align_and_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flight = lawnmower()
    root = tmp_path / "ws"
    names = flown_workspace(root, flight)
    gnss = flight.enu + 0.5 * flight.velocity + noise(len(names), 1.0, 3)
    gnss_file = write_timed_gnss(tmp_path / "gnss.csv", names, gnss, flight.times)
    result = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_file=gnss_file, gnss_accuracy_m=3.0, depth_profile=False)))
    shapes = result.summary["shapes"]
    assert shapes["order_from"] == "capture_time" and shapes["times_from"] == SOURCE_FILE_TIME
    assert shapes["timing_offset_s"] == pytest.approx(0.5, abs=0.05) and shapes["timing_offset_significant"]
    assert shapes["n_timing"] == len(names) - 2 and not shapes["dome_significant"]
    rows = {row["name"]: row for row in result.rows}
    assert [rows[n]["capture_order"] for n in names] == list(range(len(names)))
    assert rows[names[5]]["speed_m_s"] == pytest.approx(12.0, abs=1.0)
    assert rows[names[5]]["along_m"] == pytest.approx(-6.0, abs=3.5)  # -speed * dt, plus the 1 m noise
    assert rows[names[0]]["along_m"] is None  # the first image has no neighbour before it

    finding = external_finding(result, 10.0)
    shape_warnings = [w for w in finding.warnings if w.startswith("the GNSS tags lag the exposures by 0.")]
    assert len(shape_warnings) == 1 and "ahead of the camera along the airframe" in shape_warnings[0]

    run = run_cli(capsys, "align", root, "--gnss", gnss_file, "--gnss-accuracy", "3", "--no-depth-profile", "--output",
                  tmp_path / "a.json")
    assert run.code == 0
    printed = " ".join(re.sub("[│╭╮╰╯─]", " ", run.stdout).split())
    assert "EXTERNAL CHECK: the camera residuals have a shape" in printed
    assert "the GNSS tags lag the exposures by" in printed


def test_drift_run_is_one_line_in_check(tmp_path: Path) -> None:
    flight = lawnmower()
    root = tmp_path / "ws"
    names = flown_workspace(root, flight)
    gnss = flight.enu + noise(len(names), 0.5, 7)
    gnss[:8, 2] += [40.0, 32.0, 25.0, 19.0, 14.0, 10.0, 3.0, 1.0]
    gnss_file = write_timed_gnss(tmp_path / "gnss.csv", names, gnss, flight.times)
    result = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_file=gnss_file, gnss_accuracy_m=1.0, depth_profile=False)))
    run, = result.summary["shapes"]["runs"]
    assert run["smooth"] and run["count"] == 6 and (run["first"], run["last"]) == (names[0], names[5])
    finding = external_finding(result, 10.0)
    assert finding.verdict == FAIL  # the verdict rules are unchanged: outliers fail
    assert f"a smooth run of 6 outliers in capture order, {names[0]} to {names[5]}" in finding.headline
    assert "GCPs or a barometric altitude tell them apart" in finding.headline
    for name in names[:6]:  # named once, as the run, not as six unrelated images
        assert finding.headline.count(name) <= 1


def test_dome_through_align(tmp_path: Path) -> None:
    flight = lawnmower()
    bent = np.zeros_like(flight.enu)
    bent[:, 2] = 3.0 * flight.rho2
    root = tmp_path / "ws"
    names = flown_workspace(root, flight, bent)
    gnss_file = write_timed_gnss(tmp_path / "gnss.csv", names, flight.enu + noise(len(names), 0.2, 5), flight.times)
    shapes = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_file=gnss_file, gnss_accuracy_m=1.0, depth_profile=False))).summary["shapes"]
    assert shapes["dome_m"] == pytest.approx(3.0, abs=0.3) and shapes["dome_t"] > 3 and shapes["dome_significant"]


def test_time_column_anywhere_after_the_name(tmp_path: Path) -> None:
    path = tmp_path / "gnss.txt"
    path.write_text("name time lat lon alt\na.jpg 2013-06-04T14:03:22.5 46.5 7.25 500\nb.jpg 12.25 46.5 7.26 501\n")
    first, second = parse_rows(path)
    assert first.values == (46.5, 7.25, 500.0) and first.time_s == pytest.approx(1370354602.5)
    assert second.values == (46.5, 7.26, 501.0) and second.time_s == 12.25
    path.write_text("name,lat,lon,alt\na.jpg,46.5,7.25,500\n")
    assert parse_rows(path)[0].time_s is None


@pytest.mark.parametrize(("text", "message"), [
    ("name lat lon alt time\na.jpg 46.5 7.25 500 noon\n", "not a time"),
    ("name lat lon alt time\na.jpg 46.5 7.25 500\n", "expected 5 fields"),
    ("name lat lon alt speed\na.jpg 46.5 7.25 500 3\n", "expected 4 fields"),
    ("name lat lon time\na.jpg 46.5 7.25 500\n", "at most one time column"),
    ("name lat lon time time\na.jpg 46.5 7.25 500 3\n", "at most one time column"),
    ("a.jpg 46.5 7.25 500 3\n", "expected 4 fields"),
])
def test_time_column_bad_input(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "gnss.txt"
    path.write_text(text)
    with pytest.raises(BadInputError, match=message):
        parse_rows(path)


def test_bad_time_column_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flight = lawnmower()
    root = tmp_path / "ws"
    names = flown_workspace(root, flight)
    path = write_timed_gnss(tmp_path / "gnss.csv", names, flight.enu, flight.times)
    path.write_text(path.read_text().replace(",1370354400.0\n", ",yesterday\n", 1))
    before = path.read_bytes()
    run = run_cli(capsys, "align", root, "--gnss", path, "--json", "-")
    assert_one_line_error(run)
    assert "not a time" in run.stderr and path.read_bytes() == before


def test_exif_datetime_parsing() -> None:
    assert parse_exif_datetime("2013:06:04 14:03:22", "25") == pytest.approx(1370354602.25)
    assert parse_exif_datetime("2013:06:04 14:03:22", "5") == pytest.approx(1370354602.5)
    assert parse_exif_datetime("0000:00:00 00:00:00") is None and parse_exif_datetime(None) is None
    assert parse_time_field("nan") is None and parse_time_field("12") == 12.0
    assert parse_time_field("2013-06-04T14:03:22+02:00") == pytest.approx(1370347402.0)


def test_brighton_exif_capture_times() -> None:
    if not BRIGHTON_IMAGES.is_dir():
        pytest.skip(f"real capture 'brighton_beach' not available: {BRIGHTON_IMAGES} is absent (../shared/data)")
    names = sorted(p.name for p in BRIGHTON_IMAGES.iterdir())
    times = read_capture_times(BRIGHTON_IMAGES, names)
    assert len(times) == 18
    steps = np.diff([times[n] for n in names])
    assert np.all(steps > 0) and math.isclose(float(np.median(steps)), 7.0)  # one shot every 7 s, in name order


def test_a_smooth_run_and_another_outlier_in_one_headline() -> None:
    run = {"first": "a", "last": "c", "count": 3, "names": ["a", "b", "c"], "first_order": 0, "smooth": True,
           "residual_first_m": 30.0, "residual_last_m": 10.0, "residual_v_first_m": -29.0, "residual_v_last_m": -9.5}
    summary = {"n_outliers": 4, "inlier_threshold_m": 5.0, "outliers": ["a", "z", "b", "c"],
               "outlier_residuals_m": [30.0, 20.0, 18.0, 10.0], "shapes": {"runs": [run]}}
    assert outlier_headline(summary) == (
        "4 image(s) more than 5 m from their GNSS position under the consensus fit: a smooth run of 3 outliers in "
        "capture order, a to c, residual 30.0 m to 10.0 m (vertical -29.0 m to -9.5 m): the signature of a GNSS "
        "fix drifting or still converging after start-up, or of a model bent at that part of the flight; GCPs or "
        "a barometric altitude tell them apart; z (20.00 m); for each other, the camera or its GNSS tag is wrong "
        "(the tool cannot tell which)")
    run["smooth"] = False  # not smooth: every outlier by name, as before
    assert outlier_headline(summary).endswith(": a (30.00 m), z (20.00 m), b (18.00 m), c (10.00 m); for each, "
                                              "the camera or its GNSS tag is wrong (the tool cannot tell which)")
