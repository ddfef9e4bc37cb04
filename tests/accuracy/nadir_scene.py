"""A synthetic nadir survey with known truth: flat ground, straight-down cameras, camera GNSS.

The true scene is a flat ground at height 0 (ENU metres, in :data:`FRAME`) seen by a grid
of cameras looking straight down from one altitude (or several). Observations carry seeded
0.5 px noise, and the model is bundle-adjusted to its optimum with the focal length fixed
at ``focal_factor`` times the truth: with ``focal_factor = 1.15`` that is a delivery whose
focal length is 15% too long. In a one-altitude nadir block that model reprojects as well
as the true one and puts the ground ``(focal_factor - 1) * altitude`` deeper:
:meth:`NadirScene.planted_depth_error_m`. A perfectly nadir block keeps that ambiguity at
any number of altitudes (heights stretched about any plane change no nadir image); only
the camera GNSS heights of a second altitude (or obliques, or GCPs) can see it.

The model is in ENU metres already (the camera GNSS similarity is near the identity), and
the workspace holds ``sparse/0`` and ``gnss.txt`` (``name lat lon h``, the true camera
positions). Reused by the depth-profile and the reference-surface tests.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pycolmap

from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.points.depth import adjust_fixed_focal

FRAME = LocalFrame(50.8225, -0.1372, 20.0)
FOCAL_PX = 1000.0
WIDTH, HEIGHT = 1000, 750
NOISE_PX = 0.5
GROUND_HALF_WIDTH_M = 45.0
SPACING_M = 10.0
#: Nadir: the camera's z axis points down (world -z), x east, y south.
NADIR = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class NadirScene:
    """The workspace of a nadir scene and its truth."""

    root: Path
    gnss_file: Path
    altitudes: tuple[float, ...]
    focal_factor: float
    ground_height_m: float = 0.0

    @property
    def model_path(self) -> Path:
        """The delivered model folder."""
        return self.root / "sparse" / "0"

    def planted_depth_error_m(self) -> float:
        """Model ground height minus the true ground height, from the planted focal error (one altitude).

        A pinhole camera looking straight down sees the same image when its focal length
        and the depth below it grow by the same factor, so the ground sits
        ``(focal_factor - 1) * altitude`` deeper (negative: below the truth).
        """
        if len(self.altitudes) != 1:
            raise ValueError("the planted depth error is exact only for one altitude")
        return -(self.focal_factor - 1) * (self.altitudes[0] - self.ground_height_m)

    def true_ground_height_in(self, frame: LocalFrame) -> float:
        """The true ground's height (below the scene centre) in another ENU frame, e.g. ``align``'s ``enu_origin``."""
        lat, lon, h = FRAME.geodetic(np.array([[0.0, 0.0, self.ground_height_m]]))
        return float(frame.enu(lat, lon, h)[0, 2])


def grid_centres(altitude: float, spacing: float = SPACING_M, grid: tuple[int, int] = (4, 4)) -> np.ndarray:
    """A ``columns`` x ``rows`` grid of camera centres at one altitude, centred on the origin."""
    columns, rows = grid
    xs = (np.arange(columns) - (columns - 1) / 2) * spacing
    ys = (np.arange(rows) - (rows - 1) / 2) * spacing
    return np.array([[x, y, altitude] for y in ys for x in xs], dtype=np.float64)


def ground_points(count: int, seed: int, half_widths: tuple[float, float] = (GROUND_HALF_WIDTH_M,) * 2) -> np.ndarray:
    """Points spread uniformly on the flat ground (height 0) over +-half widths east and north."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-1.0, 1.0, size=(count, 2)) * np.asarray(half_widths)
    return np.column_stack([xy, np.zeros(count)])


def z_stretch(xyz: np.ndarray, factor: float, plane: float) -> np.ndarray:
    """Heights stretched by ``factor`` about the height ``plane``: a nadir camera sees no difference."""
    out = np.array(xyz, dtype=np.float64).reshape(-1, 3)
    out[:, 2] = plane + factor * (out[:, 2] - plane)
    return out


