"""Test-only writer: a COLMAP reconstruction as an OpenSfM dataset or an OpenDroneMap project.

It writes what OpenSfM writes (``opensfm/io.py``): cameras with focal lengths and principal
points normalised by ``max(width, height)``, shots with the angle-axis of world-to-camera and
t, points, ``tracks.csv`` in normalised image coordinates ``(px - width / 2) / size`` (COLMAP
pixels), ``exif/<image>.exif`` with the GNSS positions, and ``reference_lla.json``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pycolmap
from scipy.spatial.transform import Rotation

#: The OpenSfM projection each COLMAP model is written as, unless the caller names one.
PROJECTION_OF = {"SIMPLE_RADIAL": "simple_radial", "RADIAL": "radial", "FULL_OPENCV": "brown",
                 "OPENCV_FISHEYE": "fisheye_opencv", "PINHOLE": "brown"}
TRACKS_HEADER = {2: "OPENSFM_TRACKS_VERSION_v2", 1: "OPENSFM_TRACKS_VERSION_v1"}


def camera_json(camera: pycolmap.Camera, projection: str) -> dict[str, Any]:
    """OpenSfM's camera object of ``camera`` written as ``projection``."""
    w, h = camera.width, camera.height
    size = float(max(w, h))
    p = [float(v) for v in camera.params]
    model = camera.model.name
    base: dict[str, Any] = {"projection_type": projection, "width": w, "height": h}
    if model == "PINHOLE":
        fx, fy, cx, cy, dist = p[0], p[1], p[2], p[3], {}
    elif model in ("SIMPLE_RADIAL", "RADIAL"):
        fx = fy = p[0]
        cx, cy = p[1], p[2]
        dist = {"k1": p[3], "k2": p[4] if model == "RADIAL" else 0.0}
    elif model == "FULL_OPENCV":
        fx, fy, cx, cy = p[:4]
        assert p[9:] == [0.0, 0.0, 0.0], "OpenSfM's brown has no rational terms"
        dist = {"k1": p[4], "k2": p[5], "p1": p[6], "p2": p[7], "k3": p[8]}
    elif model == "OPENCV_FISHEYE":
        fx, fy, cx, cy = p[:4]
        dist = {"k1": p[4], "k2": p[5], "k3": p[6], "k4": p[7]}
    else:
        raise ValueError(f"no OpenSfM projection for {model}")
    if projection in ("perspective", "fisheye"):
        assert fx == fy and (cx, cy) == (w / 2, h / 2), f"{projection} has one focal and a centred principal point"
        return {**base, "focal": fx / size, "k1": dist.get("k1", 0.0), "k2": dist.get("k2", 0.0)}
    return {**base, "focal_x": fx / size, "focal_y": fy / size, "c_x": (cx - w / 2) / size,
            "c_y": (cy - h / 2) / size, **dist}


def shot_json(image: pycolmap.Image, camera_key: str) -> dict[str, Any]:
    """A shot: angle-axis rotation and translation of cam_from_world."""
    pose = image.cam_from_world()
    rotation = Rotation.from_matrix(pose.rotation.matrix()).as_rotvec()
    return {"rotation": rotation.tolist(), "translation": [float(v) for v in pose.translation],
            "camera": camera_key}


def component_json(reconstruction: pycolmap.Reconstruction, projection: str | None = None) -> dict[str, Any]:
    """One OpenSfM component: cameras, shots, points (keyed by COLMAP point id)."""
    keys = {cid: f"v2 camera {cid}" for cid in reconstruction.cameras}
    cameras = {keys[cid]: camera_json(camera, projection or PROJECTION_OF[camera.model.name])
               for cid, camera in reconstruction.cameras.items()}
    shots = {}
    for image_id in reconstruction.reg_image_ids():
        image = reconstruction.image(image_id)
        shots[image.name] = shot_json(image, keys[image.camera_id])
    points = {str(pid): {"coordinates": [float(v) for v in point.xyz], "color": [float(c) for c in point.color]}
              for pid, point in reconstruction.points3D.items()}
    return {"cameras": cameras, "shots": shots, "points": points}


def tracks_lines(reconstruction: pycolmap.Reconstruction, version: int = 2) -> list[str]:
    """tracks.csv of the reconstruction's points, in normalised coordinates (COLMAP pixel - size/2)/size."""
    lines = [TRACKS_HEADER[version]]
    tail = "\t-1\t-1" if version == 2 else ""
    for image_id in sorted(reconstruction.reg_image_ids()):
        image = reconstruction.image(image_id)
        camera = reconstruction.camera(image.camera_id)
        size = float(max(camera.width, camera.height))
        for index, point in enumerate(image.points2D):
            if not point.has_point3D():
                continue
            x = float((point.xy[0] - camera.width / 2) / size)
            y = float((point.xy[1] - camera.height / 2) / size)
            lines.append(f"{image.name}\t{point.point3D_id}\t{index}\t{x!r}\t{y!r}\t0.001\t128\t128\t128{tail}")
    return lines


def write_dataset(reconstruction: pycolmap.Reconstruction, dataset: Path,
                  gnss: Mapping[str, tuple[float, float, float]] | None = None,
                  reference: tuple[float, float, float] | None = None, projection: str | None = None,
                  tracks_version: int = 2, reconstruction_name: str = "reconstruction.json") -> Path:
    """An OpenSfM dataset folder; GNSS ``{name: (lat, lon, h)}`` goes to ``exif/``. Returns the JSON path."""
    dataset.mkdir(parents=True, exist_ok=True)
    component = component_json(reconstruction, projection)
    if reference is not None:
        lla = {"latitude": reference[0], "longitude": reference[1], "altitude": reference[2]}
        (dataset / "reference_lla.json").write_text(json.dumps(lla))
        component["reference_lla"] = lla
    path = dataset / reconstruction_name
    path.write_text(json.dumps([component]))
    (dataset / "tracks.csv").write_text("\n".join(tracks_lines(reconstruction, tracks_version)) + "\n")
    if gnss:
        (dataset / "exif").mkdir(exist_ok=True)
        for name, (lat, lon, h) in gnss.items():
            exif = {"gps": {"latitude": lat, "longitude": lon, "altitude": h}}
            (dataset / "exif" / f"{name}.exif").write_text(json.dumps(exif))
    return path


def write_odm_project(reconstruction: pycolmap.Reconstruction, project: Path,
                      gnss: Mapping[str, tuple[float, float, float]] | None = None,
                      reference: tuple[float, float, float] | None = None, projection: str | None = None) -> Path:
    """An ODM project: ``images/`` (empty placeholders) and ``opensfm/`` with the topocentric reconstruction."""
    (project / "images").mkdir(parents=True, exist_ok=True)
    for image_id in reconstruction.reg_image_ids():
        (project / "images" / reconstruction.image(image_id).name).write_bytes(b"")
    write_dataset(reconstruction, project / "opensfm", gnss, reference, projection,
                  reconstruction_name="reconstruction.topocentric.json")
    return project
