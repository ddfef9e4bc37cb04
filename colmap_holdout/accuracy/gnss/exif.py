"""GNSS positions from image files: EXIF GPS tags (exifread) and DJI XMP (RTK flag and accuracy).

Latitude and longitude come from EXIF ``GPSLatitude``/``GPSLongitude`` (as COLMAP's feature
extractor reads them), falling back to DJI XMP ``GpsLatitude``/``GpsLongitude``. The height
is EXIF ``GPSAltitude`` (again as COLMAP), falling back to DJI ``AbsoluteAltitude``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.gnss.capture_time import tags_capture_time
from colmap_holdout.accuracy.gnss.positions import SOURCE_EXIF, GnssFix, check_geodetic
from colmap_holdout.accuracy.gnss.xmp import SEARCH_BYTES, dji_fields, dji_float, find_packet
from colmap_holdout.errors import BadInputError


@dataclass
class ExifReading:
    """Positions read from the image files, and the images that gave none."""

    fixes: dict[str, GnssFix] = field(default_factory=dict)
    missing_files: list[str] = field(default_factory=list)
    without_gps: list[str] = field(default_factory=list)
    unreadable: list[str] = field(default_factory=list)


def ratio_value(value: Any) -> float | None:
    """An EXIF rational (or integer) as a float; None for a zero denominator or junk."""
    try:
        return float(value)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return None


def dms_degrees(values: Sequence[Any] | None) -> float | None:
    """Degrees, minutes, seconds rationals to decimal degrees."""
    if not values or len(values) != 3:
        return None
    parts = [ratio_value(v) for v in values]
    if any(p is None for p in parts):
        return None
    degrees, minutes, seconds = (float(p) for p in parts)  # type: ignore[arg-type]
    return degrees + minutes / 60.0 + seconds / 3600.0


def tag_values(tags: dict[str, Any], key: str) -> Any:
    """The decoded values of an EXIF tag, or None."""
    tag = tags.get(key)
    return None if tag is None else tag.values


def tag_text(tags: dict[str, Any], key: str) -> str | None:
    """An ASCII EXIF tag as stripped text (``'N'``), or None."""
    values = tag_values(tags, key)
    return None if values is None else str(values).strip().upper()


def exif_gps(tags: dict[str, Any]) -> tuple[float | None, float | None, float | None]:
    """Signed latitude, longitude and altitude from EXIF GPS tags (None where absent)."""
    lat = dms_degrees(tag_values(tags, "GPS GPSLatitude"))
    lon = dms_degrees(tag_values(tags, "GPS GPSLongitude"))
    if lat is not None and tag_text(tags, "GPS GPSLatitudeRef") == "S":
        lat = -lat
    if lon is not None and tag_text(tags, "GPS GPSLongitudeRef") == "W":
        lon = -lon
    altitude_values = tag_values(tags, "GPS GPSAltitude")
    alt = ratio_value(altitude_values[0]) if altitude_values else None
    ref = tag_values(tags, "GPS GPSAltitudeRef")
    if alt is not None and ref and ratio_value(ref[0]) == 1:
        alt = -alt
    return lat, lon, alt


def read_head(path: Path) -> bytes:
    """The leading bytes of a file, where JPEG metadata segments sit."""
    try:
        with path.open("rb") as handle:
            return handle.read(SEARCH_BYTES)
    except OSError as exc:
        raise BadInputError(f"cannot read image {path}: {exc.strerror or exc}") from exc


def image_dji_fields(path: Path, name: str) -> dict[str, str]:
    """The DJI XMP fields of an image file (empty without XMP)."""
    packet = find_packet(read_head(path))
    return dji_fields(packet, f"image {name}") if packet is not None else {}


def rtk_of(dji: dict[str, str]) -> tuple[int | None, tuple[float | None, float | None, float | None] | None]:
    """DJI ``RtkFlag`` and ``RtkStdLon/Lat/Hgt`` (metres), each None when absent."""
    flag = dji_float(dji, "RtkFlag")
    stds = (dji_float(dji, "RtkStdLon"), dji_float(dji, "RtkStdLat"), dji_float(dji, "RtkStdHgt"))
    return (int(flag) if flag is not None else None), (stds if any(s is not None for s in stds) else None)


class UnreadableExifError(Exception):
    """exifread could not parse the file's EXIF."""


