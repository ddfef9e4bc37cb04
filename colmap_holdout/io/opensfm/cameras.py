"""OpenSfM cameras as pycolmap cameras (SPEC "OpenSfM and OpenDroneMap deliveries", Cameras).

OpenSfM normalises focal lengths and principal points by ``size = max(width, height)`` and
centres its image coordinates: a normalised ``x`` is the COLMAP pixel ``x * size + width / 2``.
Every projection maps onto a COLMAP model with the same distortion formula:

- ``perspective`` (focal, k1, k2) -> RADIAL, or SIMPLE_RADIAL when k2 is 0;
- ``simple_radial`` / ``radial`` -> SIMPLE_RADIAL / RADIAL, or OPENCV when focal_y differs
  from focal_x (COLMAP's radial models have one focal length);
- ``brown`` (k1, k2, k3, p1, p2) -> FULL_OPENCV (k4 = k5 = k6 = 0);
- ``fisheye`` (focal, k1, k2) -> OPENCV_FISHEYE (k3 = k4 = 0); ``fisheye_opencv`` -> OPENCV_FISHEYE.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pycolmap

from colmap_holdout.errors import BadInputError

SUPPORTED = ("perspective", "simple_radial", "radial", "brown", "fisheye", "fisheye_opencv")


class CameraReader:
    """The numbers of one OpenSfM camera object, checked as they are read."""

    def __init__(self, key: str, obj: Any, path: Path) -> None:
        if not isinstance(obj, dict):
            raise BadInputError(f"{path}: camera {key!r} is not an object")
        self.key, self.obj, self.path = key, obj, path
        self.width = int(self.number("width"))
        self.height = int(self.number("height"))
        if self.width <= 0 or self.height <= 0:
            raise BadInputError(f"{path}: camera {key!r} has size {self.width}x{self.height}")
        self.size = float(max(self.width, self.height))

    def number(self, name: str, default: float | None = None) -> float:
        """A finite number of the camera; missing (without a default) or not a number is bad input."""
        value: Any = self.obj.get(name, default)
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise BadInputError(f"{self.path}: camera {self.key!r} has no number {name!r}") from None
        if not math.isfinite(number):
            raise BadInputError(f"{self.path}: camera {self.key!r}: {name} is not finite")
        return number

    def distortion(self, *names: str) -> list[float]:
        """Distortion coefficients, 0 when absent (as OpenSfM reads them)."""
        return [self.number(name, 0.0) for name in names]

    def focal(self) -> float:
        """``focal`` in pixels."""
        return self.number("focal") * self.size

    def focals(self) -> tuple[float, float]:
        """``focal_x``, ``focal_y`` in pixels."""
        return self.number("focal_x") * self.size, self.number("focal_y") * self.size

    def centre(self) -> tuple[float, float]:
        """The principal point in COLMAP pixels (``c_x``, ``c_y`` are normalised by size, 0 at the centre)."""
        return (self.number("c_x", 0.0) * self.size + self.width / 2,
                self.number("c_y", 0.0) * self.size + self.height / 2)

    def image_centre(self) -> tuple[float, float]:
        """The image centre in COLMAP pixels (the principal point of perspective and fisheye)."""
        return self.width / 2, self.height / 2


def perspective(c: CameraReader) -> tuple[str, list[float]]:
    k1, k2 = c.distortion("k1", "k2")
    if k2 == 0.0:
        return "SIMPLE_RADIAL", [c.focal(), *c.image_centre(), k1]
    return "RADIAL", [c.focal(), *c.image_centre(), k1, k2]


def radial_of(names: tuple[str, ...], model: str) -> Callable[[CameraReader], tuple[str, list[float]]]:
    """``simple_radial`` / ``radial``: one focal length, else OPENCV with the same radial terms."""
    def convert(c: CameraReader) -> tuple[str, list[float]]:
        fx, fy = c.focals()
        ks = c.distortion(*names)
        if fx == fy:
            return model, [fx, *c.centre(), *ks]
        return "OPENCV", [fx, fy, *c.centre(), *ks, *[0.0] * (2 - len(ks)), 0.0, 0.0]
    return convert


def brown(c: CameraReader) -> tuple[str, list[float]]:
    k1, k2, k3, p1, p2 = c.distortion("k1", "k2", "k3", "p1", "p2")
    return "FULL_OPENCV", [*c.focals(), *c.centre(), k1, k2, p1, p2, k3, 0.0, 0.0, 0.0]


def fisheye(c: CameraReader) -> tuple[str, list[float]]:
    f = c.focal()
    return "OPENCV_FISHEYE", [f, f, *c.image_centre(), *c.distortion("k1", "k2"), 0.0, 0.0]


def fisheye_opencv(c: CameraReader) -> tuple[str, list[float]]:
    return "OPENCV_FISHEYE", [*c.focals(), *c.centre(), *c.distortion("k1", "k2", "k3", "k4")]


CONVERTERS: dict[str, Callable[[CameraReader], tuple[str, list[float]]]] = {
    "perspective": perspective,
    "simple_radial": radial_of(("k1",), "SIMPLE_RADIAL"),
    "radial": radial_of(("k1", "k2"), "RADIAL"),
    "brown": brown,
    "fisheye": fisheye,
    "fisheye_opencv": fisheye_opencv,
}


def colmap_camera(camera_id: int, key: str, obj: Any, path: Path) -> pycolmap.Camera:
    """The pycolmap camera of OpenSfM camera ``key``; an unsupported projection type is bad input."""
    reader = CameraReader(key, obj, path)
    projection = obj.get("projection_type", "perspective")
    convert = CONVERTERS.get(projection)
    if convert is None:
        raise BadInputError(f"{path}: camera {key!r} has projection type {projection!r}, which is not supported "
                            f"(supported: {', '.join(SUPPORTED)})")
    model, params = convert(reader)
    return pycolmap.Camera(camera_id=camera_id, model=model, width=reader.width, height=reader.height,
                           params=params)


def opensfm_size(camera: pycolmap.Camera) -> float:
    """OpenSfM's normaliser of a camera: ``max(width, height)``."""
    return float(max(camera.width, camera.height))
