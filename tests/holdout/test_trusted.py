"""The trusted points and the held-out views' correspondences, gathered in a few numpy passes, equal
what a plain per-observation reading of the model gives; an inconsistent table fails only its views."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pycolmap
import pytest
from conftest import synthetic_reconstruction

from colmap_holdout.errors import BadInputError
from colmap_holdout.holdout.geometry import camera_centre, camera_centres
from colmap_holdout.holdout.metrics import percentile, percentiles
from colmap_holdout.holdout.score import ScoreParameters, camera_extent, evaluate_holdout, score_reconstruction
from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.holdout.trusted import (
    allowed_rows,
    distinct_pair_points,
    retained_rows,
    trusted_point_ids,
    views_correspondences,
)
from colmap_holdout.io.observations import Observations, PointTable, grouped, load_tables
from colmap_holdout.io.workspace import registered_names
from colmap_holdout.sample import sample_workspace

SAMPLE_MODEL = sample_workspace() / "sparse" / "0"


def sample_tables() -> tuple[pycolmap.Reconstruction, Observations, PointTable]:
    reconstruction = pycolmap.Reconstruction(SAMPLE_MODEL)
    return reconstruction, *load_tables(reconstruction, SAMPLE_MODEL)


def reference_trusted(reconstruction: pycolmap.Reconstruction, held: set[int], tau: int) -> list[int]:
    """The barrier read off pycolmap's tracks, one point at a time."""
    return sorted(pid for pid, point in reconstruction.points3D.items()
                  if len({e.image_id for e in point.track.elements} - held) >= tau)


@pytest.mark.parametrize("tau", [1, 2, 3, 5])
def test_trusted_points_of_the_sample_equal_its_tracks(tau: int) -> None:
    reconstruction, observations, _ = sample_tables()
    held = [reconstruction.find_image_with_name(n).image_id for n in hashed_holdout(registered_names(reconstruction),
                                                                                   0.3)]
    expected = reference_trusted(reconstruction, set(held), tau)
    assert 0 < len(expected) < reconstruction.num_points3D()
    assert trusted_point_ids(observations, held, tau).tolist() == expected


@pytest.mark.parametrize("id_scale", [1, 10**6, 2**40], ids=["int32-keys", "int64-keys", "unique-rows"])
def test_distinct_pairs_count_an_image_once_per_point(id_scale: int) -> None:
    rng = np.random.default_rng(3)
    points = rng.integers(0, 300, 5000) * id_scale
    images = rng.integers(1, 40, 5000) * (id_scale if id_scale == 2**40 else 1)  # the last case overflows a key
    expected = sorted(p for p, _ in {(int(p), int(i)) for p, i in zip(points, images, strict=True)})
    got = distinct_pair_points(points.astype(np.int64), images.astype(np.int64))
    assert got.dtype == np.int64 and got.tolist() == expected
    assert len(expected) < len(points)  # the draw repeats pairs: duplicates are really dropped


def reference_correspondences(observations: Observations, points: PointTable, image_id: int,
                              allowed: set[int] | None) -> tuple[np.ndarray, np.ndarray]:
    """One view's correspondences, observation by observation."""
    row_of = {int(pid): row for row, pid in enumerate(points.ids)}
    point_ids, xy = observations.of_image(image_id)
    kept = [(k, row_of[int(pid)]) for k, pid in enumerate(point_ids) if allowed is None or int(pid) in allowed]
    return (np.array([xy[k] for k, _ in kept]).reshape(-1, 2),
            np.array([points.xyz[r] for _, r in kept]).reshape(-1, 3))


@pytest.mark.parametrize("barrier", [True, False])
def test_views_correspondences_equal_a_plain_gather(barrier: bool) -> None:
    reconstruction, observations, points = sample_tables()
    names = hashed_holdout(registered_names(reconstruction), 0.3)
    held = [reconstruction.find_image_with_name(n).image_id for n in names]
    trusted = trusted_point_ids(observations, held, 2) if barrier else None
    gathered = views_correspondences(observations, points, held, allowed_rows(points, trusted))
    assert len(gathered) == len(held) >= 5
    for image_id, correspondences in zip(held, gathered, strict=True):
        xy, xyz = reference_correspondences(observations, points, image_id,
                                            None if trusted is None else set(trusted.tolist()))
        assert correspondences.points2D.flags.c_contiguous and correspondences.points3D.flags.c_contiguous
        assert np.array_equal(correspondences.points2D, xy) and np.array_equal(correspondences.points3D, xyz)
        assert len(correspondences) == (len(xy) if barrier else reconstruction.image(image_id).num_points3D)
    assert views_correspondences(observations, points, [], None) == []


