"""``--reference-surface``: LAS, LAZ and GeoTIFF agree; a planted vertical shift reads back; bad surfaces exit 2.

The surfaces are written in tmp_path with laspy and rasterio (``scripts/synthetic_surface.py``).
The synthetic model's cameras get exact GNSS positions (``test_align``), so the camera
similarity is exact and the 3D points land where the planted geometry puts them.
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pycolmap
import pytest
from conftest import REPO
from helpers import assert_one_line_error, run_cli
from pyproj import Transformer
from test_align import (
    FRAME,
    TRUE_ROTATION,
    TRUE_SCALE,
    TRUE_TRANSLATION,
    centres_by_name,
    synthetic_model,
    true_metric,
    write_gnss_file,
)

from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.points.surface import NEIGHBOURS, compare_surface, load_surface, median_within, nmad
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.delivery.report.html import render_report
from colmap_holdout.delivery.report.surface_map import surface_section
from colmap_holdout.io.formatting import fmt
from colmap_holdout.sample import sample_workspace

pytest.importorskip("laspy", reason="the 'surface' extra (laspy[lazrs], rasterio) is not installed")
pytest.importorskip("rasterio", reason="the 'surface' extra (laspy[lazrs], rasterio) is not installed")

UTM = "EPSG:32632"  # FRAME (Zurich) lies in UTM zone 32N
SAMPLE_UTM = "EPSG:32615"  # the bundled sample (Minnesota) lies in UTM zone 15N
CELL = 0.25


def load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("synthetic_surface", REPO / "scripts" / "synthetic_surface.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SURFACE = load_script()


def utm_of(enu: np.ndarray, frame: LocalFrame = FRAME, crs: str = UTM) -> np.ndarray:
    """(n, 3) ENU metres of ``frame`` to x, y, ellipsoidal h in a 2D projected CRS (pyproj, independently)."""
    lat, lon, h = frame.geodetic(enu)
    x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    return np.column_stack([x, y, h])


def wavy_ground(x: np.ndarray, y: np.ndarray, x0: float, y0: float) -> np.ndarray:
    """A sloping ground with a gentle 40 m wave (curvature small enough for a 0.5 m neighbourhood)."""
    return 500.0 + 0.05 * (x - x0) - 0.03 * (y - y0) + 0.5 * np.sin(2 * np.pi * (x - x0) / 40.0)


def write_wavy_surfaces(folder: Path, x0: float, y0: float) -> dict[str, Path]:
    """The same ground as LAS, LAZ (its cell centres) and as a GeoTIFF DEM with a nodata quadrant."""
    xs = np.arange(x0 - 20 + CELL / 2, x0 + 20, CELL)
    ys = np.arange(y0 + 20 - CELL / 2, y0 - 20, -CELL)
    gx, gy = np.meshgrid(xs, ys)
    grid = wavy_ground(gx, gy, x0, y0)
    cloud = np.column_stack([gx.ravel(), gy.ravel(), grid.ravel()])
    paths = {kind: SURFACE.write_cloud(folder / f"ground.{kind}", cloud, UTM) for kind in ("las", "laz")}
    holed = grid.copy()
    holed[: len(ys) // 2, : len(xs) // 2] = -9999.0  # the north-west quadrant is nodata
    paths["tif"] = SURFACE.write_dem(folder / "ground.tif", holed, float(xs[0] - CELL / 2), float(ys[0] + CELL / 2),
                                     CELL, UTM, nodata=-9999.0)
    return paths


def test_las_laz_and_dem_give_the_same_dz(tmp_path: Path) -> None:
    _, reconstruction = synthetic_model(tmp_path / "ws")
    enu = true_metric(np.array([p.xyz for p in reconstruction.points3D.values()]))
    utm = utm_of(enu)
    x0, y0 = float(np.median(utm[:, 0])), float(np.median(utm[:, 1]))
    paths = write_wavy_surfaces(tmp_path, x0, y0)
    lat, lon, h = FRAME.geodetic(enu)
    dz = {kind: compare_surface(load_surface(path), lat, lon, h, enu).dz for kind, path in paths.items()}
    truth = utm[:, 2] - wavy_ground(utm[:, 0], utm[:, 1], x0, y0)
    inside = (np.abs(utm[:, 0] - x0) < 19.5) & (np.abs(utm[:, 1] - y0) < 19.5)
    hole = (utm[:, 0] < x0) & (utm[:, 1] > y0)
    assert inside.sum() > 100 and (inside & hole).sum() > 10 and (inside & ~hole).sum() > 50
    assert np.isfinite(dz["las"][inside]).all() and np.isfinite(dz["laz"][inside]).all()
    assert not np.isfinite(dz["tif"][hole]).any()  # nodata: uncovered, never a height
    shared = inside & ~((utm[:, 0] < x0 + CELL) & (utm[:, 1] > y0 - CELL))  # a cell away from the hole
    assert np.isfinite(dz["tif"][shared]).all()
    np.testing.assert_allclose(dz["las"][shared], dz["tif"][shared], atol=0.01)
    np.testing.assert_allclose(dz["laz"][shared], dz["tif"][shared], atol=0.01)
    np.testing.assert_allclose(dz["las"][inside], dz["laz"][inside], atol=1e-9)
    np.testing.assert_allclose(dz["tif"][shared], truth[shared], atol=0.01)  # and each is the true dz


def planted_workspace(tmp_path: Path, shift: float, ground: float, delivered: bool, crs: str = UTM,
                      metres_per_unit: float = 1.0) -> tuple[Path, Path, Path]:
    """A synthetic workspace whose 3D points sit ``shift`` metres above flat ground at ellipsoidal ``ground``.

    With ``delivered`` the model is written in FRAME's ENU metres (``--model-frame enu:...``);
    otherwise in model units, which the known similarity maps to ENU. Returns the
    workspace, its exact GNSS file and a LAS of the ground.
    """
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    enu = true_metric(np.array([p.xyz for p in reconstruction.points3D.values()]))
    lat, lon, _ = FRAME.geodetic(enu)
    planted = FRAME.enu(lat, lon, np.full(len(lat), ground + shift))
    placed = planted if delivered else (planted - TRUE_TRANSLATION) @ TRUE_ROTATION / TRUE_SCALE
    for point, xyz in zip(reconstruction.points3D.values(), placed, strict=True):
        point.xyz = xyz
    if delivered:  # the cameras too, into ENU metres: rotated by R, centres through the similarity
        for image_id in reconstruction.reg_image_ids():
            image = reconstruction.image(image_id)
            world_from_cam = image.cam_from_world().inverse()
            moved = pycolmap.Rigid3d(pycolmap.Rotation3d(TRUE_ROTATION @ world_from_cam.rotation.matrix()),
                                     true_metric(world_from_cam.translation[None])[0])
            reconstruction.frame(image.frame_id).set_cam_from_world(image.camera_id, moved.inverse())
    reconstruction.write_binary(str(root / "sparse" / "0"))
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(c[None])[0] for n, c in centres.items()})
    x, y, _ = utm_of(np.median(planted, axis=0)[None], crs=crs)[0]
    return root, gnss, SURFACE.write_plane(tmp_path / "ground.las", x, y, 200.0 / metres_per_unit,
                                           0.5 / metres_per_unit, ground / metres_per_unit, crs)


@pytest.mark.parametrize("delivered", [False, True], ids=["after-similarity", "as-delivered"])
def test_a_planted_vertical_shift_reads_back(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                             delivered: bool) -> None:
    shift, ground = -3.0, 480.0  # the points sit 3 m below the true ground
    root, gnss, surface = planted_workspace(tmp_path, shift, ground, delivered)
    extra = ["--model-frame", f"enu:{FRAME.lat0},{FRAME.lon0},{FRAME.h0}"] if delivered else []
    before = hashlib.sha256(surface.read_bytes()).hexdigest()
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", surface, *extra, "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["surface_n"] == 300 and s["surface_n_uncovered"] == 0
    assert s["surface_dz_median_m"] == pytest.approx(shift, rel=0.05)
    assert s["surface_dz_median_m"] == pytest.approx(shift, abs=0.005)  # in fact to millimetres
    assert s["surface_dz_nmad_m"] < 0.005 and s["surface_dz_rmse_m"] == pytest.approx(abs(shift), abs=0.005)
    assert s["surface_dz_p5_m"] <= s["surface_dz_median_m"] <= s["surface_dz_p95_m"]
    assert s["survey_surface"]["n"] == 300 and s["survey_surface"]["mean_u"] == pytest.approx(shift, abs=0.005)
    assert s["surface_compared_as"].startswith("as delivered" if delivered else "after the camera similarity")
    assert s["sample_of"]["surface_dz_median_m"] == ("delivered" if delivered else "in_sample")
    assert hashlib.sha256(surface.read_bytes()).hexdigest() == before  # the input is never modified


def test_the_sample_reads_back_a_flat_surface_offset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Real data: a flat DEM 7 m below the sample's median point height, placed with the align frame."""
    first = run_cli(capsys, "align", "--sample", "--json", "-")
    assert first.code == 0, first.stderr
    s0 = first.json()["summary"]
    similarity = Similarity(s0["similarity"]["scale"], np.array(s0["similarity"]["rotation"]),
                            np.array(s0["similarity"]["translation"]))
    frame = LocalFrame(s0["enu_origin"]["lat"], s0["enu_origin"]["lon"], s0["enu_origin"]["h"])
    points = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0")).points3D.values()
    utm = utm_of(similarity.apply(np.array([p.xyz for p in points])), frame, SAMPLE_UTM)
    height = float(np.median(utm[:, 2])) - 7.0
    x, y = np.median(utm[:, :2], axis=0)
    dem = SURFACE.write_plane(tmp_path / "flat.tif", x, y, 600.0, 2.0, height, SAMPLE_UTM)
    run = run_cli(capsys, "check", "--sample", "--reference-surface", dem, "--output", tmp_path / "check.json",
                  "--json", "-")
    assert run.code in (0, 1, 5), run.stderr
    document = run.json()
    assert document["parameters"]["reference_surface"] == str(dem)
    s = document["align"]["summary"]
    assert s["surface_n"] == len(utm) and s["surface_n_uncovered"] == 0
    assert s["surface_dz_median_m"] == pytest.approx(7.0, abs=0.01)
    assert s["surface_dz_nmad_m"] == pytest.approx(nmad(utm[:, 2]), abs=0.01)
    html = surface_section(s)
    assert html.count("<circle") == len(s["surface_map"]) == len(utm)
    assert f"median {fmt(s['surface_dz_median_m'])} m" in html and "surface" in html
    assert html in render_report(document)  # the report draws the section


