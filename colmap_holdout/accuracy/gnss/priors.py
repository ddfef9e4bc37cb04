"""GNSS positions from the database's ``pose_priors`` (written by COLMAP's feature extractor)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from colmap_holdout.accuracy.gnss.positions import SOURCE_POSE_PRIORS, GnssFix, check_geodetic
from colmap_holdout.db.pose_priors import read_pose_priors


@dataclass
class PriorReading:
    """The usable WGS84 priors, and counts of the ones that could not be used."""

    fixes: dict[str, GnssFix] = field(default_factory=dict)
    n_non_finite: int = 0
    n_other_system: int = 0


def std_from_covariance(covariance: tuple[float, ...] | None) -> tuple[float | None, float | None, float | None] | None:
    """Standard deviations from the diagonal of a 3x3 covariance; None when unknown (NaN)."""
    if covariance is None:
        return None
    diagonal = [covariance[0], covariance[4], covariance[8]]
    stds = [math.sqrt(v) if math.isfinite(v) and v >= 0 else None for v in diagonal]
    return None if all(s is None for s in stds) else (stds[0], stds[1], stds[2])


def read_prior_fixes(database_path: Path, names: Iterable[str]) -> PriorReading:
    """WGS84 position priors of the named images (COLMAP stores latitude, longitude, altitude)."""
    wanted = set(names)
    reading = PriorReading()
    for row in read_pose_priors(database_path):
        if row.name not in wanted:
            continue
        if row.coordinate_system != "WGS84":
            reading.n_other_system += 1
            continue
        lat, lon, h = row.position
        if not all(math.isfinite(v) for v in row.position):
            reading.n_non_finite += 1
            continue
        check_geodetic(lat, lon, f"pose prior of {row.name}")
        covariance = row.covariance
        std = std_from_covariance(covariance)
        reading.fixes[row.name] = GnssFix(row.name, lat, lon, h, SOURCE_POSE_PRIORS, std_m=std)
    return reading
