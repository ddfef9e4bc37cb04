"""The batch CSV's elevation columns, and ``--skip-done`` going stale when a delivery's product changes.

Two copies of the sample checked against the same 30 survey shots on its open ground
(``--checkpoints``): ``ws00`` as it is, ``ws01`` with a ``dense/fused.ply`` of its points
beside ``dense/sparse``. An ODM project of the sample
with an ``odm_dem/dsm.tif`` shows the same for a DSM.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from georeferenced import UTM, Sample, read_sample, write_survey_points
from helpers import run_cli
from test_batch import sample_copies
from test_report_elevation import write_fused

from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.batch import CSV_COLUMNS, Target, target_hashes
from colmap_holdout.delivery.check import CheckParameters, workspace_hashes
from colmap_holdout.delivery.hashes import delivery_product_files, product_files
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

pytestmark = pytest.mark.xdist_group("batch_elevation")

NEW_COLUMNS = ["elevation_nva_rmse_m", "n_elevation_points", "products_verdict"]


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


def batch_rows(capsys: pytest.CaptureFixture[str], root: Path, summary: Path, *extra: str | Path
               ) -> list[dict[str, str]]:
    """``check root/ws* --skip-done --summary summary``: the CSV's rows, by workspace name."""
    run = run_cli(capsys, "check", str(root / "ws*"), "--summary", summary, "--force", "--skip-done",
                  "--no-depth-profile", "--quiet", *extra)
    assert run.code in (0, 5), run.stderr
    text = summary.read_text()
    assert text.splitlines()[0].split(",")[-3:] == NEW_COLUMNS
    return sorted(csv.DictReader(io.StringIO(text)), key=lambda row: row["workspace"])