def bad_surface(kind: str, folder: Path) -> Path:
    """A surface file that cannot be used: missing, corrupt, without a CRS, of an unknown format, or in degrees."""
    if kind == "missing":
        return folder / "absent.laz"
    if kind == "corrupt-laz":
        (folder / "corrupt.laz").write_bytes(b"LASF" + bytes(range(256)) * 4)
        return folder / "corrupt.laz"
    if kind == "corrupt-tif":
        (folder / "corrupt.tif").write_bytes(b"II*\0" + bytes(500))
        return folder / "corrupt.tif"
    if kind == "geographic-cloud":
        return SURFACE.write_cloud(folder / "lonlat.laz", np.array([[8.54, 47.37, 480.0], [8.55, 47.38, 480.0]]),
                                   "EPSG:4326")
    if kind == "no-crs":
        return SURFACE.write_cloud(folder / "nocrs.las", np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]), None)
    (folder / "ground.xyz").write_text("1 2 3\n")
    return folder / "ground.xyz"


@pytest.mark.parametrize(("kind", "message"), [
    ("missing", "absent.laz: no such file"),
    ("corrupt-laz", "corrupt.laz: not a readable LAS/LAZ file"),
    ("corrupt-tif", "corrupt.tif: not a readable GeoTIFF"),
    ("no-crs", "nocrs.las: the file names no CRS; give it with --surface-crs"),
    ("unknown-format", "expected a .las, .laz, .tif or .tiff file"),
    ("geographic-cloud", "lonlat.laz: a point cloud needs a projected CRS"),
])
def test_bad_surfaces_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str,
                                              message: str) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(c[None])[0] for n, c in centres.items()})
    surface = bad_surface(kind, tmp_path)
    before = surface.read_bytes() if surface.exists() else None
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", surface)
    assert_one_line_error(run)
    assert message in run.stderr
    assert not (root / "holdout_align.json").exists()
    assert (surface.read_bytes() if surface.exists() else None) == before


