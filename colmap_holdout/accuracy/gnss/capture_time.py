"""When each image was taken: EXIF ``DateTimeOriginal`` plus ``SubSecTimeOriginal`` (exifread), in seconds.

exifread reads the tags (:mod:`colmap_holdout.accuracy.gnss.exif`); this module parses them,
and the time column of a GNSS text file. The times order the images for the shapes of the
camera residuals (SPEC "The shape of the camera residuals"). They are the camera's clock,
read as if it were UTC: only differences between images of one capture matter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any

#: EXIF's date-time layout (``2017:08:14 10:42:07``).
EXIF_DATETIME = "%Y:%m:%d %H:%M:%S"
SOURCE_EXIF_TIME = "EXIF DateTimeOriginal + SubSecTimeOriginal"
SOURCE_FILE_TIME = "the --gnss file's time column"


@dataclass(frozen=True)
class CaptureTimes:
    """Capture times (seconds) by image name, and where they came from (None: no times)."""

    by_name: dict[str, float] = field(default_factory=dict)
    source: str | None = None

    @classmethod
    def none(cls) -> CaptureTimes:
        """No capture time for any image."""
        return cls()

    def of(self, names: Sequence[str]) -> list[float | None] | None:
        """The times of ``names`` in their order (None where missing); None without any time."""
        if not self.by_name:
            return None
        return [self.by_name.get(name) for name in names]


def parse_exif_datetime(text: str | None, subsec: str | None = None) -> float | None:
    """``DateTimeOriginal`` (and ``SubSecTimeOriginal`` digits as a fraction) as seconds; None for junk."""
    if not text:
        return None
    try:
        moment = datetime.strptime(text.strip(), EXIF_DATETIME).replace(tzinfo=timezone.utc)
    except ValueError:
        return None
    seconds = moment.timestamp()
    digits = (subsec or "").strip()
    if digits.isdigit():
        seconds += int(digits) / 10 ** len(digits)
    return seconds


def tag_string(tags: dict[str, Any], key: str) -> str | None:
    """An ASCII EXIF tag (exifread) as text, or None."""
    tag = tags.get(key)
    return None if tag is None else str(tag.values)


def tags_capture_time(tags: dict[str, Any]) -> float | None:
    """The capture time held in a file's EXIF tags (``EXIF DateTimeOriginal``, else ``Image DateTime``)."""
    original = tag_string(tags, "EXIF DateTimeOriginal")
    if original is not None:
        return parse_exif_datetime(original, tag_string(tags, "EXIF SubSecTimeOriginal"))
    return parse_exif_datetime(tag_string(tags, "Image DateTime"), tag_string(tags, "EXIF SubSecTime"))


def parse_time_field(text: str) -> float | None:
    """A time column's value: seconds (``1370354602.5``) or an ISO 8601 date-time (UTC unless it says)."""
    try:
        value = float(text)
    except ValueError:
        pass
    else:
        return value if math.isfinite(value) else None
    try:
        moment = datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        return None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=timezone.utc)
    return moment.timestamp()