def test_elevation_columns_and_a_changed_dense_cloud(sample: Sample, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    plain, surveyed = sample_copies(tmp_path / "deliveries", 2)
    shots = tmp_path / "shots.csv"
    write_survey_points(shots, sample)
    fused = write_fused(surveyed)
    summary = tmp_path / "summary.csv"
    first = batch_rows(capsys, tmp_path / "deliveries", summary)
    assert list(first[0]) == list(CSV_COLUMNS) and list(CSV_COLUMNS)[-3:] == NEW_COLUMNS
    assert [first[0][key] for key in NEW_COLUMNS] == ["", "", ""]  # no checkpoint, no product: empty
    assert first[1]["products_verdict"] == "UNVERIFIED"  # fused.ply found, no checkpoint to test it
    first = batch_rows(capsys, tmp_path / "deliveries", summary, "--checkpoints", shots)
    assert [row["reused"] for row in first] == ["False", "False"]  # the parameters changed
    s = json.loads((surveyed / "holdout_check.json").read_text())["summary"]
    rmse = {entry["surface"]: entry["nva"]["rmse_m"] for entry in s["elevation"]}
    assert set(rmse) == {"points3D", "fused.ply"} and rmse["points3D"] < 0.1
    worst = max(value for value in rmse.values() if value is not None)
    row = first[1]
    assert float(row["elevation_nva_rmse_m"]) == worst
    assert row["n_elevation_points"] == "30" and len(s["elevation_points"]) == 60  # 30 names on two surfaces
    assert row["products_verdict"] == s["products_verdict"] == s["findings"]["products"] != ""
    assert first[0]["n_elevation_points"] == "30" and first[0]["products_verdict"] == ""  # no product
    assert row["points_3d"] == "PASS"

    again = batch_rows(capsys, tmp_path / "deliveries", summary, "--checkpoints", shots)
    assert [r["reused"] for r in again] == ["True", "True"]
    assert [{k: v for k, v in r.items() if k != "reused"} for r in again] == \
           [{k: v for k, v in r.items() if k != "reused"} for r in first]

    recorded = s["input_hashes"]
    assert str(fused.resolve()) in recorded
    assert str((surveyed / "dense" / "sparse" / "images.bin").resolve()) in recorded
    data = bytearray(fused.read_bytes())
    data[-4:] = np.float32(np.frombuffer(bytes(data[-4:]), "<f4")[0] + 0.5).tobytes()  # the last point 0.5 up
    fused.write_bytes(bytes(data))
    stale = batch_rows(capsys, tmp_path / "deliveries", summary, "--checkpoints", shots)
    assert [r["reused"] for r in stale] == ["True", "False"]  # the changed cloud made ws01's result stale
    assert stale[1]["n_elevation_points"] == "30" and stale[1]["products_verdict"] == row["products_verdict"]


def write_dsm(path: Path, east: float, north: float, height: float) -> None:
    """A 200 x 200 float32 GeoTIFF of 0.5 m cells in UTM 15N centred on (east, north), flat at ``height``."""
    import rasterio
    from rasterio.transform import Affine

    path.parent.mkdir(parents=True)
    with rasterio.open(path, "w", driver="GTiff", width=200, height=200, count=1, dtype="float32", crs=UTM,
                       transform=Affine(0.5, 0.0, east - 50, 0.0, -0.5, north + 50), nodata=-9999.0) as dataset:
        dataset.write(np.full((1, 200, 200), height, dtype=np.float32))


def skip_done_reused(capsys: pytest.CaptureFixture[str], project: Path, summary: Path) -> str:
    """``check project --skip-done`` as a batch of one: its row's ``reused``."""
    run = run_cli(capsys, "check", project, "--no-depth-profile", "--skip-done", "--summary", summary, "--force",
                  "--quiet")
    assert run.code == 5, run.stderr  # the DSM found and not tested: Products UNVERIFIED
    return next(csv.DictReader(io.StringIO(summary.read_text())))["reused"]


def test_a_changed_dsm_makes_an_odm_result_stale(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import rasterio
    from opensfm_writer import write_odm_project
    from test_opensfm import sample_gnss

    project = write_odm_project(load_workspace(sample_workspace()).reconstruction, tmp_path / "project",
                                sample_gnss())
    dsm = project / "odm_dem" / "dsm.tif"
    write_dsm(dsm, 576725.0, 5188186.0, 152.0)
    summary = tmp_path / "summary.csv"
    assert skip_done_reused(capsys, project, summary) == "False"
    document = json.loads((project / "holdout_check.json").read_text())
    assert document["summary"]["findings"]["products"] == "UNVERIFIED"
    assert document["summary"]["products_untested"] == [
        {"product": str(dsm), "reason": "products not tested: give --checkpoints"}]
    assert str(dsm.resolve()) in document["summary"]["input_hashes"]
    assert skip_done_reused(capsys, project, summary) == "True"
    with rasterio.open(dsm, "r+") as dataset:  # one cell 1 m higher
        band = dataset.read(1)
        band[100, 100] += 1.0
        dataset.write(band, 1)
    assert skip_done_reused(capsys, project, summary) == "False"  # the changed DSM made the result stale
    assert skip_done_reused(capsys, project, summary) == "True"


def test_the_products_hashed_are_those_read(tmp_path: Path) -> None:
    root = sample_copies(tmp_path, 1)[0]
    fused = write_fused(root)
    workspace = load_workspace(root)
    found = set(workspace_hashes(workspace, CheckParameters()))
    skipped = set(workspace_hashes(workspace, CheckParameters(options=ReferenceOptions(
        elevation=ElevationOptions(no_products=True)))))
    dense = {str(p.resolve()) for p in (root / "dense" / "sparse").iterdir()} | {str(fused.resolve())}
    assert found - skipped == dense and len(dense) >= 4  # --no-products reads none of them
    assert set(target_hashes(Target(root, root / "holdout_check.json"), CheckParameters())) == found


def test_an_entwine_cloud_is_hashed_with_its_tiles(tmp_path: Path) -> None:
    ept = tmp_path / "project" / "entwine_pointcloud"
    tiles = [ept / "ept-data" / "0-0-0-0.laz", ept / "ept-data" / "1-0-0-1.laz", ept / "ept-hierarchy" / "0-0-0-0.json"]
    for path in [ept / "ept.json", *tiles]:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(path.name.encode())
    (ept / "ept-sources").mkdir()
    (ept / "ept-sources" / "list.json").write_text("{}")  # not read by the reader: not hashed
    found = delivery_product_files(tmp_path / "project", True, [], False)
    assert found == [ept / "ept.json", *sorted(tiles)]
    assert product_files([ept]) == found  # --product names the folder
    assert delivery_product_files(tmp_path / "project", True, [], True) == []
