"""The fast images.bin decoder agrees with pycolmap's own objects."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
from conftest import synthetic_reconstruction

from colmap_holdout.holdout.trusted import trusted_point_ids
from colmap_holdout.io.observations import (
    decode_images_bin,
    decode_points3D_bin,
    load_tables,
    observations_from_objects,
    points_from_objects,
)


def assert_same_tables(model: Path) -> None:
    reconstruction = pycolmap.Reconstruction(model)
    fast = decode_images_bin(model / "images.bin", set(reconstruction.reg_image_ids()))
    slow = observations_from_objects(reconstruction)
    assert fast.spans.keys() == slow.spans.keys() == set(reconstruction.reg_image_ids())
    for image_id in fast.spans:
        fast_ids, fast_xy = fast.of_image(image_id)
        slow_ids, slow_xy = slow.of_image(image_id)
        assert np.array_equal(fast_ids, slow_ids) and np.array_equal(fast_xy, slow_xy)
        assert len(fast_ids) == reconstruction.image(image_id).num_points3D
    assert len(fast.point_ids) == reconstruction.compute_num_observations()
    slow_points = points_from_objects(reconstruction)
    for fast_points in (decode_points3D_bin(model / "points3D.bin"), decode_points3D_bin(model / "points3D.bin", fast)):
        assert np.array_equal(fast_points.ids, slow_points.ids)
        assert np.array_equal(fast_points.xyz, slow_points.xyz)
    held = sorted(reconstruction.reg_image_ids())[:2]
    expected = sorted(
        pid for pid, p in reconstruction.points3D.items()
        if len({e.image_id for e in p.track.elements} - set(held)) >= 2
    )
    assert trusted_point_ids(fast, held, 2).tolist() == expected


def test_real_model_tables_agree(brighton_workspace: Path) -> None:
    assert_same_tables(brighton_workspace / "sparse" / "0")


def test_synthetic_tables_agree_with_deregistered_images(tmp_path: Path) -> None:
    reconstruction = synthetic_reconstruction(12, 150, track_length=4)
    reconstruction.deregister_frame(reconstruction.image(3).frame_id)
    reconstruction.write_binary(str(tmp_path))
    assert_same_tables(tmp_path)


def test_text_model_falls_back_to_objects(tmp_path: Path) -> None:
    reconstruction = synthetic_reconstruction(8, 100)
    reconstruction.write_text(str(tmp_path))
    table, _ = load_tables(pycolmap.Reconstruction(tmp_path), tmp_path)
    assert len(table.point_ids) == reconstruction.compute_num_observations()


def test_corrupt_images_bin_falls_back(tmp_path: Path) -> None:
    reconstruction = synthetic_reconstruction(8, 100)
    reconstruction.write_binary(str(tmp_path))
    loaded = pycolmap.Reconstruction(tmp_path)
    with (tmp_path / "images.bin").open("ab") as handle:
        handle.write(b"trailing junk")
    table, _ = load_tables(loaded, tmp_path)
    assert len(table.point_ids) == reconstruction.compute_num_observations()
