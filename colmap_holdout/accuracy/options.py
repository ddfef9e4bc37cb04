"""The reference options ``align`` and ``check`` share: GNSS, GCPs and checkpoints, frame, surface, depth profile.

One frozen dataclass nested in both :class:`~colmap_holdout.accuracy.align.AlignParameters`
and :class:`~colmap_holdout.delivery.check.CheckParameters`, so that a check hands its
alignment the same options without copying them field by field.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.elevation.options import ElevationOptions
from colmap_holdout.accuracy.points.depth import DEFAULT_DEPTH_EPSILON, DEFAULT_DEPTH_FACTORS
from colmap_holdout.accuracy.points.surface import DEFAULT_RADIUS_M
from colmap_holdout.accuracy.survey_data.orientation import DEFAULT_THRESHOLD_DEG

#: Options written to the JSON ``parameters`` only when given (older outputs, and the golden ones, lack them).
WHEN_GIVEN = ("checkpoints", "gcp_height_unit", "gcps_in_sample", "elevation")


@dataclass(frozen=True)
class ReferenceOptions:
    """What the external reference is and how it is read: camera GNSS, GCPs, the frame, a surface, the profile."""

    gnss_source: str | None = None
    gnss_file: Path | None = None
    crs: str | None = None
    gcps: Path | None = None
    #: ``--checkpoints`` (repeatable): comma-separated GCP names, a gcp_list.txt, or a survey point file.
    checkpoints: tuple[str, ...] = ()
    #: ``--gcp-height-unit m|ft|us-ft``: overrides the CRS's vertical unit for GCP heights.
    gcp_height_unit: str | None = None
    #: The GCP file is the delivery's own (an ODM project's gcp_list.txt, found, not given): in-sample.
    gcps_in_sample: bool = False
    model_frame: str | None = None
    checkpoint_accuracy: tuple[float, float] | None = None
    gnss_accuracy_m: float | None = None
    inlier_threshold_m: float | None = None
    reference_surface: Path | None = None
    surface_crs: str | None = None
    surface_radius_m: float = DEFAULT_RADIUS_M
    depth_factors: tuple[float, ...] = DEFAULT_DEPTH_FACTORS
    depth_epsilon: float = DEFAULT_DEPTH_EPSILON
    depth_profile: bool = True
    #: ``--orientation-threshold``: degrees from the robust bias beyond which an image disagrees with its gimbal record.
    orientation_threshold_deg: float = DEFAULT_THRESHOLD_DEG
    #: Elevation at surveyed points: how survey point files are read and the surfaces tested.
    elevation: ElevationOptions = ElevationOptions()

    def to_dict(self) -> dict[str, Any]:
        """Plain data (paths as strings, tuples as lists); the :data:`WHEN_GIVEN` options only when set."""
        data: dict[str, Any] = {}
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if item.name in WHEN_GIVEN and (value in (None, False, ()) or value == ElevationOptions()):
                continue
            if isinstance(value, ElevationOptions):
                value = value.to_dict()
            elif isinstance(value, Path):
                value = str(value)
            elif isinstance(value, tuple):
                value = list(value)
            data[item.name] = value
        return data


def ordered(data: dict[str, Any], order: Sequence[str]) -> dict[str, Any]:
    """``data`` with the keys of ``order`` first, in that order (the stable JSON layout), then the rest."""
    return {**{key: data[key] for key in order if key in data},
            **{key: value for key, value in data.items() if key not in order}}
