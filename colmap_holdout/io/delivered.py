"""What an OpenSfM dataset or OpenDroneMap project carries beside its model (SPEC "OpenSfM and
OpenDroneMap deliveries"): its format, the files read, its reference, GNSS positions and GCPs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from colmap_holdout.io.observations import Observations, PointTable

FORMAT_COLMAP = "colmap"
FORMAT_OPENSFM = "opensfm"
FORMAT_ODM = "odm"


@dataclass(frozen=True)
class DeliveredPosition:
    """The GNSS position a delivery's own files give one image: WGS84 (``lla``) or topocentric ENU metres."""

    name: str
    origin: str  # the file (``exif/NAME.exif``) or ``gps_position`` of the reconstruction JSON
    lla: tuple[float, float, float] | None = None
    topocentric: tuple[float, float, float] | None = None
    sigma_m: float | None = None  # OpenSfM's ``dop``


@dataclass(frozen=True)
class DeliveredGcp:
    """A surveyed point of ``ground_control_points.json``: WGS84, with COLMAP pixels per image."""

    name: str
    lat: float
    lon: float
    h: float
    observations: tuple[tuple[str, float, float], ...]  # image name, x, y (COLMAP pixels)


@dataclass(frozen=True)
class Delivery:
    """An OpenSfM or ODM delivery's extras; the model itself is the workspace's reconstruction."""

    format: str
    reconstruction_file: Path
    files: tuple[Path, ...]
    reference_lla: tuple[float, float, float] | None
    topocentric: bool
    positions: tuple[DeliveredPosition, ...]
    gcps: tuple[DeliveredGcp, ...]
    notes: tuple[str, ...]
    tables: tuple[Observations, PointTable] | None

    @property
    def model_frame(self) -> str | None:
        """``enu:LAT,LON,ALT`` of the reference when the model is topocentric (the default ``--model-frame``)."""
        if not self.topocentric or self.reference_lla is None:
            return None
        return "enu:{!r},{!r},{!r}".format(*self.reference_lla)

    def listed_files(self, root: Path) -> list[str]:
        """The files read, relative to ``root``, with the ``exif/`` files counted in one entry."""
        is_exif = [p.parent.name == "exif" and p.suffix == ".exif" for p in self.files]
        exif = [p for p, flag in zip(self.files, is_exif, strict=True) if flag]
        listed = [relative(p, root) for p, flag in zip(self.files, is_exif, strict=True) if not flag]
        if exif:
            listed.append(f"{relative(exif[0].parent, root)}/*.exif ({len(exif)} files)")
        return listed


def relative(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` when it is inside it, else as given."""
    try:
        return str(path.relative_to(root))
    except ValueError:
        return str(path)
