"""The DJI gimbal record of each image: XMP ``GimbalYawDegree``, ``GimbalPitchDegree`` and ``GimbalRollDegree``.

Yaw is clockwise from north, pitch 0 at the horizon and -90 straight down, roll about the
optical axis (SPEC "Orientation against the gimbal record").
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

from colmap_holdout.accuracy.gnss.exif import image_dji_fields
from colmap_holdout.accuracy.gnss.xmp import dji_float

GIMBAL_KEYS = ("GimbalYawDegree", "GimbalPitchDegree", "GimbalRollDegree")
SOURCE_GIMBAL = "DJI XMP GimbalYawDegree / GimbalPitchDegree / GimbalRollDegree"


def read_gimbal(image_path: Path, names: Iterable[str]) -> dict[str, tuple[float, float, float]]:
    """(yaw, pitch, roll) in degrees of each named image under ``image_path`` whose XMP records all three."""
    record: dict[str, tuple[float, float, float]] = {}
    for name in names:
        path = image_path / name
        if not path.is_file():
            continue
        fields = image_dji_fields(path, name)
        angles = [dji_float(fields, key) for key in GIMBAL_KEYS]
        if all(a is not None and math.isfinite(a) for a in angles):
            yaw, pitch, roll = (float(a) for a in angles)  # type: ignore[arg-type]
            record[name] = (yaw, pitch, roll)
    return record
