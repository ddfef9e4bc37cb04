"""Surface heights at checkpoints (SPEC "Surfaces tested"): exact on a plane, the full triangulation's triangle.

The surfaces are the analytic ones of :mod:`elevation_scenes`, sampled at UTM magnitudes
(E 512,000, N 4,512,000) as a 50 points/m^2 cloud and a 0.5 m grid. On a plane every
height is exact (TIN and bilinear interpolation reproduce planes), so dz is the planted
offset to 1e-6 m; on the curved terrain the local triangle is compared with the one of a
triangulation of the whole cloud.
"""

from __future__ import annotations

import math

import elevation_scenes as scenes
import numpy as np
import pytest
from scipy.spatial import Delaunay

from colmap_holdout.accuracy.elevation import tin
from colmap_holdout.accuracy.elevation.grid import grid_heights, grid_read_radius
from colmap_holdout.accuracy.elevation.heights import SurfaceUnits
from colmap_holdout.accuracy.elevation.points3d import plane_heights
from colmap_holdout.accuracy.elevation.result import CLOUD, DEM, POINTS3D, SurfaceInfo, evaluate_surface
from colmap_holdout.accuracy.elevation.states import (
    MEASURED,
    NO_SURFACE,
    STEEP,
    ElevationSettings,
    SurfaceCheckpoints,
)
from colmap_holdout.accuracy.elevation.tin import GROUND_NOTE, cloud_read_radius_m, tin_heights

PLANE = scenes.plane()
SETTINGS = ElevationSettings(vertical_tolerance_m=0.1)
EXTENT = (scenes.E0, scenes.N0, scenes.E0 + scenes.SIZE, scenes.N0 + scenes.SIZE)


@pytest.fixture(scope="module")
def plane_cloud() -> np.ndarray:
    return scenes.cloud(PLANE)


@pytest.fixture(scope="module")
def terrain_cloud() -> np.ndarray:
    return scenes.cloud(scenes.terrain, seed=2)


@pytest.fixture(scope="module")
def small_terrain() -> np.ndarray:
    """A 20 m square of the terrain: its whole triangulation is the reference."""
    return scenes.cloud(scenes.terrain, seed=3, size=20.0)


def surface_checkpoints(xy: np.ndarray, z: np.ndarray, codes: tuple[str | None, ...] | None = None
                        ) -> SurfaceCheckpoints:
    return SurfaceCheckpoints(tuple(f"cp{i:02d}" for i in range(len(z))), xy[:, 0], xy[:, 1], z,
                              codes or (None,) * len(z))


