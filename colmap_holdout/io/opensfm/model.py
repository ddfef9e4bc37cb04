"""The files of an OpenSfM dataset or OpenDroneMap project as a model and its extras (the reader's
third step: SPEC "OpenSfM and OpenDroneMap deliveries"). Nothing here reads a file.

The scored component becomes a pycolmap reconstruction holding its cameras and posed images
(``rotation`` is the angle-axis of world-to-camera, ``translation`` is t), and the
observation and point tables that ``score`` reads, built from ``tracks.csv`` in COLMAP
pixels. The 3D points live in those tables, not as pycolmap objects: nothing downstream
needs them there, and building a million track elements one by one would cost more than
reading the files (the depth profile builds them when it runs:
:mod:`colmap_holdout.io.opensfm.points`). GNSS positions (``exif/*.exif``, else ``gps_position``) and GCPs
(``ground_control_points.json``) travel in :class:`Delivery` for ``align``.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
import pycolmap

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import DeliveredGcp, DeliveredPosition, Delivery
from colmap_holdout.io.models import ModelSummary
from colmap_holdout.io.observations import Observations, PointTable, grouped, sorted_table
from colmap_holdout.io.opensfm.cameras import colmap_camera, opensfm_size
from colmap_holdout.io.opensfm.files import DeliveryFiles, read_files
from colmap_holdout.io.opensfm.jsonfile import paused_gc
from colmap_holdout.io.opensfm.layout import GCP_JSON_NAME, REFERENCE_NAME, DeliveryLayout
from colmap_holdout.io.opensfm.tracks import TrackRows, positions_in

PROJECTED_NOTE = ("ODM project without opensfm/reconstruction.topocentric.json: read the projected "
                  "reconstruction.json, whose linearised transform leaves position-dependent scale errors of up to "
                  "metres (ODM PR 1851); its gps_position is not used (it stays topocentric) and there is no "
                  "as-delivered figure")


def lla_of(value: Any, where: str) -> tuple[float, float, float]:
    """``{"latitude", "longitude", "altitude"}`` as three finite floats, or bad input."""
    try:
        lla = (float(value["latitude"]), float(value["longitude"]), float(value.get("altitude", 0.0)))
    except (TypeError, KeyError, ValueError):
        raise BadInputError(f"{where}: expected latitude, longitude and altitude") from None
    if not all(np.isfinite(lla)) or not (-90 <= lla[0] <= 90 and -180 <= lla[1] <= 180):
        raise BadInputError(f"{where}: latitude {lla[0]} / longitude {lla[1]} is not a WGS84 position")
    return lla


def vector3(value: Any, where: str) -> np.ndarray:
    """Three finite floats, or bad input."""
    try:
        vector = np.asarray(value, dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        raise BadInputError(f"{where}: expected three numbers") from None
    if not np.all(np.isfinite(vector)):
        raise BadInputError(f"{where}: not finite")
    return vector


def check_rig_instances(component: dict[str, Any], path: Path) -> None:
    """Single-shot instances of an identity rig camera (what OpenSfM writes for every shot) are plain
    shots; any real rig instance is bad input, naming the feature."""
    rig_cameras = component.get("rig_cameras") or {}
    for key, instance in (component.get("rig_instances") or {}).items():
        shots = instance.get("rig_camera_ids", {}) if isinstance(instance, dict) else {}
        offsets = [rig_cameras.get(camera, {}) for camera in shots.values()]
        trivial = len(shots) == 1 and all(
            np.allclose(vector3(o.get(name, [0, 0, 0]), f"{path}: rig camera"), 0.0, atol=1e-12)
            for o in offsets for name in ("rotation", "translation"))
        if not trivial:
            raise BadInputError(f"{path}: rig instance {key!r} ({len(shots)} shots) is a multi-camera rig; "
                                "rig instances are not supported yet")


def build_cameras(component: dict[str, Any], path: Path) -> dict[str, pycolmap.Camera]:
    """The component's cameras, numbered from 1 in file order."""
    return {key: colmap_camera(number, key, obj, path)
            for number, (key, obj) in enumerate(component["cameras"].items(), start=1)}


def shot_vectors(shots: list[Any], key: str) -> np.ndarray | None:
    """Every shot's ``key`` as an (n, 3) array when all are plain finite triples (else None: each
    shot is then checked on its own, and the first bad one named)."""
    try:
        vectors = np.array([shot.get(key) for shot in shots], dtype=np.float64)
    except (TypeError, ValueError, AttributeError):
        return None
    return vectors if vectors.shape == (len(shots), 3) and np.isfinite(vectors).all() else None