def true_reconstruction(centres: np.ndarray, points: np.ndarray, seed: int, focal_factor: float = 1.0,
                        plane: float = 0.0) -> pycolmap.Reconstruction:
    """Nadir cameras at ``centres`` observing ``points`` with seeded pixel noise (tracks of 2 or more).

    With ``focal_factor`` the model holds the same observations but the focal length, camera
    centres and points of the nadir ambiguity: heights stretched by the factor about ``plane``.
    """
    rng = np.random.default_rng(seed + 1)
    model = pycolmap.Reconstruction()
    focal = FOCAL_PX * focal_factor
    camera = pycolmap.Camera(model="PINHOLE", width=WIDTH, height=HEIGHT,
                             params=[focal, focal, WIDTH / 2, HEIGHT / 2], camera_id=1)
    model.add_camera_with_trivial_rig(camera)
    rotation = pycolmap.Rotation3d(NADIR)
    pixels: list[list[tuple[int, np.ndarray]]] = [[] for _ in points]
    for index, centre in enumerate(centres):
        in_camera = (points - centre) @ NADIR.T
        uv = FOCAL_PX * in_camera[:, :2] / in_camera[:, 2:3] + [WIDTH / 2, HEIGHT / 2]
        seen = (in_camera[:, 2] > 0) & (uv[:, 0] > 0) & (uv[:, 0] < WIDTH) & (uv[:, 1] > 0) & (uv[:, 1] < HEIGHT)
        for p in np.flatnonzero(seen):
            pixels[p].append((index, uv[p] + rng.normal(0.0, NOISE_PX, 2)))
    keypoints: list[list[np.ndarray]] = [[] for _ in centres]
    tracks = []
    for p, views in enumerate(pixels):
        if len(views) < 2:
            continue
        track = pycolmap.Track()
        for index, xy in views:
            track.add_element(index + 1, len(keypoints[index]))
            keypoints[index].append(xy)
        tracks.append((p, track))
    model_centres, model_points = z_stretch(centres, focal_factor, plane), z_stretch(points, focal_factor, plane)
    for index, centre in enumerate(model_centres):
        image = pycolmap.Image(name=f"nadir{index:03d}.jpg", keypoints=np.array(keypoints[index]).reshape(-1, 2),
                               camera_id=1, image_id=index + 1)
        model.add_image_with_trivial_frame(image, pycolmap.Rigid3d(rotation, -NADIR @ centre))
    for p, track in tracks:
        model.add_point3D(model_points[p], track)  # also links each observation to the point
    return model


def write_gnss(path: Path, names: Sequence[str], centres: np.ndarray) -> Path:
    """``name lat lon h`` lines (WGS84, full precision) of the true camera centres."""
    lat, lon, h = FRAME.geodetic(centres)
    path.write_text("".join(f"{n} {float(a)!r} {float(o)!r} {float(z)!r}\n"
                            for n, a, o, z in zip(names, lat, lon, h, strict=True)))
    return path


def build_nadir_scene(root: Path, altitudes: Sequence[float] = (50.0,), focal_factor: float = 1.15,
                      num_points: int = 600, seed: int = 0, grid: tuple[int, int] = (4, 4),
                      gnss_noise_m: float = 0.0) -> NadirScene:
    """Write the workspace of a nadir scene: the model with its focal length ``focal_factor`` off, and GNSS.

    The model starts from the nadir ambiguity (heights stretched about the first altitude,
    so the first altitude's cameras stay where GNSS puts them) and is bundle-adjusted to its
    optimum with the focal length fixed. Several ``altitudes`` fly the same grid at each:
    the images still cannot see the error, but the camera GNSS heights then can.
    ``gnss_noise_m`` adds seeded Gaussian noise of that sigma per axis to the GNSS positions
    (0.05 for an RTK block).
    """
    centres = np.vstack([grid_centres(altitude, grid=grid) for altitude in altitudes])
    margin = GROUND_HALF_WIDTH_M - 1.5 * SPACING_M  # beyond the 4 x 4 grid's half extent
    half_widths = (grid[0] - 1) * SPACING_M / 2 + margin, (grid[1] - 1) * SPACING_M / 2 + margin
    points = ground_points(num_points, seed, half_widths)
    delivered = true_reconstruction(centres, points, seed, focal_factor, altitudes[0])
    adjust_fixed_focal(delivered, seed)  # the noisy scene at its optimum, at the delivered focal length
    root.mkdir(parents=True, exist_ok=True)
    (root / "sparse" / "0").mkdir(parents=True, exist_ok=True)
    delivered.write_binary(str(root / "sparse" / "0"))
    names = [delivered.image(i).name for i in sorted(delivered.reg_image_ids())]
    noise = np.random.default_rng(seed + 2).normal(0.0, gnss_noise_m, centres.shape) if gnss_noise_m else 0.0
    gnss = write_gnss(root / "gnss.txt", names, centres + noise)
    return NadirScene(root, gnss, tuple(altitudes), focal_factor)
