"""The report names its workspace, and every map and table names the frame it is drawn in.

On the bundled sample (camera GNSS) and on the sample with its GNSS removed, georeferenced
by 12 GCPs (``tests/georeferenced.py``): there, no map may say "GNSS frame" and no line may
talk of the camera GNSS as if there were some.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from georeferenced import read_sample, without_gnss, write_checkpoints
from helpers import run_cli

from colmap_holdout.delivery.report.html import OUTPUT_NAME
from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("report_frames")

CHECKPOINTS = "cp00,cp03,cp06,cp09"
#: A north arrow's label in an SVG plan view, and a frame caption under a map or a table.
NORTH = re.compile(r'class="frame">N &#x2191; \(east-north, ([^)]*)\)')
CAPTION = re.compile(r'<p class="small frame">Frame: ([^(]*) \(')


@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The sample without camera GNSS and its 12 GCPs (the control tests' seed: no control outlier)."""
    folder = tmp_path_factory.mktemp("frames")
    gcps = folder / "gcp_list.txt"
    write_checkpoints(gcps, read_sample(), 12, 2, 0.05)
    return without_gnss(folder / "ws"), gcps


def sections(page: str) -> dict[str, str]:
    """The page cut at its h2 and h3 headings: heading text -> what follows it up to the next heading."""
    parts = re.split(r"<h[23][^>]*>(.*?)</h[23]>", page)
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_the_sample_report_names_the_sample_and_the_camera_gnss_frame(capsys: pytest.CaptureFixture[str],
                                                                       tmp_path: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert run_cli(capsys, "report", "--sample", "--no-depth-profile", "-q").code == 0
    page = (tmp_path / OUTPUT_NAME).read_text()
    assert "<title>colmap-holdout check: UNVERIFIED - bundled sample (brighton_beach)</title>" in page
    assert "<h1>Delivery check: bundled sample (brighton_beach)</h1>" in page
    assert str(sample_workspace()) not in page.split("<h2>Inputs</h2>")[0]  # the path only in the Inputs table
    # The camera map, the residual arrows and the overlap map: all in the camera GNSS frame.
    assert NORTH.findall(page) == ["camera GNSS frame"] * 3
    parts = sections(page)
    for heading in ("Camera positions, coloured by GNSS residual (external accuracy)",
                    "Camera residuals: east-north arrows, coloured by up", "Images: GNSS residuals",
                    "cameras against GNSS, consensus inliers (after the fitted similarity)",
                    "cameras against GNSS, cross-validated (each image out of sample)", "Survey data"):
        assert CAPTION.findall(parts[heading]) == ["camera GNSS"], heading
    assert "(east-north, GNSS frame)" not in page


def test_a_capture_georeferenced_by_its_gcps_names_the_control_frame(bare: tuple[Path, Path], tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    root, gcps = bare
    args = ("--gcps", gcps, "--checkpoints", CHECKPOINTS, "--tolerance", "0.5")
    check = run_cli(capsys, "check", root, *args, "--no-depth-profile", "--json", "-", "-q")
    assert check.code == 0, check.stderr
    s = check.json()["align"]["summary"]
    assert (s["metric_frame"], s["gcp_reference"], s["rmse_m"]) == ("control", "control", None)
    page_path = tmp_path / "report.html"
    assert run_cli(capsys, "report", root, *args, "--output", page_path, "-q").code == 0  # with the depth profile
    page = page_path.read_text()
    assert f"<h1>Delivery check: {root}</h1>" in page
    # The overlap map and the GCP map: in the control frame; no map or caption in a camera GNSS frame.
    assert NORTH.findall(page) == ["control GCPs frame"] * 2
    assert CAPTION.findall(page) == ["control GCPs"] * 3  # the overlap map, the GCP table, its survey block
    parts = sections(page)
    for heading in ("Survey data", "Ground-control points (reference: control)",
                    "GCP checkpoints, after the fitted similarity (shape)"):
        assert CAPTION.findall(parts[heading]) == ["control GCPs"], heading
    assert "GNSS frame" not in page and "No GNSS positions: no plan view." in page
    # The depth profile had no camera GNSS: it says so, never "the camera GNSS not at all" or "no constraint".
    assert re.search(r"the images fix the depth scale to \+-6\.0\d m, no camera GNSS, together \+-6\.0\d m \(", page)
    assert "camera GNSS not at all" not in page and "camera GNSS no constraint" not in page
    assert "a candidate constant), no camera GNSS. The depth" in page and ", no camera GNSS))" in page