def full_triangulation_heights(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Heights in the Delaunay triangulation of the whole cloud (shifted to the scene corner, where Qhull is exact).

    The holding triangle is found by testing every triangle's edges, and its height by
    solving for the plane through its corners: nothing shared with the code under test.
    """
    offsets = points[:, :2] - [scenes.E0, scenes.N0]
    simplices = Delaunay(offsets).simplices
    corners = offsets[simplices]
    heights = []
    for query in queries - [scenes.E0, scenes.N0]:
        a, b, c = (corners[:, k] - query for k in range(3))
        sides = np.stack([u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0] for u, v in ((a, b), (b, c), (c, a))], axis=1)
        holding = np.flatnonzero((sides >= 0).all(axis=1) | (sides <= 0).all(axis=1))
        assert len(holding) >= 1
        corner_ids = simplices[holding[0]]
        design = np.column_stack([offsets[corner_ids] - query, np.ones(3)])
        heights.append(float(np.linalg.solve(design, points[corner_ids, 2])[2]))
    return np.array(heights)


def test_tin_and_bilinear_heights_on_a_plane_equal_the_analytic_ones(plane_cloud: np.ndarray) -> None:
    xy, _, _ = scenes.checkpoints(PLANE)
    truth = PLANE(xy[:, 0], xy[:, 1])
    triangles = tin_heights(plane_cloud, xy)
    assert set(triangles.reasons) == {None}
    assert np.abs(triangles.z - truth).max() < 1e-6
    assert triangles.n_used.tolist() == [3] * 40
    np.testing.assert_allclose(triangles.slope, math.hypot(*scenes.GRADIENT), atol=1e-9)
    grid = scenes.grid(PLANE)
    cells = grid_heights(grid.transform, grid.windows(xy, 2.0), xy)
    assert set(cells.reasons) == {None}
    assert np.abs(cells.z - truth).max() < 1e-6
    assert cells.n_used.tolist() == [4] * 40
    np.testing.assert_allclose(cells.slope, math.hypot(*scenes.GRADIENT), atol=1e-9)
    coarse = scenes.grid(PLANE, cell=2.0)  # no cell centre within 1 m of most checkpoints: the four give the slope
    sparse = grid_heights(coarse.transform, coarse.windows(xy, grid_read_radius(1.0, 2.0)), xy)
    assert np.abs(sparse.z - truth).max() < 1e-6
    np.testing.assert_allclose(sparse.slope, math.hypot(*scenes.GRADIENT), atol=1e-9)


def test_the_local_triangle_is_the_full_triangulations_on_curved_terrain(small_terrain: np.ndarray) -> None:
    xy, _, _ = scenes.checkpoints(scenes.terrain, seed=11, size=20.0)
    local = tin_heights(small_terrain, xy)
    assert set(local.reasons) == {None}
    np.testing.assert_allclose(local.z, full_triangulation_heights(small_terrain, xy), rtol=0, atol=1e-9)
    # and the TIN is close to the terrain itself (a 50 points/m^2 cloud on a gentle curvature)
    assert np.abs(local.z - scenes.terrain(xy[:, 0], xy[:, 1])).max() < 2e-3


def test_bilinear_heights_on_curved_terrain_equal_a_direct_interpolation() -> None:
    grid = scenes.grid(scenes.terrain)
    xy, _, _ = scenes.checkpoints(scenes.terrain, seed=12)
    cells = grid_heights(grid.transform, grid.windows(xy, 2.0), xy)
    col = (xy[:, 0] - scenes.E0) / 0.5 - 0.5
    row = (scenes.N0 + scenes.SIZE - xy[:, 1]) / 0.5 - 0.5
    c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
    fx, fy = col - c0, row - r0
    v = grid.values
    direct = ((1 - fx) * (1 - fy) * v[r0, c0] + fx * (1 - fy) * v[r0, c0 + 1] + (1 - fx) * fy * v[r0 + 1, c0]
              + fx * fy * v[r0 + 1, c0 + 1])
    np.testing.assert_allclose(cells.z, direct, rtol=0, atol=1e-9)
    assert np.abs(cells.z - scenes.terrain(xy[:, 0], xy[:, 1])).max() < 0.01


def test_every_checkpoint_is_measured_at_utm_magnitudes(terrain_cloud: np.ndarray) -> None:
    xy, z, offsets = scenes.checkpoints(scenes.terrain)
    points = surface_checkpoints(xy, z)
    grid = scenes.grid(scenes.terrain)
    results = [
        evaluate_surface(SurfaceInfo("cloud.laz", CLOUD, None, "EPSG:32633", EXTENT), points,
                         tin_heights(terrain_cloud, xy), SETTINGS),
        evaluate_surface(SurfaceInfo("dsm.tif", DEM, None, "EPSG:32633", EXTENT), points,
                         grid_heights(grid.transform, grid.windows(xy, 2.0), xy), SETTINGS),
        evaluate_surface(SurfaceInfo("points3D", POINTS3D, None, "EPSG:32633", EXTENT), points,
                         plane_heights(terrain_cloud[::20], xy), SETTINGS),
    ]
    for result in results:
        assert [row.state for row in result.rows] == [MEASURED] * 40, result.surface
        assert result.n_measured == 40 and result.n_no_surface == 0
        measured = np.array([row.dz_m for row in result.rows])
        assert np.abs(measured - offsets).max() < 0.01, result.surface


def test_a_20_percent_slope_makes_points_steep() -> None:
    steep_plane = scenes.plane(0.2, 0.0)
    points3d = scenes.cloud(steep_plane)
    xy, z, offsets = scenes.checkpoints(steep_plane)
    heights = tin_heights(points3d, xy)
    np.testing.assert_allclose(heights.slope, 0.2, atol=1e-9)
    info = SurfaceInfo("steep.laz", CLOUD, None, "EPSG:32633", EXTENT)
    result = evaluate_surface(info, surface_checkpoints(xy, z), heights, SETTINGS)
    assert [row.state for row in result.rows] == [STEEP] * 40
    assert result.n_steep == 40 and result.n_measured == 0 and result.nva.n == 0
    np.testing.assert_allclose([row.dz_m for row in result.rows], offsets, atol=1e-6)  # dz shown
    assert result.rmse_all_m == pytest.approx(float(np.sqrt(np.mean(offsets ** 2))), abs=1e-9)
    assert "steep_share" in result.warning_codes and result.verdict == "UNVERIFIED"
    lenient = evaluate_surface(info, surface_checkpoints(xy, z), heights,
                               ElevationSettings(vertical_tolerance_m=0.1, max_slope_percent=25))
    assert lenient.n_measured == 40 and lenient.verdict == "PASS"


def test_vegetation_above_classified_ground_is_ignored(plane_cloud: np.ndarray) -> None:
    rng = np.random.default_rng(5)
    vegetation = scenes.cloud(PLANE, density=30, seed=6)
    vegetation[:, 2] += rng.uniform(0.3, 8.0, len(vegetation))
    points = np.vstack([plane_cloud, vegetation])
    classes = np.concatenate([np.full(len(plane_cloud), 2), rng.integers(3, 6, len(vegetation))]).astype(np.uint8)
    xy, _, _ = scenes.checkpoints(PLANE)
    truth = PLANE(xy[:, 0], xy[:, 1])
    classified = tin_heights(points, xy, classification=classes)
    assert np.abs(classified.z - truth).max() < 1e-6
    assert set(classified.notes) == {GROUND_NOTE}
    unclassified = tin_heights(points, xy)
    assert (np.abs(unclassified.z - truth) > 0.1).sum() > 10  # the vegetation would have lifted the surface
    assert set(unclassified.notes) == {None}
    never_ground = tin_heights(points, xy, classification=np.ones(len(points), dtype=np.uint8))
    np.testing.assert_array_equal(never_ground.z, unclassified.z)  # a cloud without class 2: every point


def test_the_points_read_around_the_checkpoints_give_the_whole_clouds_heights(terrain_cloud: np.ndarray) -> None:
    """What the reader keeps (the points within cloud_read_radius_m of some checkpoint) is enough."""
    rng = np.random.default_rng(10)
    classes = np.where(rng.uniform(size=len(terrain_cloud)) < 0.6, 2, 4).astype(np.uint8)
    lifted = terrain_cloud.copy()
    lifted[classes == 4, 2] += 2.0
    xy, _, _ = scenes.checkpoints(scenes.terrain)
    radius = cloud_read_radius_m()
    near = np.zeros(len(lifted), dtype=bool)
    for x, y in xy:
        near |= np.hypot(lifted[:, 0] - x, lifted[:, 1] - y) <= radius
    assert radius == 3.0 and near.mean() < 0.9
    whole = tin_heights(lifted, xy, classification=classes)
    read = tin_heights(lifted[near], xy, classification=classes[near], read_radius=radius)
    assert set(read.reasons) == {None}
    np.testing.assert_array_equal(read.z, whole.z)
    np.testing.assert_allclose(read.slope, whole.slope, rtol=0, atol=1e-12)


def test_a_checkpoint_outside_is_no_surface_with_its_reason(plane_cloud: np.ndarray) -> None:
    xy, z, _ = scenes.checkpoints(PLANE)
    xy = np.vstack([xy, [scenes.E0 + 60.0, scenes.N0 + 20.0]])
    z = np.append(z, 120.0)
    heights = tin_heights(plane_cloud, xy)
    assert heights.reasons[-1] == "outside every triangle of the cloud" and math.isnan(heights.z[-1])
    result = evaluate_surface(SurfaceInfo("cloud.laz", CLOUD, None, "EPSG:32633", EXTENT), surface_checkpoints(xy, z),
                              heights, SETTINGS)
    last = result.rows[-1]
    assert (last.state, last.reason, last.z_surface, last.dz_m) == (NO_SURFACE, "outside the product's extent", None,
                                                                     None)
    assert result.n_no_surface == 1 and result.n_measured == 40
    grid = scenes.grid(PLANE)
    windows = grid.windows(xy, 2.0)
    assert windows[-1] is None
    holed = windows[0]
    assert holed is not None
    holed.values[:, :] = np.nan  # nodata around the first checkpoint
    cells = grid_heights(grid.transform, windows, xy)
    assert cells.reasons[-1] == "outside the grid"
    assert cells.reasons[0] == "no data: a nodata cell among the four around it"
    assert set(cells.reasons[1:-1]) == {None}


def test_a_long_edge_gives_no_surface_and_a_wider_limit_the_full_triangulations_triangle(
        small_terrain: np.ndarray) -> None:
    terrain = small_terrain
    xy, _, _ = scenes.checkpoints(scenes.terrain, count=3, seed=4, size=20.0)
    hole = np.zeros(len(terrain), dtype=bool)
    for x, y in xy:
        hole |= np.hypot(terrain[:, 0] - x, terrain[:, 1] - y) < 2.0
    holed = terrain[~hole]
    strict = tin_heights(holed, xy)
    assert all(reason is not None and "--max-edge 1 m" in reason for reason in strict.reasons)
    wide = tin_heights(holed, xy, max_edge_m=5.0)  # the triangle across the hole: found by doubling the 64
    assert set(wide.reasons) == {None}
    np.testing.assert_allclose(wide.z, full_triangulation_heights(holed, xy), rtol=0, atol=1e-9)


def test_a_circumcircle_beyond_the_points_read_is_too_sparse() -> None:
    query = np.array([[scenes.E0 + 10.0, scenes.N0 + 10.0]])
    corners = query[0] + np.array([[-0.45, -0.1], [0.45, -0.1], [0.0, 0.2]])
    points = np.column_stack([corners, PLANE(corners[:, 0], corners[:, 1])])
    sparse = tin_heights(points, query, read_radius=0.5)  # circumcircle: 0.2875 + 0.4875 from the checkpoint
    assert sparse.reasons[0] is not None and sparse.reasons[0].startswith("too sparse")
    whole = tin_heights(points, query)
    assert whole.reasons == (None,) and abs(whole.z[0] - PLANE(query[:, 0], query[:, 1])[0]) < 1e-9


def test_the_3d_points_plane_trims_a_planted_outlier() -> None:
    rng = np.random.default_rng(8)
    query = np.array([[scenes.E0 + 5.0, scenes.N0 + 5.0]])
    xy = query[0] + rng.uniform(-2.0, 2.0, size=(30, 2))
    z = PLANE(xy[:, 0], xy[:, 1]) + rng.normal(0.0, 0.01, 30)
    outlier = np.array([[query[0, 0] + 1.0, query[0, 1], PLANE(query[:, 0] + 1.0, query[:, 1])[0] + 4.0]])
    points = np.vstack([np.column_stack([xy, z]), outlier])
    inside = np.hypot(*(points[:, :2] - query[0]).T) <= 3.0
    result = plane_heights(points, query)
    design = np.column_stack([points[inside, :2] - query[0], np.ones(inside.sum())])
    untrimmed = np.linalg.lstsq(design, points[inside, 2], rcond=None)[0][2]
    clean = np.linalg.lstsq(design[:-1], points[inside, 2][:-1], rcond=None)[0]
    assert result.n_used[0] == inside.sum() - 1
    assert result.z[0] == pytest.approx(clean[2], abs=1e-9)
    assert abs(untrimmed - result.z[0]) > 0.05  # the outlier would have lifted the plane
    assert result.slope[0] == pytest.approx(math.hypot(clean[0], clean[1]), abs=1e-12)


def test_the_3d_points_plane_needs_five_points_and_keeps_its_first_fit_when_the_trim_leaves_fewer() -> None:
    query = np.array([[scenes.E0, scenes.N0]])
    offsets = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [0.5, 0.5]])
    z = np.array([1.0, 2.0, 3.0, 4.0, 0.0]) * 0.01 + np.array([0, 0, 0, 0, 3.0])
    points = np.column_stack([query[0] + offsets, z])
    few = plane_heights(points[:4], query)
    assert few.reasons[0] == "too few points: 4 within 3 m (5 needed)"
    five = plane_heights(points, query)
    first = np.linalg.lstsq(np.column_stack([offsets, np.ones(5)]), z, rcond=None)[0]
    assert five.n_used[0] == 5 and five.z[0] == pytest.approx(first[2], abs=1e-12)


def test_lengths_in_metres_are_converted_for_a_crs_in_feet() -> None:
    rng = np.random.default_rng(9)
    foot = 0.3048
    ticks = np.arange(0.2, scenes.SIZE, 0.4)
    xy = np.stack(np.meshgrid(ticks, ticks), axis=-1).reshape(-1, 2) + rng.uniform(-0.05, 0.05, (len(ticks) ** 2, 2))
    xy += [scenes.E0, scenes.N0]
    metres = np.column_stack([xy, PLANE(xy[:, 0], xy[:, 1])])
    feet = metres / foot
    cp_xy, cp_z, offsets = scenes.checkpoints(PLANE)
    units = SurfaceUnits(foot, foot)
    heights = tin_heights(feet, cp_xy / foot, units=units)
    assert set(heights.reasons) == {None}  # edges of about 2 ft, within --max-edge 1 m = 3.28 ft
    np.testing.assert_allclose(heights.slope, math.hypot(*scenes.GRADIENT), atol=1e-9)
    result = evaluate_surface(SurfaceInfo("feet.laz", CLOUD, None, "EPSG:2264", None, units),
                              surface_checkpoints(cp_xy / foot, cp_z / foot), heights, SETTINGS)
    np.testing.assert_allclose([row.dz_m for row in result.rows], offsets, atol=1e-6)
    unconverted = tin_heights(feet, cp_xy / foot)  # 1 "m" taken as 1 ft: most triangles are too long
    assert sum(reason is not None for reason in unconverted.reasons) > 30
    radius = plane_heights(feet, cp_xy[:1] / foot, point_radius_m=1.0, units=units)
    assert radius.n_used[0] == np.sum(np.hypot(*(metres[:, :2] - cp_xy[0]).T) <= 1.0)


def test_a_wrong_barycentric_weight_fails_the_plane_check(plane_cloud: np.ndarray,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The exact check is sensitive: one corner's weight taken as a third makes the heights wrong by centimetres."""
    xy, _, _ = scenes.checkpoints(PLANE)

    def wrong(corners: np.ndarray, z: np.ndarray) -> float:
        return float(z.mean())

    monkeypatch.setattr(tin, "barycentric_height", wrong)
    assert np.abs(tin_heights(plane_cloud, xy).z - PLANE(xy[:, 0], xy[:, 1])).max() > 1e-3