def test_surface_crs_option_and_coverage(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--surface-crs supplies a missing CRS; an unknown one, or a surface under none of the points, exits 2."""
    import laspy

    root, gnss, surface = planted_workspace(tmp_path, 1.0, 480.0, delivered=False)
    las = laspy.read(str(surface))
    nocrs = SURFACE.write_cloud(tmp_path / "nocrs.las", np.column_stack([las.x, las.y, las.z]), None)
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", nocrs, "--surface-crs", UTM,
                  "--json", "-")
    assert run.code == 0, run.stderr
    assert run.json()["summary"]["surface_dz_median_m"] == pytest.approx(1.0, abs=0.005)
    assert run.json()["summary"]["surface_crs_from"] == "--surface-crs"
    unknown = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", nocrs, "--surface-crs",
                      "EPSG:999999")
    assert_one_line_error(unknown)
    assert "--surface-crs: unknown coordinate reference system" in unknown.stderr
    elsewhere = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", nocrs, "--surface-crs",
                        "EPSG:32633")  # the neighbouring zone: the surface lies 400 km away
    assert_one_line_error(elsewhere)
    assert "none of the delivery's 300 3D points lies over the surface" in elsewhere.stderr


def test_a_surface_in_us_survey_feet_gives_dz_in_metres(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    feet = "+proj=utm +zone=32 +datum=WGS84 +units=us-ft +no_defs"
    root, gnss, surface = planted_workspace(tmp_path, -2.0, 480.0, False, feet, 1200 / 3937)
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", surface, "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["surface_n"] == 300 and s["surface_dz_median_m"] == pytest.approx(-2.0, abs=0.005)


def test_a_dem_in_degrees_keeps_its_heights_in_metres(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, gnss, _ = planted_workspace(tmp_path, 1.5, 480.0, delivered=False)
    dem = SURFACE.write_plane(tmp_path / "wgs84.tif", FRAME.lon0, FRAME.lat0, 0.01, 0.0001, 480.0, "EPSG:4326")
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--reference-surface", dem, "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["surface_n"] == 300 and s["surface_dz_median_m"] == pytest.approx(1.5, abs=0.005)


@pytest.mark.parametrize("radius", [0.05, 0.2, 0.5])
def test_the_cloud_median_is_that_of_every_point_within_the_radius(radius: float) -> None:
    """Against a brute-force median over query_ball_point, sparse (few or none) and dense (above NEIGHBOURS)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(1)
    xy, z = rng.uniform(0, 10, (20_000, 2)), rng.normal(0, 1, 20_000)
    queries = rng.uniform(-1, 11, (3000, 2))
    tree = cKDTree(xy)
    found = tree.query_ball_point(queries, radius)
    brute = np.array([np.median(z[index]) if index else np.nan for index in found])
    got = median_within(tree, z, queries, radius)
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(brute))
    np.testing.assert_array_equal(got[np.isfinite(got)], brute[np.isfinite(brute)])
    counts = np.array([len(index) for index in found])
    assert (counts == 0).any() and (counts[(queries >= 0).all(axis=1) & (queries <= 10).all(axis=1)] > 0).any()
    if radius == 0.5:
        assert (counts > NEIGHBOURS).sum() > 1000  # the exact fallback is exercised
