"""The product readers (``colmap_holdout.io.products``) on exact synthetic files at UTM magnitudes.

Every cloud is written with laspy or plyfile (LAZ in UTM 17N at eastings of 500,000 and
northings of 4,500,000), every grid with rasterio; the points a reader keeps are compared
with a brute-force distance test on the same coordinates, and a grid's windows with the
array it was written from.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, run_cli
from product_files import node_of, write_ept, write_geotiff, write_las, write_ply

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.products import (
    DELIVERY_PRODUCTS,
    cloud_header,
    find_products,
    grid_header,
    product_kind,
    read_cloud_near,
    read_grid_near,
)
from colmap_holdout.io.products import las as las_module
from colmap_holdout.io.products import ply as ply_module
from colmap_holdout.io.products.near import INSIDE, NONE, SHARED, near_queries

pytest.importorskip("laspy", reason="the 'surface' extra (laspy[lazrs], rasterio, plyfile) is not installed")
pytest.importorskip("rasterio", reason="the 'surface' extra (laspy[lazrs], rasterio, plyfile) is not installed")
pytest.importorskip("plyfile", reason="the 'surface' extra (laspy[lazrs], rasterio, plyfile) is not installed")

EAST, NORTH = 500_000.0, 4_500_000.0


def cloud(n: int, seed: int = 0, side: float = 100.0) -> np.ndarray:
    """``n`` points over a ``side`` m square at UTM magnitudes, on a sloped ground."""
    rng = np.random.default_rng(seed)
    x, y = EAST + rng.uniform(0, side, n), NORTH + rng.uniform(0, side, n)
    return np.column_stack([x, y, 250.0 + 0.05 * (x - EAST) - 0.02 * (y - NORTH) + rng.normal(0, 0.1, n)])


def queries(n: int, seed: int = 1, side: float = 100.0) -> np.ndarray:
    """Checkpoints over the square and a little beyond it, some in tight clusters (cells shared by several)."""
    rng = np.random.default_rng(seed)
    spread = np.column_stack([EAST + rng.uniform(-5, side + 5, n), NORTH + rng.uniform(-5, side + 5, n)])
    clustered = spread[: n // 4] + rng.normal(0, 0.7, (n // 4, 2))
    return np.vstack([spread, clustered])


def within(xy: np.ndarray, checkpoints: np.ndarray, radius: float) -> np.ndarray:
    """Brute force: whether each point lies within ``radius`` of some checkpoint (dx^2 + dy^2 <= r^2)."""
    keep = np.zeros(len(xy), dtype=bool)
    for q in checkpoints:
        dx, dy = xy[:, 0] - q[0], xy[:, 1] - q[1]
        keep |= dx * dx + dy * dy <= radius * radius
    return keep


def laspy_points(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The file's x, y, z and classification as laspy reads the whole file."""
    import laspy

    las = laspy.read(str(path))
    return np.column_stack([las.x, las.y, las.z]), np.asarray(las.classification, dtype=np.uint8)


@pytest.mark.parametrize("suffix", ["laz", "las"])
@pytest.mark.parametrize("radius", [0.4, 2.0])
def test_las_keeps_exactly_the_points_within_the_radius(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        suffix: str, radius: float) -> None:
    monkeypatch.setattr(las_module, "CHUNK_POINTS", 7_000)  # many chunks, one partial
    xyz = cloud(50_000)
    classes = np.random.default_rng(2).choice([1, 2, 5, 6], len(xyz))
    path = write_las(tmp_path / f"ground.{suffix}", xyz, classification=classes)
    truth, truth_classes = laspy_points(path)
    checkpoints = queries(120)
    got = read_cloud_near(path, checkpoints, radius)
    keep = within(truth, checkpoints, radius)
    assert 100 < keep.sum() < len(truth) / 2
    np.testing.assert_array_equal(got.xyz, truth[keep])  # the same float64 values, in file order
    np.testing.assert_array_equal(got.classification, truth_classes[keep])
    assert set(np.unique(got.classification)) == {1, 2, 5, 6}
    assert got.xyz.dtype == np.float64 and got.xyz.min(axis=0)[1] > NORTH - 1
    assert got.crs is not None and got.crs.to_epsg() == 32617
    assert got.resolution == 0.001 and got.stored_dtype == "int32-scaled" and got.n_total == 50_000
    assert got.bounds == pytest.approx((truth[:, 0].min(), truth[:, 1].min(), truth[:, 0].max(), truth[:, 1].max()),
                                       abs=1e-9)
    assert got.kind == "cloud" and got.path == path