def build_reconstruction(component: dict[str, Any], cameras: dict[str, pycolmap.Camera],
                         path: Path) -> pycolmap.Reconstruction:
    """Cameras and posed images; image ids from 1 in name order."""
    reconstruction = pycolmap.Reconstruction()
    for each in cameras.values():
        reconstruction.add_camera_with_trivial_rig(each)
    names = sorted(component["shots"])
    shots = [component["shots"][name] for name in names]
    rotations, translations = shot_vectors(shots, "rotation"), shot_vectors(shots, "translation")
    for image_id, (name, shot) in enumerate(zip(names, shots, strict=True), start=1):
        if not isinstance(shot, dict):
            raise BadInputError(f"{path}: shot {name!r} is not an object")
        camera = cameras.get(str(shot.get("camera")))
        if camera is None:
            raise BadInputError(f"{path}: shot {name!r} uses camera {shot.get('camera')!r}, which the "
                                "reconstruction does not hold")
        rotation = (rotations[image_id - 1] if rotations is not None
                    else vector3(shot.get("rotation"), f"{path}: shot {name!r} rotation"))
        translation = (translations[image_id - 1] if translations is not None
                       else vector3(shot.get("translation"), f"{path}: shot {name!r} translation"))
        pose = pycolmap.Rigid3d(pycolmap.Rotation3d(rotation), translation)
        image = pycolmap.Image(name=name, camera_id=camera.camera_id, image_id=image_id)
        reconstruction.add_image_with_trivial_frame(image, pose)
    return reconstruction


def point_table(component: dict[str, Any], path: Path) -> tuple[list[str], PointTable]:
    """The OpenSfM point keys in file order (point ``k`` of that list has id ``k + 1``), and the positions."""
    points = component.get("points") or {}
    try:
        coordinates = [p["coordinates"] for p in points.values()]
        xyz = coordinate_array(coordinates)
    except (TypeError, KeyError, ValueError):
        raise BadInputError(f"{path}: a point has no three coordinates") from None
    ids = np.arange(1, len(points) + 1, dtype=np.int64)
    return list(points), sorted_table(ids, xyz)


def coordinate_array(coordinates: list[Any]) -> np.ndarray:
    """The (n, 3) positions: one flat pass over plain triples, else numpy's own conversion of the lists."""
    if not coordinates or (set(map(type, coordinates)) == {list} and set(map(len, coordinates)) == {3}):
        try:
            flat = np.fromiter(chain.from_iterable(coordinates), dtype=np.float64, count=3 * len(coordinates))
            return flat.reshape(-1, 3)
        except (TypeError, ValueError):
            pass  # a coordinate numpy converts only through np.array (None, a numeric string)
    return np.array(coordinates, dtype=np.float64).reshape(-1, 3)


def observation_table(rows: TrackRows, reconstruction: pycolmap.Reconstruction, point_keys: list[str]) -> Observations:
    """The tracks of the component's points in its images, in COLMAP pixels, grouped by image."""
    by_name = {image.name: image for image in map(reconstruction.image, reconstruction.reg_image_ids())}
    image_of = np.array([by_name[n].image_id if n in by_name else -1 for n in rows.image_names], dtype=np.int64)
    found = positions_in(rows.track_ids, point_keys)
    point_of = np.where(found >= 0, found + 1, -1)
    image_ids = image_of[rows.image_codes] if len(image_of) else np.zeros(0, np.int64)
    points = point_of[rows.track_codes] if len(point_of) else np.zeros(0, np.int64)
    kept = (image_ids >= 0) & (points >= 0)
    xy = rows.xy
    if not kept.all():
        image_ids, points, xy = image_ids[kept], points[kept], xy[kept]
    half = np.zeros((len(by_name) + 1, 2))  # width / 2, height / 2 of each image
    size = np.ones(len(by_name) + 1)
    for image in by_name.values():
        camera = reconstruction.camera(image.camera_id)
        half[image.image_id] = camera.width / 2, camera.height / 2
        size[image.image_id] = opensfm_size(camera)
    if len(size) > 1 and (size[1:] == size[1]).all() and (half[1:] == half[1]).all():  # one image size
        pixels = xy * size[1] + half[1]
    else:
        pixels = xy * size[image_ids, None] + half[image_ids]
    if len(image_ids) and not (image_ids[1:] >= image_ids[:-1]).all():  # OpenSfM writes each image's rows together
        order = np.argsort(image_ids, kind="stable")
        image_ids, points, pixels = image_ids[order], points[order], pixels[order]
    counts = np.bincount(image_ids, minlength=len(size))
    present = np.flatnonzero(counts)
    return grouped(present.tolist(), counts[present].astype(np.int64), points, pixels)


def read_reference(files: DeliveryFiles) -> tuple[float, float, float] | None:
    """``reference_lla.json``, else the component's own ``reference_lla``, else None."""
    if files.reference is not None:
        return lla_of(files.reference, str(files.layout.dataset / REFERENCE_NAME))
    if "reference_lla" in files.component:
        return lla_of(files.component["reference_lla"], f"{files.layout.reconstruction}: reference_lla")
    return None