def read_exif_tags(path: Path) -> dict[str, Any]:
    """The EXIF tags of a file; a parse failure raises :class:`UnreadableExifError`."""
    import logging

    import exifread  # imported here: a check with pose priors never reads EXIF

    # exifread logs a warning for every file without EXIF (PNG, ...); absence is reported in the result instead.
    logging.getLogger("exifread").setLevel(logging.ERROR)
    try:
        with path.open("rb") as handle:
            return dict(exifread.process_file(handle, details=False, extract_thumbnail=False))
    except OSError as exc:
        raise BadInputError(f"cannot read image {path}: {exc.strerror or exc}") from exc
    except Exception as exc:  # noqa: BLE001 - exifread raises many types on corrupt EXIF
        raise UnreadableExifError(f"{type(exc).__name__}: {exc}") from exc


def read_image_fix(path: Path, name: str) -> GnssFix | None:
    """The GNSS position of one image file, or None if it carries no GPS position."""
    tags = read_exif_tags(path)
    lat, lon, alt = exif_gps(tags)
    dji = image_dji_fields(path, name)
    lat = lat if lat is not None else dji_float(dji, "GpsLatitude")
    lon = lon if lon is not None else dji_float(dji, "GpsLongitude", "GpsLongtitude")
    detail = "EXIF GPSAltitude"
    if alt is None:
        alt = dji_float(dji, "AbsoluteAltitude")
        detail = "XMP AbsoluteAltitude"
    if lat is None or lon is None or alt is None:
        return None
    check_geodetic(lat, lon, f"EXIF GPS of {name}")
    flag, stds = rtk_of(dji)
    return GnssFix(name, lat, lon, alt, SOURCE_EXIF, rtk_flag=flag, std_m=stds, detail=detail,
                   time_s=tags_capture_time(tags))


def with_image_rtk(fix: GnssFix, image_path: Path) -> GnssFix:
    """A pose-prior fix with the RTK flag and accuracy from its image's XMP, when the image is there.

    COLMAP's pose priors come from the same EXIF but drop the RTK status; the images keep it.
    """
    path = image_path / fix.name
    if not path.is_file():
        return fix
    flag, stds = rtk_of(image_dji_fields(path, fix.name))
    if flag is None and stds is None:
        return fix
    return dataclasses.replace(fix, rtk_flag=flag, std_m=stds if stds is not None else fix.std_m,
                               detail="RTK status from the image's XMP")


def read_exif_fixes(image_path: Path, names: Iterable[str]) -> ExifReading:
    """EXIF/XMP positions of the named images under ``image_path``."""
    reading = ExifReading()
    for name in sorted(set(names)):
        path = image_path / name
        if not path.is_file():
            reading.missing_files.append(name)
            continue
        try:
            fix = read_image_fix(path, name)
        except UnreadableExifError:
            reading.unreadable.append(name)
            continue
        if fix is None:
            reading.without_gps.append(name)
        else:
            reading.fixes[name] = fix
    return reading


def read_capture_times(image_path: Path, names: Iterable[str]) -> dict[str, float]:
    """The EXIF capture time (seconds) of each named image under ``image_path`` that has one."""
    times: dict[str, float] = {}
    for name in sorted(set(names)):
        path = image_path / name
        if not path.is_file():
            continue
        try:
            seconds = tags_capture_time(read_exif_tags(path))
        except UnreadableExifError:
            continue
        if seconds is not None:
            times[name] = seconds
    return times
