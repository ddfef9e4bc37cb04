"""An OpenSfM or ODM delivery's tracks as pycolmap 3D points, for the depth profile only.

Reading a delivery keeps its points in flat tables (``score`` needs nothing more, and a
million track elements built one by one would cost more than the files). The depth profile
bundle-adjusts the model, so it needs real pycolmap points: this builds a copy of the model
with each image's observations as its 2D points and each table point seen at least twice
as a 3D point with its track. Only the profile calls it.
"""

from __future__ import annotations

import numpy as np
import pycolmap

from colmap_holdout.io.observations import Observations, PointTable


def with_points(reconstruction: pycolmap.Reconstruction, observations: Observations,
                points: PointTable) -> pycolmap.Reconstruction:
    """A copy of the model (cameras, posed images) holding the tables' observations and 3D points (tracks of 2+)."""
    model = pycolmap.Reconstruction()
    for camera in reconstruction.cameras.values():
        model.add_camera_with_trivial_rig(camera)
    for image_id in sorted(reconstruction.reg_image_ids()):
        image = reconstruction.image(image_id)
        _, xy = observations.of_image(image_id)
        copy = pycolmap.Image(name=image.name, keypoints=np.asarray(xy, dtype=np.float64).reshape(-1, 2),
                              camera_id=image.camera_id, image_id=image_id)
        model.add_image_with_trivial_frame(copy, image.cam_from_world())
    order = np.argsort(observations.point_ids, kind="stable")
    ids, starts = np.unique(observations.point_ids[order], return_index=True)
    ends = np.append(starts[1:], len(order))
    spans = np.array(list(observations.spans.values()), dtype=np.int64).reshape(-1, 2)
    index_in_image = np.arange(len(observations.point_ids)) - np.repeat(spans[:, 0], spans[:, 1] - spans[:, 0])
    rows = points.index_of(ids)
    for point, start, end in zip(rows, starts, ends, strict=True):
        if end - start < 2:  # a single view fixes no point (COLMAP keeps none)
            continue
        track = pycolmap.Track()
        track.add_elements([pycolmap.TrackElement(int(observations.image_ids[k]), int(index_in_image[k]))
                            for k in order[start:end]])
        model.add_point3D(points.xyz[point], track)
    return model
