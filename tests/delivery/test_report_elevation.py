"""The report's "Elevation" section on the bundled sample with coordinate-only checkpoints on its open ground.

The survey points are the sample's own 3D points on open ground through its camera
similarity (tests/georeferenced.py), so the 3D points PASS at about 4 cm; raised 1 m, every
checkpoint sits 1 m above the surface. A copy with a ``dense/fused.ply`` of its points (and
``dense/sparse``, the scored model) adds a second surface whose sparse triangles leave
most checkpoints without a surface.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pycolmap
import pytest
from georeferenced import Sample, read_sample, write_survey_points
from helpers import cli_exit_code, run_cli
from test_check import copy_sample
from test_report import chromium, require_chromium

from colmap_holdout.delivery.report.elevation_plots import colour_bound, histogram_edges
from colmap_holdout.delivery.report.elevation_section import elevation_section
from colmap_holdout.delivery.report.html import OUTPUT_NAME
from colmap_holdout.delivery.report.svg import ramp_colour

pytestmark = pytest.mark.xdist_group("report_elevation")

ODD_NAME = '<b>&"x'
MARKER = re.compile(r'<(circle|polygon|path|rect) class="cp ([a-z_]+)"[^>]*?(?:fill="([^"]+)"|stroke=)')


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


def write_fused(root: Path) -> Path:
    """``dense/fused.ply`` (float32 x y z of the model's 3D points) and ``dense/sparse`` (the scored model) in root."""
    from plyfile import PlyData, PlyElement

    (root / "dense").mkdir()
    shutil.copytree(root / "sparse" / "0", root / "dense" / "sparse")
    reconstruction = pycolmap.Reconstruction(str(root / "sparse" / "0"))
    xyz = np.array([reconstruction.point3D(i).xyz for i in sorted(reconstruction.point3D_ids())], dtype=np.float32)
    vertices = np.empty(len(xyz), dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    vertices["x"], vertices["y"], vertices["z"] = xyz.T
    path = root / "dense" / "fused.ply"
    PlyData([PlyElement.describe(vertices, "vertex")]).write(str(path))
    return path


def section_of(page: str) -> str:
    """The page's Elevation section (from its heading to the next h2)."""
    start = page.index('<h2 id="elevation">')
    end = page.index("<h2>", start + 1)
    return page[start:end]


def block(section: str, index: int) -> str:
    """Surface ``index``'s part of the section."""
    start = section.index(f'<h3 id="elevation-{index}">')
    end = section.find("<h3 ", start + 1)
    return section[start:end if end > 0 else len(section)]


def markers(part: str) -> list[tuple[str, str | None]]:
    """(state, fill) of every checkpoint marker on the maps of ``part`` (fill None for a hollow symbol)."""
    return [(state, fill if fill and fill != "none" else None) for _, state, fill in MARKER.findall(part)]


def table_rows(part: str, index: int) -> list[list[str]]:
    """The cells of every row of surface ``index``'s point table."""
    table = re.search(rf'<table id="elevation-points-{index}".*?<tbody>(.*?)</tbody>', part, re.DOTALL)
    assert table is not None
    return [re.findall(r"<td[^>]*>(.*?)</td>", row) for row in re.findall(r"<tr[^>]*>(.*?)</tr>", table.group(1))]


def histogram_counts(part: str) -> int:
    """The points the histogram's bars hold, read from their titles (each bin once)."""
    titles = set(re.findall(r'<rect class="bar[^"]*"[^>]*><title>(dz [^<]*?): (\d+) point', part))
    return sum(int(count) for _, count in titles)


@pytest.fixture(scope="module")
def sample_page(sample: Sample, tmp_path_factory: pytest.TempPathFactory) -> tuple[str, dict, Path]:
    """``check --sample`` with the 30 survey points, then ``report --sample``, which reuses its JSON (same folder)."""
    folder = tmp_path_factory.mktemp("sample_page")
    shots = folder / "shots.csv"
    write_survey_points(shots, sample)
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)  # --sample writes beside the current folder
        for command in ("check", "report"):
            assert cli_exit_code(command, "--sample", "--checkpoints", shots, "--no-depth-profile", "--quiet") == 0
    page = folder / OUTPUT_NAME
    return page.read_text(), json.loads((folder / "holdout_check.json").read_text()), page


def test_sample_section_has_a_marker_and_a_row_per_checkpoint(sample_page: tuple[str, dict, Path]) -> None:
    page, document, _ = sample_page
    assert page.count('<h2 id="elevation">') == 1
    section = section_of(page)
    entry = document["summary"]["elevation"][0]
    assert [e["surface"] for e in document["summary"]["elevation"]] == ["points3D"] and entry["verdict"] == "PASS"
    drawn = markers(section)
    assert len(drawn) == 30 and all(state == "measured" and fill is not None for state, fill in drawn)
    rows = table_rows(section, 0)
    points = document["summary"]["elevation_points"]
    assert [r[0] for r in rows] == [p["name"] for p in points] == [f"rtk{k:02d}" for k in range(30)]
    for cells, point in zip(rows, points, strict=True):  # heights and dz to the mm, slope in percent
        assert cells[1:6] == ["measured", "NVA", f"{point['z_survey']:.3f}", f"{point['z_surface']:.3f}",
                              f"{point['dz_m']:+.3f}"]
        assert cells[6] == f"{100 * point['slope']:.1f}" and cells[7] == str(point["n_used"])
    assert histogram_counts(section) == 30
    figures = re.search(r'<table class="elevation-figures">.*?</table>', section, re.DOTALL)
    assert figures is not None
    nva = entry["nva"]
    assert f'<td>RMSE (m, ASPRS Ed. 2)</td><td class="num">{nva["rmse_m"]:.3f}</td>' in figures.group(0)
    assert f'{nva["rmse_m"]:.3f}' == "0.038" and f'{nva["mean_m"]:+.3f}' == "+0.011"
    assert f'<td class="num">{nva["mean_m"]:+.3f}</td>' in figures.group(0)
    assert f'<td class="num">{nva["nva_95_m"]:.3f}</td>' in figures.group(0)
    assert entry["frame"] in section and "N &#x2191; (ENU metres)" in section  # the frame named, on the map too
    assert "<script" not in page.lower() and 'id="products-verdict"' not in section  # no product in the sample


def test_raised_one_metre_is_all_at_the_negative_end(sample: Sample, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    shots = tmp_path / "raised.csv"
    write_survey_points(shots, sample, raise_m=1.0)
    page = tmp_path / "raised.html"
    run = run_cli(capsys, "report", "--sample", "--checkpoints", shots, "--no-depth-profile", "-o", page,
                  "--tolerance", "0.5")  # NVA RMSE 0.99 m: beyond it
    assert run.code == 0, run.stderr
    section = section_of(page.read_text())
    assert '<h3 id="elevation-0">points3D (points3D) <span class="badge" style="background:#cf222e">FAIL' in section
    drawn = markers(section)
    assert len(drawn) == 30 and {state for state, _ in drawn} == {"measured"}
    low_tenth = {ramp_colour(k / 1000) for k in range(101)}  # the ramp's lowest tenth: dz near -B
    assert all(fill in low_tenth for _, fill in drawn), [fill for _, fill in drawn if fill not in low_tenth]
    dz = [float(cells[5]) for cells in table_rows(section, 0)]
    assert len(dz) == 30 and max(dz) < -0.85 and min(dz) > -1.15  # every checkpoint about 1 m above its surface
    bound = re.search(r'>([+-][0-9.]+) m and below<', section)
    assert bound is not None and -1.15 < float(bound.group(1)) < -0.95  # the colour bar's end: -p95 |dz|
    assert "<code>systematic_bias</code>" in section and "<code>constant_offset</code>" in section
    assert "every point sits 0.989 m below" in section.replace("&#x27;", "'")


def test_two_surfaces_states_and_escaping(sample: Sample, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = copy_sample(tmp_path / "ws")
    write_fused(root)
    shots = tmp_path / "odd.csv"
    write_survey_points(shots, sample)
    shots.write_text(shots.read_text().replace("rtk00,", f"{ODD_NAME},", 1))
    run = run_cli(capsys, "report", root, "--checkpoints", shots, "--no-depth-profile", "--exclude", "rtk05")
    assert run.code == 0, run.stderr
    page = (root / OUTPUT_NAME).read_text()
    assert ODD_NAME not in page and "&lt;b&gt;&amp;&quot;x" in page
    section = section_of(page)
    assert '<p id="products-verdict">Products: <span class="badge" style="background:#9a6700">UNVERIFIED' in section
    points3d, fused = block(section, 0), block(section, 1)
    assert "points3D (points3D)" in points3d and "fused.ply (cloud)" in fused
    for part, index in ((points3d, 0), (fused, 1)):
        rows = table_rows(part, index)
        assert len(rows) == 30 and rows[0][0] == "&lt;b&gt;&amp;&quot;x"
        assert f"<title>&lt;b&gt;&amp;&quot;x: {rows[0][1]}" in part  # the marker's tooltip, escaped
        assert [state for state, _ in markers(part)] == [cells[1] for cells in rows]  # a marker per row, in order
        excluded = [cells for cells in rows if cells[0] == "rtk05"]
        assert excluded[0][1] == "excluded" and ("excluded", None) in markers(part)
        counts = {state: sum(cells[1] == state for cells in rows) for state in {cells[1] for cells in rows}}
        assert histogram_counts(part) == counts["measured"]
    fused_rows = table_rows(fused, 1)
    states = {cells[1] for cells in fused_rows}
    assert {"measured", "no_surface", "excluded"} <= states  # the sparse points' triangles: long edges
    long_edge = [cells for cells in fused_rows if cells[1] == "no_surface"]
    assert all("longer than --max-edge 1 m" in cells[8] or "holds it" in cells[8] for cells in long_edge)
    assert all(cells[4] == "-" and cells[5] == "-" for cells in long_edge)  # no surface height, no dz
    assert all(fill is None for state, fill in markers(fused) if state == "no_surface")  # hollow
    assert all(fill is not None for state, fill in markers(fused) if state in ("measured", "steep"))
    assert "<code>low_measured_share</code>" in fused and "frame: ENU metres, through the camera" in fused
    assert f"file {root / 'dense' / 'fused.ply'}" in fused


def test_section_absent_without_elevation(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    root = copy_sample(tmp_path / "plain")
    run = run_cli(capsys, "report", root, "--no-depth-profile", "--quiet")
    assert run.code == 0, run.stderr
    page = (root / OUTPUT_NAME).read_text()
    assert 'id="elevation"' not in page and "Elevation at surveyed points" not in page
    assert elevation_section({}) == "" and elevation_section({"elevation": [], "products_untested": []}) == ""


def test_untested_products_are_listed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = copy_sample(tmp_path / "fused")
    write_fused(root)
    run = run_cli(capsys, "report", root, "--no-depth-profile", "--quiet")  # a product, no checkpoints
    assert run.code == 0, run.stderr
    section = section_of((root / OUTPUT_NAME).read_text())
    assert '<h3 id="products-untested">Products not tested</h3>' in section
    assert f"<li>{root / 'dense' / 'fused.ply'}: products not tested: give --checkpoints</li>" in section
    assert "UNVERIFIED" in section and 'class="cp ' not in section  # nothing tested, nothing drawn


def test_colour_bound_and_histogram_edges() -> None:
    rows = [{"state": "measured", "dz_m": v} for v in (-0.02, 0.01, 0.03, 0.5)]
    assert colour_bound(rows) == pytest.approx(float(np.percentile([0.02, 0.01, 0.03, 0.5], 95)))
    assert colour_bound([{"state": "no_surface", "dz_m": None}]) == 0.001
    edges = histogram_edges([-0.081, 0.099])
    assert edges[0] == pytest.approx(-0.1) and edges[-1] == pytest.approx(0.1) and len(edges) == 11
    assert np.allclose(np.diff(edges), 0.02)
    single = histogram_edges([0.5])
    assert len(single) == 2 and single[0] <= 0.5 <= single[-1]


def test_chromium_renders_the_section(sample_page: tuple[str, dict, Path], tmp_path: Path) -> None:
    require_chromium()
    page, _, path = sample_page
    dom = chromium("--dump-dom", path.as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    section = section_of(dom.stdout)
    assert len(markers(section)) == 30 and len(table_rows(section, 0)) == 30
    assert '<svg id="elevation-map-0"' in section and '<svg id="elevation-histogram-0"' in section
    console = [line for line in dom.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line
               or "Refused to" in line or "net::ERR" in line]
    assert console == []
    cut = tmp_path / "section.html"  # the head (CSS, CSP) and the section alone: it is the first screen
    cut.write_text(page[:page.index("<body>") + 6] + section_of(page) + "</body></html>")
    shot = tmp_path / "section.png"
    screenshot = chromium("--hide-scrollbars", "--window-size=1200,1400", f"--screenshot={shot}", cut.as_uri())
    assert screenshot.returncode == 0 and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert shot.stat().st_size > 50_000  # a drawn map, histogram and table, not a blank page

