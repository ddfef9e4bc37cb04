#!/usr/bin/env python3
"""The paper's worked example (Fig. "Worked example"), run through the real ``score`` code.

Six 3D points, four accurately registered retained cameras C1..C4 and one held-out
view H. P1..P4 are seen by two retained cameras and H, P5 by C4 and H, P6 by H alone.

(a) The stored orientation of H is rotated 4.00 deg about its optical axis; its image
    (keypoints) comes from its true pose. P5 and P6, which H helped triangulate, sit on
    H's wrong rays. With the barrier (tau = 2) only P1..P4 are trusted and the full
    4.00 deg comes back; with --no-barrier all six points are used and it is diluted.
(b) The correct model scaled by 6 % everywhere (a pure similarity): 0.00 / 0.00.

    python scripts/worked_example.py [--json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass

import numpy as np
import pycolmap
from scipy.spatial.transform import Rotation

from colmap_holdout.holdout.score import ScoreParameters, score_reconstruction

FOCAL, WIDTH, HEIGHT = 800.0, 640, 480
SLIP_DEG = 4.0
SCALE = 1.06
H_NAME = "H.png"
POINTS = np.array([
    [1.2, 0.9, 0.5], [-1.3, 1.0, -0.4], [-1.1, -1.2, 0.6], [1.4, -0.8, -0.5],  # P1..P4
    [1.6, 1.5, 0.2], [-1.7, 1.4, 0.1],  # P5, P6
])
#: Retained cameras observing each point (0-based C index); H observes all six.
TRACKS = [(0, 1), (1, 2), (2, 3), (3, 0), (3,), ()]
RETAINED_CENTRES = np.array([[4.0, 4.0, -9.0], [-4.0, 4.0, -9.0], [-4.0, -4.0, -9.0], [4.0, -4.0, -9.0]])
H_CENTRE = np.array([0.0, 0.0, -10.0])


def look_at(centre: np.ndarray) -> pycolmap.Rigid3d:
    """cam_from_world of a camera at ``centre`` whose optical axis passes through the origin."""
    z = -centre / np.linalg.norm(centre)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rotation = np.stack([x, y, z])
    return pycolmap.Rigid3d(pycolmap.Rotation3d(rotation), -rotation @ centre)


def project(pose: pycolmap.Rigid3d, point: np.ndarray) -> np.ndarray:
    """Pinhole projection of a world point."""
    cam = pose.rotation.matrix() @ point + pose.translation
    return np.array([FOCAL * cam[0] / cam[2] + WIDTH / 2, FOCAL * cam[1] / cam[2] + HEIGHT / 2])


def ray(pose: pycolmap.Rigid3d, pixel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and world direction of the ray through ``pixel``."""
    rotation = pose.rotation.matrix()
    direction = rotation.T @ np.array([(pixel[0] - WIDTH / 2) / FOCAL, (pixel[1] - HEIGHT / 2) / FOCAL, 1.0])
    return -rotation.T @ pose.translation, direction / np.linalg.norm(direction)