def test_las_without_queries_keeps_every_point_and_header_reads_no_point(tmp_path: Path) -> None:
    xyz = cloud(3_000)
    path = write_las(tmp_path / "ground.laz", xyz, classification=np.full(len(xyz), 2), scale=0.01)
    got = read_cloud_near(path, None, 1.0)
    truth, _ = laspy_points(path)
    np.testing.assert_array_equal(got.xyz, truth)
    np.testing.assert_allclose(got.xyz, xyz, atol=0.005 + 1e-9)  # the 1 cm scale, half a step at most
    assert (got.classification == 2).all() and got.resolution == 0.01
    header = cloud_header(path)
    assert (header.n_total, header.resolution, header.bounds) == (got.n_total, got.resolution, got.bounds)
    assert header.crs is not None and header.crs.to_epsg() == 32617
    empty = read_cloud_near(path, np.empty((0, 2)), 5.0)
    assert empty.xyz.shape == (0, 3) and empty.classification is not None and len(empty.classification) == 0


def test_a_checkpoint_on_a_point_with_radius_zero_keeps_that_point(tmp_path: Path) -> None:
    xyz = cloud(2_000)
    path = write_las(tmp_path / "ground.laz", xyz)
    truth, _ = laspy_points(path)
    got = read_cloud_near(path, truth[[5, 900], :2], 0.0)
    np.testing.assert_array_equal(got.xyz, truth[[5, 900]])
    with_heights = read_cloud_near(path, truth[[5, 900]], 0.0)  # checkpoints with their heights: x, y are used
    np.testing.assert_array_equal(with_heights.xyz, truth[[5, 900]])


def test_the_cell_grid_marks_inside_single_and_shared_cells() -> None:
    """The grid's codes agree with a direct test of each cell against every query."""
    checkpoints = np.array([[EAST + 10.0, NORTH + 10.0], [EAST + 10.8, NORTH + 10.3], [EAST + 30.0, NORTH + 12.0]])
    radius = 2.0
    near = near_queries(checkpoints, radius)
    rows, columns = near.shape
    code = near.code.reshape(rows, columns)
    assert (code == INSIDE).sum() > 0 and (code >= 0).sum() > 0 and (code <= SHARED).sum() > 0
    centres_x = near.origin[0] + (np.arange(columns) + 0.5) * near.cell
    centres_y = near.origin[1] + (np.arange(rows) + 0.5) * near.cell
    gx, gy = np.meshgrid(centres_x, centres_y)
    half = near.cell / 2
    for q in checkpoints:  # a cell within the radius of a query is never unmarked; one wholly inside is INSIDE
        nearest = np.hypot(np.maximum(np.abs(gx - q[0]) - half, 0), np.maximum(np.abs(gy - q[1]) - half, 0))
        farthest = np.hypot(np.abs(gx - q[0]) + half, np.abs(gy - q[1]) + half)
        assert (code[nearest <= radius] != NONE).all()
        assert (code[farthest < radius * 0.9] == INSIDE).all()
    far = np.min([np.hypot(np.maximum(np.abs(gx - q[0]) - half, 0), np.maximum(np.abs(gy - q[1]) - half, 0))
                  for q in checkpoints], axis=0)
    assert (code[far > radius + near.cell] == NONE).all()


