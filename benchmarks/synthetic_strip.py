"""Large synthetic models for benchmarks: a straight strip of cameras over a field of points.

``synthesize_dataset`` stores every point as a 2D point of every image, which makes
thousand-image models gigabytes large; this builder gives each image only the points
it observes (about ``obs_per_image``), like a real survey.
"""

from __future__ import annotations

import numpy as np
import pycolmap

FOCAL, WIDTH, HEIGHT = 1000.0, 2000, 1500


def strip_reconstruction(n_images: int, obs_per_image: int = 300, track_length: int = 6,
                         seed: int = 0) -> pycolmap.Reconstruction:
    """Cameras at (i, 0, 0) looking along +z; each point is seen by ``track_length`` consecutive cameras."""
    rng = np.random.default_rng(seed)
    n_points = n_images * obs_per_image // track_length
    starts = rng.integers(0, n_images - track_length + 1, size=n_points)
    xyz = np.column_stack([
        starts + (track_length - 1) / 2 + rng.uniform(-0.5, 0.5, n_points),
        rng.uniform(-3.0, 3.0, n_points),
        rng.uniform(8.0, 12.0, n_points),
    ])
    keypoints: list[list[tuple[float, float]]] = [[] for _ in range(n_images)]
    tracks: list[list[tuple[int, int]]] = []
    for point, start in zip(xyz, starts, strict=True):
        track = []
        for image in range(start, start + track_length):
            u = FOCAL * (point[0] - image) / point[2] + WIDTH / 2
            v = FOCAL * point[1] / point[2] + HEIGHT / 2
            track.append((image, len(keypoints[image])))
            keypoints[image].append((u, v))
        tracks.append(track)

    reconstruction = pycolmap.Reconstruction()
    camera = pycolmap.Camera(camera_id=1, model="PINHOLE", width=WIDTH, height=HEIGHT,
                             params=[FOCAL, FOCAL, WIDTH / 2, HEIGHT / 2])
    reconstruction.add_camera_with_trivial_rig(camera)
    for image in range(n_images):
        points = np.asarray(keypoints[image], dtype=np.float64).reshape(-1, 2)
        entry = pycolmap.Image(name=f"strip_{image:05d}.jpg", keypoints=points, camera_id=1, image_id=image + 1)
        pose = pycolmap.Rigid3d(pycolmap.Rotation3d(), np.array([-float(image), 0.0, 0.0]))
        reconstruction.add_image_with_trivial_frame(entry, pose)
    for point, track in zip(xyz, tracks, strict=True):
        elements = [pycolmap.TrackElement(image + 1, index) for image, index in track]
        reconstruction.add_point3D(point, pycolmap.Track(elements))
    return reconstruction
