"""A delivery's tracks as pycolmap 3D points (built for the depth profile only)."""

from __future__ import annotations

import numpy as np
import pycolmap

from colmap_holdout.io.observations import load_tables, observations_from_objects
from colmap_holdout.io.opensfm.points import with_points
from colmap_holdout.sample import sample_workspace


def test_the_tables_become_the_same_points_and_tracks() -> None:
    model = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    observations, points = load_tables(model, sample_workspace() / "sparse" / "0")
    built = with_points(model, observations, points)
    assert built.num_points3D() == model.num_points3D()
    assert built.compute_num_observations() == model.compute_num_observations()
    assert sorted(built.reg_image_ids()) == sorted(model.reg_image_ids())
    again = observations_from_objects(built)
    for image_id in model.reg_image_ids():  # each image's observations in its own order (images.bin is not by id)
        assert np.allclose(again.of_image(image_id)[1], observations.of_image(image_id)[1])
    xyz = {tuple(np.round(p.xyz, 9)) for p in built.points3D.values()}
    assert xyz == {tuple(np.round(p, 9)) for p in points.xyz}
    for image_id in model.reg_image_ids():
        pose = model.image(image_id).cam_from_world().matrix()
        assert np.allclose(built.image(image_id).cam_from_world().matrix(), pose)
