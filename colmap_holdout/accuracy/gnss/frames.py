"""Coordinate transformations, all through pyproj: any CRS to WGS84 (EPSG:4979), ECEF, local ENU.

No geodesy is written here by hand: every conversion is a pyproj transformer. pyproj is
imported by the functions that use it (0.05 s that a command without GNSS does not pay).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS, Transformer

Array = NDArray[np.float64]

WGS84_3D = "EPSG:4979"
ECEF = "EPSG:4978"


@lru_cache(maxsize=256)
def known_crs(text: str) -> CRS | None:
    """pyproj's CRS for a string, or None; cached, as a batch meets the same few many times."""
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(text)
    except CRSError:
        return None


def parse_crs(text: str, what: str = "--crs") -> CRS:
    """A CRS from ``EPSG:XXXX`` or any string pyproj accepts; unknown codes are bad input."""
    crs = known_crs(text.strip())
    if crs is None:
        raise BadInputError(f"{what}: unknown coordinate reference system {text.strip()!r}")
    return crs


def to_wgs84(crs: CRS, x: Array, y: Array, z: Array) -> tuple[Array, Array, Array]:
    """Coordinates in ``crs`` (x/y in its easting-northing or lon-lat order) to (lat, lon, h) in EPSG:4979.

    A 2D source CRS passes the height through unchanged: it must then be ellipsoidal
    (or at least on the same vertical datum as the other positions).
    """
    from pyproj import Transformer
    from pyproj.exceptions import ProjError

    try:
        transformer = Transformer.from_crs(crs, WGS84_3D, always_xy=True)
        lon, lat, h = transformer.transform(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float),
                                            errcheck=True)
    except ProjError as exc:
        raise BadInputError(f"cannot transform from {crs.to_string()} to WGS84: {exc}") from exc
    return np.asarray(lat, float), np.asarray(lon, float), np.asarray(h, float)


def wgs84_to_ecef(lat: Array, lon: Array, h: Array) -> Array:
    """(lat, lon, h) in EPSG:4979 to (n, 3) ECEF metres (EPSG:4978)."""
    from pyproj import Transformer

    transformer = Transformer.from_crs(WGS84_3D, ECEF, always_xy=True)
    x, y, z = transformer.transform(np.asarray(lon, float), np.asarray(lat, float), np.asarray(h, float))
    return np.column_stack([np.atleast_1d(x), np.atleast_1d(y), np.atleast_1d(z)]).astype(np.float64)


@dataclass(frozen=True)
class LocalFrame:
    """A local east-north-up frame (metres) tangent to the WGS84 ellipsoid at an origin."""

    lat0: float
    lon0: float
    h0: float
    _topocentric: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from pyproj import Transformer

        lat0, lon0, h0 = float(self.lat0), float(self.lon0), float(self.h0)  # numpy 2's repr is np.float64(...)
        pipeline = f"+proj=topocentric +ellps=WGS84 +lat_0={lat0!r} +lon_0={lon0!r} +h_0={h0!r}"
        object.__setattr__(self, "_topocentric", Transformer.from_pipeline(pipeline))

    @classmethod
    def around(cls, lat: Array, lon: Array, h: Array) -> LocalFrame:
        """A frame whose origin is the median of the given positions (robust to one stray fix)."""
        return cls(float(np.median(lat)), float(np.median(lon)), float(np.median(h)))

    def enu(self, lat: Array, lon: Array, h: Array) -> Array:
        """(n, 3) east, north, up metres of WGS84 positions."""
        ecef = wgs84_to_ecef(lat, lon, h)
        e, n, u = self._topocentric.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
        return np.column_stack([np.atleast_1d(e), np.atleast_1d(n), np.atleast_1d(u)]).astype(np.float64)

    def geodetic(self, enu: Array) -> tuple[Array, Array, Array]:
        """The inverse of :meth:`enu`: (lat, lon, h) of (n, 3) ENU metres."""
        from pyproj import Transformer
        from pyproj.enums import TransformDirection

        enu = np.asarray(enu, dtype=np.float64).reshape(-1, 3)
        x, y, z = self._topocentric.transform(enu[:, 0], enu[:, 1], enu[:, 2], direction=TransformDirection.INVERSE)
        back = Transformer.from_crs(ECEF, WGS84_3D, always_xy=True)
        lon, lat, h = back.transform(x, y, z)
        return np.asarray(lat, float), np.asarray(lon, float), np.asarray(h, float)
