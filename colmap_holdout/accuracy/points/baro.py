"""Barometric evidence (SPEC "3D points"): DJI XMP ``RelativeAltitude`` against the model's camera heights.

A DJI drone records its barometric height above the take-off point. Where the take-off
was at the level of the ground below, that is the camera's height above the ground, which
the model also gives (after the similarity to the GNSS positions). Their ratio is
evidence about the depth scale, never a verdict.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from colmap_holdout.accuracy.gnss.exif import image_dji_fields
from colmap_holdout.accuracy.gnss.xmp import dji_float

MIN_BARO_IMAGES = 3
BARO_ASSUMPTION = ("barometric heights (DJI XMP RelativeAltitude) are above the take-off point: the ratio assumes "
                   "a take-off at the level of the ground below; it is evidence, never a verdict")


def relative_altitudes(image_path: Path, names: Sequence[str]) -> dict[str, float]:
    """DJI XMP ``RelativeAltitude`` (metres) of each named image that carries one."""
    altitudes = {}
    for name in names:
        path = image_path / name
        if not path.is_file():
            continue
        value = dji_float(image_dji_fields(path, name), "RelativeAltitude")
        if value is not None and np.isfinite(value):
            altitudes[name] = value
    return altitudes


def empty_baro(reason: str) -> dict[str, Any]:
    """The barometric fields when there is no evidence, and why."""
    return {"baro_n": 0, "baro_height_m": None, "model_height_m": None, "baro_ratio": None, "baro_reason": reason}


def barometric_evidence(altitudes: dict[str, float], model_heights_m: Sequence[float]) -> dict[str, Any]:
    """The median RelativeAltitude, the median model camera height above its ground, and their ratio."""
    if len(altitudes) < MIN_BARO_IMAGES:
        return empty_baro(f"{len(altitudes)} image(s) carry DJI XMP RelativeAltitude (at least {MIN_BARO_IMAGES} "
                          "needed)")
    baro = float(np.median(list(altitudes.values())))
    model = float(np.median(model_heights_m)) if len(model_heights_m) else None
    ratio = model / baro if model is not None and baro > 0 else None
    return {"baro_n": len(altitudes), "baro_height_m": baro, "model_height_m": model, "baro_ratio": ratio,
            "baro_reason": None if ratio is not None else "the barometric height is not positive",
            "baro_assumption": BARO_ASSUMPTION}
