"""A GNSS position of one image, always held as WGS84 (EPSG:4979) latitude, longitude, height."""

from __future__ import annotations

import math
from dataclasses import dataclass

from colmap_holdout.errors import BadInputError

SOURCE_POSE_PRIORS = "pose_priors"
SOURCE_EXIF = "exif"
SOURCE_FILE = "file"
#: An OpenSfM dataset's or ODM project's own positions (``exif/*.exif`` or ``gps_position``).
SOURCE_OPENSFM = "opensfm"
#: Preference order when ``--gnss-source`` is not given.
SOURCES = (SOURCE_OPENSFM, SOURCE_POSE_PRIORS, SOURCE_EXIF, SOURCE_FILE)

#: DJI ``RtkFlag`` values: 50 is a fixed solution, 34 float, 16 single-point, 0 none.
RTK_FIXED = 50


@dataclass(frozen=True)
class GnssFix:
    """The position of one image and where it came from."""

    name: str
    lat: float
    lon: float
    h: float
    source: str
    rtk_flag: int | None = None
    std_m: tuple[float | None, float | None, float | None] | None = None  # lon (east), lat (north), height
    detail: str | None = None
    time_s: float | None = None  # capture time (seconds) when the source gives one

    @property
    def is_finite(self) -> bool:
        """True when latitude, longitude and height are all finite numbers."""
        return all(math.isfinite(v) for v in (self.lat, self.lon, self.h))

    @property
    def rtk_fixed(self) -> bool | None:
        """Whether the fix is RTK fixed (DJI RtkFlag 50); None when unknown."""
        return None if self.rtk_flag is None else self.rtk_flag == RTK_FIXED


def check_geodetic(lat: float, lon: float, where: str) -> None:
    """Latitude within +-90 and longitude within +-180 degrees, or bad input."""
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise BadInputError(f"{where}: latitude {lat} / longitude {lon} out of range "
                            "(projected coordinates need --crs EPSG:XXXX)")
