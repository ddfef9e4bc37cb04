"""The survey point script writes the checkpoints and products the elevation pages use.

``scripts/sample_survey_points.py`` makes those of ``docs/elevation.md`` and of the
walkthrough's step "Check the heights at surveyed points"; the outputs the pages show are
written by ``scripts/docs_outputs.py`` (entries ``elevation_*``).
"""

from __future__ import annotations

import functools
from pathlib import Path

import georeferenced
import numpy as np
import pytest
from elevation_products import sample_points_utm
from test_walkthrough_scripts import run

REPO = Path(__file__).resolve().parents[1]
OUTPUTS = REPO / "docs" / "outputs"
#: The folder the outputs were made in (docs/elevation.md's comment).
MADE_IN = "/tmp/survey"
#: One align run of the sample for both tests (the script calls read_sample).
READ_SAMPLE = functools.cache(georeferenced.read_sample)


def shown(name: str) -> str:
    return (OUTPUTS / name).read_text()


def fields(path: Path) -> list[list[str]]:
    return [line.split(",") for line in path.read_text().splitlines()]


@pytest.fixture
def survey(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(georeferenced, "read_sample", READ_SAMPLE)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_survey_point_script_writes_the_files_the_page_shows(survey: Path, monkeypatch: pytest.MonkeyPatch,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    import laspy
    import rasterio
    from plyfile import PlyData

    printed = run(monkeypatch, capsys, "sample_survey_points", "shots.csv", "--products", "products")
    assert "shots.csv: 30 " in printed
    rows = fields(survey / "shots.csv")
    assert rows[0] == ["EPSG:32615"] and rows[1] == ["name", "easting", "northing", "elevation", "code"]
    assert [r[0] for r in rows[2:]] == [f"rtk{k:02d}" for k in range(30)] and {r[4] for r in rows[2:]} == {"NVA"}

    run(monkeypatch, capsys, "sample_survey_points", "raised.csv", "--raise", "1")
    raised = fields(survey / "raised.csv")
    assert [r[:3] for r in raised[2:]] == [r[:3] for r in rows[2:]]  # the same names and positions
    np.testing.assert_allclose([float(r[3]) for r in raised[2:]], [float(r[3]) + 1.0 for r in rows[2:]],
                               rtol=0, atol=1e-9)

    run(monkeypatch, capsys, "sample_survey_points", "shots.txt", "--headerless")
    headerless = fields(survey / "shots.txt")
    assert headerless == [[p, n, e, z, d] for p, e, n, z, d in rows[2:]]  # PNEZD, no CRS line, no header

    points = sample_points_utm(READ_SAMPLE())
    cloud = laspy.read(str(survey / "products" / "cloud.laz"))
    assert len(cloud.points) == len(points) == 2068 and cloud.header.parse_crs().to_epsg() == 32615
    np.testing.assert_allclose(np.column_stack([cloud.x, cloud.y, cloud.z]), points, rtol=0, atol=0.0005)
    vertices = PlyData.read(str(survey / "products" / "cloud_f32.ply"))["vertex"].data
    assert vertices.dtype.names[:3] == ("x", "y", "z") and {vertices.dtype[k].str for k in "xyz"} == {"<f4"}
    assert np.abs(vertices["y"].astype(np.float64) - points[:, 1]).max() <= 0.25  # float32 steps of 0.5 m
    with rasterio.open(survey / "products" / "dsm.tif") as dsm:
        assert dsm.crs.to_epsg() == 32615 and dsm.res == (0.25, 0.25) and dsm.dtypes == ("float32",)
        assert dsm.nodata == -9999.0
