"""The survey data through ``check`` and ``report``: --tolerance in GSD multiples, the lines and warnings on the
findings (never a verdict), and the report's "Survey data" section."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import DATA
from helpers import assert_one_line_error, run_cli
from test_check import copy_sample

from colmap_holdout.delivery.report.html import OUTPUT_NAME

BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"
needs_images = pytest.mark.skipif(not BRIGHTON_IMAGES.is_dir(), reason="the sample's images "
                                  "(../shared/data/brighton_beach) are not here")


def findings_of(document: dict) -> dict[str, dict]:
    return {finding["finding"]: finding for finding in document["findings"]}


def test_tolerance_in_gsd_multiples(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "check", "--sample", "--tolerance", "3gsd", "--no-depth-profile", "--json", "-")
    assert run.code == 1, run.stderr  # 0.493 m of CV RMSE is far beyond 5 cm
    document = run.json()
    s, gsd = document["summary"], document["align"]["summary"]["gsd_median_m"]
    assert s["tolerance_m"] == pytest.approx(3 * gsd) and s["tolerance_gsd"] == 3.0
    assert s["tolerance_label"] == "3 GSD = 0.050 m" and s["gsd_median_m"] == gsd
    external, points = findings_of(document)["external_accuracy"], findings_of(document)["points_3d"]
    assert external["lines"][0] == "tolerance: 3 GSD = 0.050 m"
    assert external["headline"].startswith("beyond tolerance: 0.493 m > 3 GSD = 0.050 m")
    assert points["lines"][0] == "tolerance: 3 GSD = 0.050 m"
    # The parameters say what was asked: 3 GSD, no metres (the unused 1 m default would mislead a script).
    assert document["parameters"]["tolerance_m"] is None and document["parameters"]["tolerance_gsd"] == 3.0
    metres = run_cli(capsys, "check", "--sample", "--tolerance", "0.05", "--no-depth-profile", "--json", "-")
    assert (metres.json()["parameters"]["tolerance_m"], metres.json()["parameters"]["tolerance_gsd"]) == (0.05, None)


def test_tolerance_gsd_is_bad_input_without_metres(capsys: pytest.CaptureFixture[str],
                                                   synthetic_workspace: Callable[..., Path]) -> None:
    assert_one_line_error(run_cli(capsys, "check", "--sample", "--tolerance", "gsd3"))
    assert_one_line_error(run_cli(capsys, "check", "--sample", "--tolerance", "-3gsd"))
    root = synthetic_workspace(12, 200)  # no GNSS: no reference, no metres
    run = run_cli(capsys, "check", root, "--tolerance", "3gsd", "--no-depth-profile")
    assert_one_line_error(run)
    assert "needs a reference in metres" in run.stderr
    assert not (root / "holdout_check.json").exists()
    plain = run_cli(capsys, "check", root, "--no-depth-profile", "--json", "-")
    assert plain.code == 5, plain.stderr
    findings = findings_of(plain.json())
    lines = findings["completeness"]["lines"]
    assert any(line.startswith("GSD: median ") and "model units" in line for line in lines)
    assert "overlap: no grid (no reference similarity (no up axis): no overlap grid)" in lines
    assert any(line.startswith("orientation against the gimbal record: none (no reference similarity")
               for line in findings["external_accuracy"]["lines"])


@needs_images
def test_survey_lines_and_warnings_never_a_verdict(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "check", "--sample", "--image_path", BRIGHTON_IMAGES, "--tolerance", "12",
                  "--no-depth-profile", "--json", "-")
    assert run.code == 5, run.stderr  # the 3D points are not assessed; the six backwards images fail nothing
    document = run.json()
    findings = findings_of(document)
    assert findings["external_accuracy"]["verdict"] == "PASS" and findings["completeness"]["verdict"] == "PASS"
    assert any(line.startswith("GSD: median 1.66 cm") for line in findings["completeness"]["lines"])
    assert any(line.startswith("tie points per image: min 106, median 446, max 827")
               for line in findings["completeness"]["lines"])
    assert any(line.startswith("overlap: median 4 images") for line in findings["completeness"]["lines"])
    assert any("of the covered area is seen by fewer than 3 images" in w for w in findings["completeness"]["warnings"])
    orientation = [w for w in findings["external_accuracy"]["warnings"] if "gimbal record" in w]
    assert len(orientation) == 1 and orientation[0].startswith("DJI_0024.JPG-DJI_0029.JPG (6 consecutive)")
    assert document["summary"]["n_orientation_outliers"] == 6 and document["summary"]["n_weakly_tied"] == 0


@needs_images
def test_report_survey_data_section(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    root = copy_sample(tmp_path / "ws")
    run = run_cli(capsys, "report", root, "--image_path", BRIGHTON_IMAGES, "--tolerance", "12", "--no-depth-profile")
    assert run.code == 0, run.stderr
    page = (root / OUTPUT_NAME).read_text()
    for anchor in ('<h2 id="survey-data">Survey data</h2>', '<svg id="overlap-map"', '<svg id="track-histogram"',
                   '<table id="orientation-table">'):
        assert page.count(anchor) == 1, anchor
    assert page.count('<tr class="fail">') == 6  # the six backwards images in the orientation table
    assert re.search(r"track length 3: 888 points", page)
    assert "<h2>Warnings</h2>" not in page
    assert page.count("DJI_0024.JPG-DJI_0029.JPG (6 consecutive)") == 1  # in its card only
    assert "n cameras" in page and "n checkpoints" not in page  # the camera-GNSS survey tables count cameras
    assert page.count('class="arrow-head"') == 18