def test_a_view_without_observations_gets_none() -> None:
    _, observations, points = sample_tables()
    empty, full = views_correspondences(observations, points, [10**6, next(iter(observations.spans))], None)
    assert len(empty) == 0 and empty.points2D.shape == (0, 2) and empty.points3D.shape == (0, 3)
    assert len(full) > 0


def test_a_point_missing_from_the_table_fails_only_the_views_that_see_it() -> None:
    reconstruction = synthetic_reconstruction(30, 400, track_length=4)
    observations, points = load_tables(reconstruction, None)
    held_out = hashed_holdout(registered_names(reconstruction), 0.2)
    first = reconstruction.find_image_with_name(held_out[0]).image_id
    others = {reconstruction.find_image_with_name(n).image_id for n in held_out[1:]}
    seen_elsewhere = {int(p) for i in others for p in observations.of_image(i)[0]}
    lost = next(int(p) for p in observations.of_image(first)[0] if int(p) not in seen_elsewhere)
    keep = points.ids != lost
    damaged = PointTable(points.ids[keep], points.xyz[keep])
    params = ScoreParameters(fraction=0.2)
    views = evaluate_holdout(reconstruction, held_out, params, tables=(observations, damaged)).views
    assert views[0].reason == "error: KeyError: 'observation of a 3D point that the model does not hold'"
    assert not views[0].localized and all(v.localized and v.err_deg < 1e-6 for v in views[1:])
    intact = evaluate_holdout(reconstruction, held_out, params, tables=(observations, points)).views
    assert [dataclasses.astuple(v) for v in views[1:]] == [dataclasses.astuple(v) for v in intact[1:]]


def test_grouped_tables_keep_strided_columns_as_given() -> None:
    records = np.arange(12, dtype=np.float64).reshape(4, 3)
    table = grouped([7, 9], np.array([3, 1]), np.array([1, 2, 3, 4]), records[:, :2])
    assert table.spans == {7: (0, 3), 9: (3, 4)} and table.image_ids.tolist() == [7, 7, 7, 9]
    assert table.xy.tolist() == [[0, 1], [3, 4], [6, 7], [9, 10]]


def test_camera_centres_are_bit_equal_to_one_at_a_time() -> None:
    reconstruction = pycolmap.Reconstruction(SAMPLE_MODEL)
    poses = [reconstruction.image(i).cam_from_world() for i in reconstruction.reg_image_ids()]
    stacked = camera_centres(poses)
    assert np.array_equal(stacked, np.array([camera_centre(p) for p in poses]))
    corners = np.array([camera_centre(p) for p in poses])
    assert camera_extent(reconstruction) == float(np.linalg.norm(corners.max(axis=0) - corners.min(axis=0)))
    assert camera_centres([]).shape == (0, 3)


def test_percentiles_in_one_call_equal_each_alone() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 30, 301):
        values: list[float | None] = [*rng.exponential(size=n).tolist(), None, math.nan, math.inf]
        assert percentiles(values, (50, 90)) == [percentile(values, 50), percentile(values, 90)]
        assert percentile(values, 50) == float(np.percentile(np.array(values[:n]), 50))
    assert percentiles([None, math.nan], (50, 90)) == [None, None]


@pytest.mark.parametrize("scale", [1, 10**12], ids=["table", "isin"])
def test_retained_rows_equal_isin(scale: int) -> None:
    rng = np.random.default_rng(5)
    image_ids = rng.integers(1, 60, 4000) * scale
    held = [int(v) for v in rng.choice(np.unique(image_ids), 6, replace=False)] + [999 * scale]
    assert np.array_equal(retained_rows(image_ids, held), ~np.isin(image_ids, held))
    assert retained_rows(image_ids, []).all() and len(retained_rows(image_ids[:0], held)) == 0


def test_a_name_registered_twice_is_bad_input() -> None:
    reconstruction = synthetic_reconstruction(8, 100)
    first, second = sorted(reconstruction.reg_image_ids())[:2]
    twin = reconstruction.image(first).name
    reconstruction.image(second).name = twin
    with pytest.raises(BadInputError, match=f"registers image name '{twin}' more than once"):
        score_reconstruction(reconstruction, ScoreParameters())