def midpoint(ray_a: tuple[np.ndarray, np.ndarray], ray_b: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Mid-point triangulation of two rays."""
    (ca, da), (cb, db) = ray_a, ray_b
    matrix = np.array([[da @ da, -da @ db], [da @ db, -db @ db]])
    s, u = np.linalg.solve(matrix, np.array([(cb - ca) @ da, (cb - ca) @ db]))
    return (ca + s * da + cb + u * db) / 2


def build_scene(slip_deg: float, leak_all: bool = False) -> pycolmap.Reconstruction:
    """The six-point scene; H's stored pose slipped by ``slip_deg`` about its optical axis.

    ``leak_all`` moves every point onto H's stored rays: the fully co-triangulated limit.
    """
    true_h = look_at(H_CENTRE)
    slip = pycolmap.Rotation3d(Rotation.from_rotvec([0.0, 0.0, np.radians(slip_deg)]).as_matrix())
    stored_h = pycolmap.Rigid3d(slip, np.zeros(3)) * true_h
    retained = [look_at(c) for c in RETAINED_CENTRES]
    # Points H helped build sit on H's stored rays: P6 at its true depth, P5 between C4's and H's rays.
    stored_points = POINTS.copy()
    for index, observers in enumerate(TRACKS):
        if len(observers) >= 2 and not leak_all:
            continue
        h_ray = ray(stored_h, project(true_h, POINTS[index]))
        if len(observers) == 1 and not leak_all:
            c_ray = ray(retained[observers[0]], project(retained[observers[0]], POINTS[index]))
            stored_points[index] = midpoint(h_ray, c_ray)
        else:
            depth = np.linalg.norm(POINTS[index] - H_CENTRE)
            stored_points[index] = h_ray[0] + depth * h_ray[1]

    reconstruction = pycolmap.Reconstruction()
    camera = pycolmap.Camera(camera_id=1, model="PINHOLE", width=WIDTH, height=HEIGHT,
                             params=[FOCAL, FOCAL, WIDTH / 2, HEIGHT / 2])
    reconstruction.add_camera_with_trivial_rig(camera)
    for c, pose in enumerate(retained):
        seen = [i for i, track in enumerate(TRACKS) if c in track]
        keypoints = np.array([project(pose, stored_points[i]) for i in seen]).reshape(-1, 2)
        image = pycolmap.Image(name=f"C{c + 1}.png", keypoints=keypoints, camera_id=1, image_id=c + 1)
        reconstruction.add_image_with_trivial_frame(image, pose)
    h_keypoints = np.array([project(true_h, p) for p in POINTS])
    image = pycolmap.Image(name=H_NAME, keypoints=h_keypoints, camera_id=1, image_id=5)
    reconstruction.add_image_with_trivial_frame(image, stored_h)
    for index, observers in enumerate(TRACKS):
        elements = [pycolmap.TrackElement(5, index)]
        for c in observers:
            seen = [i for i, track in enumerate(TRACKS) if c in track]
            elements.append(pycolmap.TrackElement(c + 1, seen.index(index)))
        reconstruction.add_point3D(stored_points[index], pycolmap.Track(elements))
    return reconstruction


@dataclass(frozen=True)
class Row:
    scenario: str
    rot_err_deg: float
    dir_err_deg: float
    n_trusted: int
    flagged_at: list[float]


def score_h(reconstruction: pycolmap.Reconstruction, barrier: bool, label: str) -> Row:
    """Score H alone with the real score code."""
    params = ScoreParameters(holdout=(H_NAME,), barrier=barrier, seed=42)
    _, summary, rows = score_reconstruction(reconstruction, params)
    view = rows[0]
    flagged = [t for t in params.thresholds if view["err_deg"] is None or view["err_deg"] >= t]
    return Row(label, view["rot_err_deg"], view["dir_err_deg"], view["n_trusted"], flagged)


def run() -> dict[str, object]:
    """Every scenario of the figure."""
    slipped = build_scene(SLIP_DEG)
    correct = build_scene(0.0)
    before = np.array([p.xyz for p in correct.points3D.values()])
    correct.transform(pycolmap.Sim3d(SCALE, pycolmap.Rotation3d(), np.zeros(3)))
    after = np.array([p.xyz for p in correct.points3D.values()])
    scaled = score_h(correct, True, "(b) 6% global scale, barrier on")
    return {
        "a_barrier": score_h(slipped, True, "(a) barrier on: P1..P4").__dict__,
        "a_no_barrier": score_h(slipped, False, "(a) no barrier: P1..P6").__dict__,
        "a_leaked_limit": score_h(build_scene(SLIP_DEG, leak_all=True), False,
                                  "(a) all co-triangulated (limit)").__dict__,
        "b_scaled": {**scaled.__dict__,
                     "rms_point_displacement": float(np.sqrt(np.mean(np.sum((after - before) ** 2, axis=1))))},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    results = run()
    if parser.parse_args().json:
        print(json.dumps(results, indent=2))
        return
    print(f"{'scenario':36} {'rot_err':>9} {'dir_err':>9} {'trusted':>8}  flagged at (deg)")
    for row in results.values():
        assert isinstance(row, dict)
        print(f"{row['scenario']:36} {row['rot_err_deg']:9.2f} {row['dir_err_deg']:9.2f} {row['n_trusted']:8d}  "
              f"{row['flagged_at'] or 'passes'}")
    b = results["b_scaled"]
    assert isinstance(b, dict)
    print(f"(b) RMS displacement of the structure by the 6% scale: {b['rms_point_displacement']:.3f} model units")


if __name__ == "__main__":
    main()
