"""GNSS positions that an OpenSfM dataset or ODM project carries (``exif/*.exif``, ``gps_position``).

A ``gps_position`` is topocentric (ENU metres at the reference): it is converted to WGS84
with pyproj through the same topocentric frame ``align`` uses. OpenSfM's ``dop`` is its
position standard deviation in metres, so it becomes the fix's sigma on every axis.
"""

from __future__ import annotations

import numpy as np

from colmap_holdout.accuracy.gnss.frames import LocalFrame
from colmap_holdout.accuracy.gnss.positions import SOURCE_OPENSFM, GnssFix
from colmap_holdout.io.delivered import DeliveredPosition, Delivery


def fix_of(position: DeliveredPosition, lla: tuple[float, float, float]) -> GnssFix:
    """A :class:`GnssFix` at ``lla`` with the position's dop as its sigma."""
    sigma = position.sigma_m
    return GnssFix(position.name, lla[0], lla[1], lla[2], SOURCE_OPENSFM,
                   std_m=(sigma, sigma, sigma) if sigma is not None else None, detail=position.origin)


def delivered_fixes(delivery: Delivery | None) -> dict[str, GnssFix]:
    """The delivery's positions by image name (WGS84); empty for a COLMAP workspace."""
    if delivery is None:
        return {}
    fixes = {p.name: fix_of(p, p.lla) for p in delivery.positions if p.lla is not None}
    topocentric = [p for p in delivery.positions if p.lla is None and p.topocentric is not None]
    if topocentric and delivery.reference_lla is not None:
        lat, lon, h = LocalFrame(*delivery.reference_lla).geodetic(np.array([p.topocentric for p in topocentric]))
        for k, position in enumerate(topocentric):
            fixes[position.name] = fix_of(position, (float(lat[k]), float(lon[k]), float(h[k])))
    return fixes