@pytest.mark.parametrize("dtype", ["f4", "f8"])
def test_ply_keeps_exactly_the_points_within_the_radius(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                        dtype: str) -> None:
    monkeypatch.setattr(ply_module, "CHUNK_POINTS", 4_096)
    monkeypatch.setattr(ply_module, "THREADED_POINTS", 10_000)  # the two-thread scan, on a small file
    xyz = cloud(40_000, seed=3)
    path = write_ply(tmp_path / "fused.ply", xyz, dtype)
    stored = xyz.astype(np.float32).astype(np.float64) if dtype == "f4" else xyz
    checkpoints = queries(100, seed=4)
    got = read_cloud_near(path, checkpoints, 1.5)
    keep = within(stored, checkpoints, 1.5)
    assert 100 < keep.sum() < len(xyz) / 2
    np.testing.assert_array_equal(got.xyz, stored[keep])
    assert got.crs is None and got.classification is None and got.n_total == len(xyz)
    if dtype == "f4":  # float32 at a northing of 4,500,000 steps by 0.5 m
        assert got.stored_dtype == "float32" and got.resolution == 0.5
    else:
        assert got.stored_dtype == "float64" and got.resolution == float(np.spacing(stored[:, 1].max()))
    assert got.bounds == (stored[:, 0].min(), stored[:, 1].min(), stored[:, 0].max(), stored[:, 1].max())
    header = cloud_header(path)
    assert (header.resolution, header.bounds, header.n_total) == (got.resolution, got.bounds, got.n_total)


def test_ply_in_a_model_frame_reports_its_float32_step(tmp_path: Path) -> None:
    """Small model-frame coordinates (a COLMAP fused.ply before georeferencing): steps of 2^-18 at |z| up to 40."""
    rng = np.random.default_rng(5)
    xyz = rng.uniform(-20.0, 20.0, (5_000, 3))
    xyz[0] = [3.0, -39.5, 1.0]
    path = write_ply(tmp_path / "fused.ply", xyz)
    got = read_cloud_near(path, None, 1.0)
    np.testing.assert_array_equal(got.xyz, xyz.astype(np.float32).astype(np.float64))
    assert got.resolution == float(np.spacing(np.float32(39.5))) == 2.0 ** -18


def test_ply_classification_and_ascii_ply(tmp_path: Path) -> None:
    xyz = cloud(2_000, seed=6)
    classes = np.random.default_rng(7).choice([1, 2], len(xyz))
    checkpoints = queries(30, seed=8)
    keep = within(xyz.astype(np.float32).astype(np.float64), checkpoints, 3.0)
    binary = read_cloud_near(write_ply(tmp_path / "classified.ply", xyz, classification=classes), checkpoints, 3.0)
    np.testing.assert_array_equal(binary.classification, classes[keep])
    text = read_cloud_near(write_ply(tmp_path / "ascii.ply", xyz, text=True), checkpoints, 3.0)
    np.testing.assert_array_equal(text.xyz, binary.xyz)


def test_ply_nan_coordinates_are_never_kept(tmp_path: Path) -> None:
    xyz = cloud(3_000, seed=9)
    xyz[::7, 0] = np.nan
    checkpoints = queries(40, seed=10)
    got = read_cloud_near(write_ply(tmp_path / "nan.ply", xyz), checkpoints, 4.0)
    stored = xyz.astype(np.float32).astype(np.float64)
    keep = within(stored, checkpoints, 4.0)
    np.testing.assert_array_equal(got.xyz, stored[keep])
    assert np.isfinite(got.xyz).all()
    assert got.bounds[0] == np.nanmin(stored[:, 0])


@pytest.fixture(scope="module")
def ept_made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray, np.ndarray, dict[str, int]]:
    """An EPT of 30,000 points, written once (about a hundred LAZ tiles)."""
    xyz = cloud(30_000, seed=11, side=200.0)
    classes = np.random.default_rng(12).choice([1, 2, 3], len(xyz)).astype(np.uint8)
    folder = tmp_path_factory.mktemp("ept") / "entwine_pointcloud"
    return folder, xyz, classes, write_ept(folder, xyz, classes)


@pytest.fixture
def ept(ept_made: tuple[Path, np.ndarray, np.ndarray, dict[str, int]],
        tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray, dict[str, int]]:
    """A copy of the EPT that a test may damage."""
    import shutil

    folder, xyz, classes, hierarchy = ept_made
    shutil.copytree(folder, tmp_path / "entwine_pointcloud")
    return tmp_path / "entwine_pointcloud", xyz, classes, hierarchy


