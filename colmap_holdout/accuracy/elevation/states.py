"""Each checkpoint on each surface: its state and its row (SPEC "Each checkpoint on each surface", "Land cover").

The first state that holds: ``control`` (a control point or in-sample GCP: it tests
nothing), ``excluded`` (named with ``--exclude``), ``no_surface`` (with the reason),
``steep`` (the local slope beyond ``--max-slope`` percent), ``measured``. A point whose
code is ``VVA`` or one of ``--vegetated-codes`` (both case-insensitive) is vegetated.
Rows keep the coordinates and heights in the surface's frame and units; ``dz_m`` is the
surface minus the checkpoint, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.elevation.heights import DEFAULT_MAX_EDGE_M, METRES, SurfaceHeights, SurfaceUnits
from colmap_holdout.accuracy.elevation.points3d import DEFAULT_POINT_RADIUS_M

Array = NDArray[np.float64]

CONTROL = "control"
EXCLUDED = "excluded"
NO_SURFACE = "no_surface"
STEEP = "steep"
MEASURED = "measured"
STATES = (CONTROL, EXCLUDED, NO_SURFACE, STEEP, MEASURED)
DEFAULT_MAX_SLOPE_PERCENT = 10.0
VEGETATED_CODE = "VVA"
OUTSIDE_EXTENT = "outside the product's extent"
NO_POSITION = "no position in this surface's frame"


@dataclass(frozen=True)
class ElevationSettings:
    """The elevation test's options (lengths in metres; ``checkpoint_vertical_m`` is V of --checkpoint-accuracy)."""

    vertical_tolerance_m: float
    max_slope_percent: float = DEFAULT_MAX_SLOPE_PERCENT
    point_radius_m: float = DEFAULT_POINT_RADIUS_M
    max_edge_m: float = DEFAULT_MAX_EDGE_M
    checkpoint_vertical_m: float | None = None
    vegetated_codes: frozenset[str] = field(default_factory=frozenset)
    excluded: frozenset[str] = field(default_factory=frozenset)

    def is_vegetated(self, code: str | None) -> bool:
        """Whether a point's code marks it vegetated (``VVA`` or one of ``--vegetated-codes``, any case)."""
        if code is None:
            return False
        wanted = {VEGETATED_CODE, *(c.upper() for c in self.vegetated_codes)}
        return code.strip().upper() in wanted


@dataclass(frozen=True)
class SurfaceCheckpoints:
    """The checkpoints in one surface's frame: e, n and z in its units; ``control`` names those that test nothing."""

    names: tuple[str, ...]
    e: Array
    n: Array
    z: Array
    codes: tuple[str | None, ...]
    control: frozenset[str] = field(default_factory=frozenset)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def xy(self) -> Array:
        """(m, 2) horizontal coordinates, for the surface's height functions."""
        return np.column_stack([np.asarray(self.e, dtype=np.float64), np.asarray(self.n, dtype=np.float64)])


@dataclass(frozen=True)
class ElevationRow:
    """One checkpoint on one surface (heights in the surface's unit, ``dz_m`` in metres, ``slope`` a fraction)."""

    name: str
    e: float
    n: float
    z_survey: float | None
    z_surface: float | None
    dz_m: float | None
    code: str | None
    state: str
    reason: str | None
    slope: float | None
    n_used: int
    vegetated: bool
    note: str | None
    inside_extent: bool

    @property
    def tests(self) -> bool:
        """Whether the point tests the surface (neither control nor excluded)."""
        return self.state not in (CONTROL, EXCLUDED)

    def to_dict(self, surface: str) -> dict[str, Any]:
        """A ``summary.elevation_points`` row."""
        return {"surface": surface, "name": self.name, "e": self.e, "n": self.n, "z_survey": self.z_survey,
                "z_surface": self.z_surface, "dz_m": self.dz_m, "code": self.code, "state": self.state,
                "reason": self.reason, "slope": self.slope, "n_used": self.n_used, "vegetated": self.vegetated,
                "note": self.note}


def finite_or_none(value: float) -> float | None:
    """A float, or None where it is NaN or infinite."""
    return float(value) if math.isfinite(value) else None


def inside(e: float, n: float, extent: tuple[float, float, float, float] | None) -> bool:
    """Whether (e, n) lies within the extent (xmin, ymin, xmax, ymax); everything does without one."""
    if extent is None:
        return math.isfinite(e) and math.isfinite(n)
    xmin, ymin, xmax, ymax = extent
    return xmin <= e <= xmax and ymin <= n <= ymax


def first_state(name: str, control: frozenset[str], settings: ElevationSettings, reason: str | None,
                slope: float | None) -> str:
    """SPEC's order: control, excluded, no_surface, steep, measured."""
    if name in control:
        return CONTROL
    if name in settings.excluded:
        return EXCLUDED
    if reason is not None:
        return NO_SURFACE
    if slope is not None and 100.0 * slope > settings.max_slope_percent:
        return STEEP
    return MEASURED


def joined(*notes: str | None) -> str | None:
    """The notes that are given, joined by "; "."""
    given = [note for note in notes if note]
    return "; ".join(given) if given else None


def elevation_rows(checkpoints: SurfaceCheckpoints, heights: SurfaceHeights, settings: ElevationSettings,
                   extent: tuple[float, float, float, float] | None = None, units: SurfaceUnits = METRES,
                   row_note: str | None = None) -> tuple[ElevationRow, ...]:
    """A row with its state for every checkpoint; ``row_note`` goes on every row (e.g. heights compared as given)."""
    if len(heights) != len(checkpoints):
        raise ValueError(f"{len(heights)} heights for {len(checkpoints)} checkpoints")
    rows = []
    for index, name in enumerate(checkpoints.names):
        e, n, z = (float(checkpoints.e[index]), float(checkpoints.n[index]), float(checkpoints.z[index]))
        z_surface = float(heights.z[index])
        is_inside = inside(e, n, extent)
        reason = heights.reasons[index]
        if not all(math.isfinite(v) for v in (e, n, z)):
            reason = NO_POSITION
        elif reason is None and not math.isfinite(z_surface):
            reason = "no surface height"
        elif reason is not None and not is_inside:
            reason = OUTSIDE_EXTENT
        has_surface = reason is None
        slope = finite_or_none(float(heights.slope[index])) if has_surface else None
        dz = (z_surface - z) * units.vertical_m if has_surface else None
        rows.append(ElevationRow(
            name=name, e=e, n=n, z_survey=finite_or_none(z), z_surface=z_surface if has_surface else None, dz_m=dz,
            code=checkpoints.codes[index], state=first_state(name, checkpoints.control, settings, reason, slope),
            reason=reason, slope=slope, n_used=int(heights.n_used[index]) if has_surface else 0,
            vegetated=settings.is_vegetated(checkpoints.codes[index]), note=joined(heights.notes[index], row_note),
            inside_extent=is_inside))
    return tuple(rows)
