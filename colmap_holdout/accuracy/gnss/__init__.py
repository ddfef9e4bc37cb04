"""GNSS positions of images (pose priors, EXIF/XMP, text files) and pyproj frames."""

from colmap_holdout.accuracy.gnss.frames import LocalFrame, parse_crs, to_wgs84, wgs84_to_ecef
from colmap_holdout.accuracy.gnss.positions import RTK_FIXED, SOURCES, GnssFix
from colmap_holdout.accuracy.gnss.sources import GnssCollection, GnssRequest, collect_gnss

__all__ = [
    "RTK_FIXED", "SOURCES", "GnssCollection", "GnssFix", "GnssRequest", "LocalFrame", "collect_gnss",
    "parse_crs", "to_wgs84", "wgs84_to_ecef",
]