def test_ept_reads_the_tiles_near_the_queries_and_each_point_once(
        ept: tuple[Path, np.ndarray, np.ndarray, dict[str, int]]) -> None:
    folder, xyz, classes, hierarchy = ept
    assert sum(hierarchy.values()) == len(xyz) and any(k.startswith("2-") for k in hierarchy)
    assert json.loads((folder / "ept-hierarchy" / "0-0-0-0.json").read_text())["1-0-0-0"] == -1  # a subtree file
    stored = np.round(xyz, 3)  # the tiles' millimetre scale
    checkpoints = queries(60, seed=13, side=200.0)
    for path in (folder, folder / "ept.json"):
        got = read_cloud_near(path, checkpoints, 2.5)
        keep = within(stored, checkpoints, 2.5)
        order = np.lexsort(got.xyz.T[::-1])
        truth = np.lexsort(stored[keep].T[::-1])
        np.testing.assert_allclose(got.xyz[order], stored[keep][truth], atol=1e-6)
        np.testing.assert_array_equal(got.classification[order], classes[keep][truth])
        assert got.n_total == len(xyz) and got.resolution == 0.001 and got.stored_dtype == "int32-scaled"
        assert got.crs is not None and got.crs.to_epsg() == 32617
        assert got.bounds == pytest.approx((xyz[:, 0].min(), xyz[:, 1].min(), xyz[:, 0].max(), xyz[:, 1].max()))
    every = read_cloud_near(folder, None, 1.0)
    assert len(every.xyz) == len(xyz)


def test_ept_leaves_far_tiles_unread(ept: tuple[Path, np.ndarray, np.ndarray, dict[str, int]]) -> None:
    """Checkpoints in the south-west corner: a north-east tile is never opened (deleting it changes nothing)."""
    folder, xyz, _, hierarchy = ept
    metadata = json.loads((folder / "ept.json").read_text())
    far = [k for k in hierarchy if k.startswith("2-3-3-")]
    assert far
    for key in far:
        (folder / "ept-data" / f"{key}.laz").unlink()
    checkpoints = np.array([[xyz[:, 0].min() + 5, xyz[:, 1].min() + 5]])
    got = read_cloud_near(folder, checkpoints, 3.0)
    stored = np.round(xyz, 3)
    assert len(got.xyz) == within(stored, checkpoints, 3.0).sum() > 0
    assert (node_of(got.xyz, metadata["bounds"], 2)[:, :2] == 0).all()
    with pytest.raises(BadInputError, match=r"ept\.json: its tile ept-data/2-3-3-\d\.laz is missing"):
        read_cloud_near(folder, None, 1.0)


def test_ept_with_a_gzip_hierarchy_reads_the_same(ept: tuple[Path, np.ndarray, np.ndarray, dict[str, int]]) -> None:
    import gzip

    folder = ept[0]
    checkpoints = queries(40, seed=15, side=200.0)
    plain = read_cloud_near(folder, checkpoints, 2.0)
    for name in (folder / "ept-hierarchy").glob("*.json"):
        name.with_suffix(".json.gz").write_bytes(gzip.compress(name.read_bytes()))
        name.unlink()
    metadata = json.loads((folder / "ept.json").read_text())
    (folder / "ept.json").write_text(json.dumps({**metadata, "hierarchyType": "gzip"}))
    zipped = read_cloud_near(folder, checkpoints, 2.0)
    np.testing.assert_array_equal(zipped.xyz, plain.xyz)
    assert len(plain.xyz) > 100


def rewrite_metadata(folder: Path, **changes: object) -> None:
    metadata = json.loads((folder / "ept.json").read_text())
    (folder / "ept.json").write_text(json.dumps({**metadata, **changes}))


@pytest.mark.parametrize(("damage", "message"), [
    (lambda f: (f / "ept.json").write_text("{not json"), "not a readable Entwine Point Tiles ept.json"),
    (lambda f: rewrite_metadata(f, dataType="binary"), "dataType 'binary': only 'laszip' tiles are read"),
    (lambda f: rewrite_metadata(f, schema=[{"name": "X"}]), "the schema has no X, Y and Z"),
    (lambda f: (f / "ept.json").write_text(json.dumps({"bounds": [1, 2, 3], "points": 5})), "'bounds' is not a list"),
    (lambda f: (f / "ept-hierarchy" / "1-0-0-0.json").unlink(), "hierarchy file ept-hierarchy/1-0-0-0.json is missing"),
    (lambda f: (f / "ept-hierarchy" / "0-0-0-0.json").write_text('{"0-0-0-0": "many"}'), "is not a point count"),
    (lambda f: (f / "ept-data" / "0-0-0-0.laz").write_bytes(b"LASF" + bytes(300)), "not a readable LAS/LAZ file"),
])
def test_a_damaged_ept_is_bad_input_naming_the_file(ept: tuple[Path, np.ndarray, np.ndarray, dict[str, int]],
                                                     damage: object, message: str) -> None:
    folder = ept[0]
    damage(folder)  # type: ignore[operator]
    with pytest.raises(BadInputError, match=message) as caught:
        read_cloud_near(folder, None, 1.0)
    assert str(folder) in str(caught.value) and "\n" not in str(caught.value)