def exif_position(files: DeliveryFiles, name: str) -> DeliveredPosition | None:
    """``exif/NAME.exif``'s ``gps`` (latitude, longitude, altitude, dop), when it has a position."""
    if name not in files.exif:
        return None
    path = files.exif_paths[name]
    data = files.exif[name]
    gps = data.get("gps") if isinstance(data, dict) else None
    if not isinstance(gps, dict) or "latitude" not in gps or "longitude" not in gps:
        return None
    lla = lla_of(gps, str(path))
    dop = gps.get("dop")
    sigma = float(dop) if isinstance(dop, (int, float)) and np.isfinite(dop) and dop > 0 else None
    return DeliveredPosition(name, f"exif/{name}.exif", lla=lla, sigma_m=sigma)


def shot_position(name: str, shot: dict[str, Any], path: Path) -> DeliveredPosition | None:
    """The shot's topocentric ``gps_position`` with its ``gps_dop``."""
    if "gps_position" not in shot:
        return None
    enu = vector3(shot["gps_position"], f"{path}: shot {name!r} gps_position")
    dop = shot.get("gps_dop")
    sigma = float(dop) if isinstance(dop, (int, float)) and np.isfinite(dop) and dop > 0 else None
    return DeliveredPosition(name, "gps_position", topocentric=(float(enu[0]), float(enu[1]), float(enu[2])),
                             sigma_m=sigma)


def delivered_positions(files: DeliveryFiles, topocentric: bool) -> tuple[DeliveredPosition, ...]:
    """Per shot: its exif/ position, else (in a topocentric model) its gps_position."""
    found = []
    shots = files.component["shots"]
    for name in sorted(shots):
        position = exif_position(files, name)
        if position is None and topocentric:
            position = shot_position(name, shots[name], files.layout.reconstruction)
        if position is not None:
            found.append(position)
    return tuple(found)


def delivered_gcps(files: DeliveryFiles, reconstruction: pycolmap.Reconstruction) -> tuple[DeliveredGcp, ...]:
    """The surveyed points of ``ground_control_points.json`` with their observations in COLMAP pixels."""
    if files.gcps is None:
        return ()
    path, data = files.layout.dataset / GCP_JSON_NAME, files.gcps
    points = data.get("points") if isinstance(data, dict) else None
    if not isinstance(points, list):
        raise BadInputError(f"{path}: expected an object with a list of points")
    cameras = {reconstruction.image(i).name: reconstruction.camera(reconstruction.image(i).camera_id)
               for i in reconstruction.reg_image_ids()}
    gcps = []
    for index, point in enumerate(points):
        if not isinstance(point, dict) or "position" not in point:
            continue  # a point without a survey position is a tie point
        lat, lon, h = lla_of(point["position"], f"{path}: point {index}")
        seen = []
        for observation in point.get("observations") or []:
            camera = cameras.get(str(observation.get("shot_id"))) if isinstance(observation, dict) else None
            if camera is None:
                continue
            x, y = vector3([*observation.get("projection", [])[:2], 0.0], f"{path}: point {index} projection")[:2]
            size = opensfm_size(camera)
            seen.append((str(observation["shot_id"]), x * size + camera.width / 2, y * size + camera.height / 2))
        gcps.append(DeliveredGcp(str(point.get("id", index)), lat, lon, h, tuple(seen)))
    return tuple(gcps)


@dataclass(frozen=True)
class DeliveredModel:
    """What the reader gives the workspace: every component's summary, the scored one, its model and extras."""

    models: list[ModelSummary]
    scored: ModelSummary
    reconstruction: pycolmap.Reconstruction
    delivery: Delivery
    image_names: list[str] | None


def build_delivery(files: DeliveryFiles) -> DeliveredModel:
    """Convert the files read into the scored component's model and the delivery's extras."""
    layout, component = files.layout, files.component
    check_rig_instances(component, layout.reconstruction)
    reconstruction = build_reconstruction(component, build_cameras(component, layout.reconstruction),
                                          layout.reconstruction)
    point_keys, points = point_table(component, layout.reconstruction)
    tables = (observation_table(files.tracks, reconstruction, point_keys), points) if files.tracks else None
    reference = read_reference(files)
    topocentric = not layout.projected and reference is not None
    notes = (PROJECTED_NOTE,) if layout.projected else ()
    delivery = Delivery(layout.format, layout.reconstruction, tuple(layout.files()), reference, topocentric,
                        delivered_positions(files, topocentric), delivered_gcps(files, reconstruction), notes, tables)
    return DeliveredModel(files.models, files.scored, reconstruction, delivery, layout.image_names())


def read_delivery(layout: DeliveryLayout) -> DeliveredModel:
    """Read a delivery in one pass: its files (each once), then the model built from them (the garbage
    collector paused: the parsed documents hold no cycles, see :mod:`.jsonfile`)."""
    with paused_gc():
        return build_delivery(read_files(layout))