def dsm(rows: int = 120, cols: int = 150) -> np.ndarray:
    """A float32 grid with a nodata block; cell (r, c) holds r * 1000 + c, so each cell names itself."""
    grid = (np.arange(rows)[:, None] * 1000.0 + np.arange(cols)[None, :]).astype(np.float32)
    grid[40:50, 60:75] = -9999.0
    return grid


@pytest.mark.parametrize("tiled", [False, True])
def test_grid_windows_hold_the_cells_within_the_radius_and_the_2x2(tmp_path: Path, tiled: bool) -> None:
    grid, cell = dsm(), 0.5
    west, north = EAST + 0.25, NORTH + 60.0  # 150 x 120 cells of 0.5 m
    path = write_geotiff(tmp_path / "dsm.tif", grid, west, north, cell, tiled=tiled)
    rng = np.random.default_rng(14)
    checkpoints = np.vstack([
        np.column_stack([west + rng.uniform(0, 75, 200), north - rng.uniform(0, 60, 200)]),
        [[west + 0.1, north - 0.1], [west + 74.9, north - 59.9]],  # in the corner cells: clipped windows
        [[west - 50.0, north], [west + 10.0, north + 30.0], [np.nan, north]],  # outside: no window
    ])
    radius = 1.3
    windows = read_grid_near(path, checkpoints, radius)
    assert windows.crs is not None and windows.crs.to_epsg() == 32617 and windows.nodata == -9999.0
    assert windows.resolution == (0.5, 0.5) and windows.kind == "dem" and windows.shape == (120, 150)
    assert windows.bounds == pytest.approx((west, north - 60.0, west + 75.0, north))
    assert windows.transform.c == west and windows.transform.f == north
    expected = np.where(grid == -9999.0, np.nan, grid.astype(np.float64))
    centres_col, centres_row = np.arange(150) + 0.5, np.arange(120) + 0.5
    for q, window in zip(checkpoints, windows.windows, strict=True):
        col, row = (q[0] - west) / cell, (north - q[1]) / cell
        # the window: every cell whose centre lies within the radius, and the 2 x 2 around the checkpoint, in the grid
        r0, c0 = (int(np.floor(row - 0.5)), int(np.floor(col - 0.5))) if np.isfinite(col) else (-9, -9)
        want_rows = np.union1d(np.flatnonzero(np.abs(centres_row - row) * cell <= radius), [r0, r0 + 1])
        want_cols = np.union1d(np.flatnonzero(np.abs(centres_col - col) * cell <= radius), [c0, c0 + 1])
        want_rows = want_rows[(want_rows >= 0) & (want_rows < 120)]
        want_cols = want_cols[(want_cols >= 0) & (want_cols < 150)]
        if not len(want_rows) or not len(want_cols):
            assert window is None
            continue
        assert window is not None
        rows, cols = window.values.shape
        assert (window.row0, window.row0 + rows - 1) == (want_rows.min(), want_rows.max())
        assert (window.col0, window.col0 + cols - 1) == (want_cols.min(), want_cols.max())
        np.testing.assert_array_equal(window.values, expected[window.row0:window.row0 + rows,
                                                              window.col0:window.col0 + cols])
        assert not window.values.flags.writeable
    assert sum(w is None for w in windows.windows) == 3
    assert any(w is not None and np.isnan(w.values).any() for w in windows.windows)  # the nodata block
    header = grid_header(path)
    assert (header.shape, header.resolution, header.nodata) == ((120, 150), (0.5, 0.5), -9999.0)


def test_grid_radius_zero_gives_the_2x2_for_bilinear(tmp_path: Path) -> None:
    grid = dsm()
    path = write_geotiff(tmp_path / "dtm.tif", grid, EAST, NORTH + 120.0, 1.0)
    q = np.array([[EAST + 10.7, NORTH + 120.0 - 20.2]])  # col 10.7, row 20.2: centres 10/11 and 19/20
    window = read_grid_near(path, q, 0.0).windows[0]
    assert window is not None and (window.row0, window.col0) == (19, 10)
    np.testing.assert_array_equal(window.values, [[19010.0, 19011.0], [20010.0, 20011.0]])


def test_product_kind_and_the_products_of_a_delivery(tmp_path: Path) -> None:
    xyz = cloud(500)
    assert product_kind(write_las(tmp_path / "a.laz", xyz)) == "cloud"
    assert product_kind(write_ply(tmp_path / "a.PLY", xyz)) == "cloud"
    assert product_kind(write_geotiff(tmp_path / "a.tif", dsm(), EAST, NORTH, 1.0)) == "dem"
    write_ept(tmp_path / "ept", xyz, np.ones(len(xyz), np.uint8))
    assert product_kind(tmp_path / "ept") == product_kind(tmp_path / "ept" / "ept.json") == "cloud"
    assert find_products(tmp_path) == []
    for name in reversed(DELIVERY_PRODUCTS):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"")
    assert find_products(tmp_path) == [tmp_path / name for name in DELIVERY_PRODUCTS]
    assert [p.name for p in find_products(tmp_path)] == ["fused.ply", "odm_georeferenced_model.laz", "ept.json",
                                                        "dsm.tif", "dtm.tif"]
    (tmp_path / "odm_dem" / "dsm.tif").unlink()
    assert tmp_path / "odm_dem" / "dsm.tif" not in find_products(tmp_path)


def corrupt_las(folder: Path) -> Path:
    path = write_las(folder / "corrupt.laz", cloud(100))
    data = bytearray(path.read_bytes())
    data[100:104] = (4_000_000_000).to_bytes(4, "little")  # the VLR count
    path.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize(("make", "message"), [
    (lambda f: f / "absent.laz", "absent.laz: no such file"),
    (lambda f: (f / "points.xyz").write_text("1 2 3\n") and f / "points.xyz", "points.xyz: expected a point cloud"),
    (lambda f: (f / "notes.txt").write_text("dsm\n") and f / "notes.txt", "notes.txt: expected a point cloud"),
    (corrupt_las, "corrupt.laz: not a readable LAS/LAZ file (corrupt header: 4000000000 VLRs"),
    (lambda f: (f / "junk.las").write_bytes(b"LASF" + bytes(range(256)) * 4) and f / "junk.las",
     "junk.las: not a readable LAS/LAZ file"),
    (lambda f: (f / "junk.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex x\n")
     and f / "junk.ply", "junk.ply: not a readable PLY file"),
    (lambda f: (f / "faces.ply").write_text("ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int i\n"
                                            "end_header\n") and f / "faces.ply", "faces.ply: a PLY without a vertex"),
    (lambda f: (f / "junk.tif").write_bytes(b"II*\0" + bytes(500)) and f / "junk.tif",
     "junk.tif: not a readable GeoTIFF"),
])
def test_bad_products_are_one_line_naming_the_file(tmp_path: Path, make: object, message: str) -> None:
    path = make(tmp_path)  # type: ignore[operator]
    before = path.read_bytes() if path.exists() else None
    with pytest.raises(BadInputError) as caught:
        kind = product_kind(path)
        if kind == "dem":
            read_grid_near(path, np.array([[EAST, NORTH]]), 1.0)
        else:
            read_cloud_near(path, np.array([[EAST, NORTH]]), 1.0)
    text = str(caught.value)
    assert message in text and "\n" not in text and text.startswith(f"product {path}")
    assert (path.read_bytes() if path.exists() else None) == before  # never modified


def test_a_reference_surface_with_a_corrupt_vlr_count_exits_2(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """The moved corrupt-header check still guards ``--reference-surface`` (one line, exit 2)."""
    run = run_cli(capsys, "align", "--sample", "--reference-surface", corrupt_las(tmp_path))
    assert_one_line_error(run)
    assert "--reference-surface" in run.stderr and "corrupt header: 4000000000 VLRs" in run.stderr

