"""The checkpoints that test the surfaces (SPEC "Which points test the surfaces"), as written and transformed.

Every point of a survey point file tests the surfaces, and so do the GCPs that "Survey
control" makes checkpoints. Control points and in-sample GCPs (ODM's own) test nothing:
they are listed with state ``control``, as is a survey point that has a control point's
name. Each set keeps its coordinates as written, in its own CRS, so that they are
transformed once into each surface's frame: ENU metres with ellipsoidal heights for the
3D points, the product's own CRS for a product.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.control.gcps import GcpList, grouped
from colmap_holdout.accuracy.control.units import has_vertical_datum, height_unit, survey_to_wgs84, vertical_axis
from colmap_holdout.accuracy.elevation.survey_points import GCP_LIST, SurveyPointFile
from colmap_holdout.accuracy.gnss.datum import missing_grids
from colmap_holdout.accuracy.gnss.frames import LocalFrame
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]

#: A GCP's role in "Survey control" (accuracy.control.gcps), and the role that tests a surface.
CHECKPOINT = "checkpoint"
#: A survey point file's points are all checkpoints (SPEC): none is triangulated, none fixes the frame.
MAX_DISTANCE_M = 10_000.0
AS_GIVEN_NOTE = "heights compared as given: {side} has no vertical datum"


@dataclass(frozen=True)
class CheckShots:
    """One set of checkpoints as written: a survey point file, or the GCPs of one gcp_list.txt.

    ``x``, ``y``, ``z`` are in the units of ``crs`` (``z`` in ``height_unit`` when given);
    ``control`` names the points of this set that test nothing.
    """

    source: str
    kind: str
    crs: CRS
    names: tuple[str, ...]
    x: Array
    y: Array
    z: Array
    codes: tuple[str | None, ...]
    height_unit: str | None = None
    control: frozenset[str] = frozenset()

    def __len__(self) -> int:
        return len(self.names)


def survey_shots(points: SurveyPointFile, height_override: str | None) -> CheckShots:
    """A survey point file as a set of checkpoints (all of them test the surfaces)."""
    return CheckShots(str(points.path), points.kind, points.crs, points.names, points.e, points.n, points.z,
                      points.codes, height_override)


def gcp_shots(gcp_list: GcpList, source: str, roles: dict[str, str], in_sample: bool,
              height_override: str | None) -> CheckShots:
    """The GCPs of a gcp_list.txt, each at its first observation's survey position, with their roles."""
    groups = grouped(gcp_list)
    names = tuple(sorted(groups))
    firsts = [groups[name][0] for name in names]
    control = frozenset(name for name in names if in_sample or roles.get(name) != CHECKPOINT)
    return CheckShots(source, GCP_LIST, gcp_list.crs, names, np.array([o.x for o in firsts], dtype=np.float64),
                      np.array([o.y for o in firsts], dtype=np.float64),
                      np.array([o.z for o in firsts], dtype=np.float64), (None,) * len(names), height_override,
                      control)


def control_names(sets: Sequence[CheckShots]) -> frozenset[str]:
    """Every control point's name: a survey point with one of these names is control too (SPEC)."""
    return frozenset().union(*(s.control for s in sets)) if sets else frozenset()


def check_names(sets: Sequence[CheckShots], excluded: frozenset[str]) -> None:
    """Bad input: a name twice within a survey point file's set (files are checked on reading), or an unknown
    ``--exclude`` name."""
    known = {name for s in sets for name in s.names}
    unknown = sorted(excluded - known)
    if unknown:
        raise BadInputError(f"--exclude {unknown[0]}: no checkpoint file holds a point of that name")


def in_enu(shots: CheckShots, frame: LocalFrame) -> Array:
    """(m, 3) ENU metres with ellipsoidal heights: a compound-CRS height is geoid-converted (SPEC)."""
    lat, lon, h, _ = survey_to_wgs84(shots.crs, shots.x, shots.y, shots.z, shots.height_unit,
                                     f"--checkpoints {shots.source}")
    return frame.enu(lat, lon, h)


def horizontal_part(crs: CRS) -> CRS:
    """The horizontal CRS of a compound one (the CRS itself otherwise)."""
    return crs.sub_crs_list[0] if crs.is_compound and crs.sub_crs_list else crs


def product_height_unit(crs: CRS) -> float:
    """Metres per unit of a product's heights: its vertical axis, else a projected CRS's horizontal unit (as LAS
    stores them), else metres."""
    vertical = vertical_axis(crs)
    if vertical is not None:
        return float(vertical[0])
    axes = crs.axis_info
    return float(axes[0].unit_conversion_factor) if crs.is_projected and axes else 1.0


def require_pair_grids(source: CRS, target: CRS, what: str) -> None:
    """Bad input when the best transformation between two vertical datums needs a grid pyproj lacks (named)."""
    available, missing = missing_grids(source, target)
    if not available:
        raise BadInputError(f"{what}: heights from {source.name} to {target.name} need the grid "
                            f"{', '.join(missing) or '(unnamed)'}, which pyproj does not have (install it with "
                            "projsync)")


def in_crs(shots: CheckShots, target: CRS) -> tuple[Array, str | None]:
    """(m, 3) x, y in ``target``'s units and z in its height unit, and the note when heights are as given.

    Where both sides state a vertical datum, the heights are transformed with pyproj; where
    either is 2D, only x and y are, and the heights are the checkpoints' own, converted to
    the product's height unit.
    """
    from pyproj import Transformer
    from pyproj.exceptions import ProjError

    what = f"--checkpoints {shots.source}"
    factor, _ = height_unit(shots.crs, shots.height_unit)
    both = has_vertical_datum(shots.crs) and has_vertical_datum(target)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if both:
                require_pair_grids(shots.crs, target, what)
                vertical = vertical_axis(shots.crs)
                z = shots.z * factor / (vertical[0] if vertical else 1.0)
                transformer = Transformer.from_crs(shots.crs, target, always_xy=True)
                x, y, zt = transformer.transform(shots.x, shots.y, z, errcheck=True)
                note = None
            else:
                transformer = Transformer.from_crs(horizontal_part(shots.crs), horizontal_part(target), always_xy=True)
                x, y = transformer.transform(shots.x, shots.y, errcheck=True)
                zt = shots.z * factor / product_height_unit(target)
                side = "the checkpoints' CRS" if not has_vertical_datum(shots.crs) else "the product's CRS"
                note = AS_GIVEN_NOTE.format(side=side)
    except ProjError as exc:
        raise BadInputError(f"{what}: cannot transform into {target.name}: {exc}") from None
    out = np.column_stack([np.atleast_1d(x), np.atleast_1d(y), np.atleast_1d(zt)]).astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise BadInputError(f"{what}: some points are not positions in {shots.crs.name} (a wrong CRS, or swapped "
                            "columns?)")
    return out, note


def distance_to_extent(xy: Array, extent: tuple[float, float, float, float]) -> Array:
    """Each point's horizontal distance to a box (0 inside), in the box's units."""
    xmin, ymin, xmax, ymax = extent
    dx = np.maximum(np.maximum(xmin - xy[:, 0], xy[:, 0] - xmax), 0.0)
    dy = np.maximum(np.maximum(ymin - xy[:, 1], xy[:, 1] - ymax), 0.0)
    return np.hypot(dx, dy)


def require_near(shots: CheckShots, distances_m: Sequence[Array]) -> None:
    """Bad input when no point of a survey point file lies within 10 km of the cameras or of any product.

    ``distances_m`` holds each point's distance in metres to each of them (the median
    camera, each product's extent). A wrong point order puts every point far away.
    """
    if not distances_m or not len(shots):
        return
    nearest = float(np.min([np.min(d) for d in distances_m if len(d)]))
    if not nearest <= MAX_DISTANCE_M:
        raise BadInputError(f"--checkpoints {shots.source}: no point lies within 10 km of the cameras or of any "
                            f"product (the nearest is {nearest / 1000:,.0f} km away): a wrong --point-order "
                            "(headerless files are PNEZD: point, northing, easting, elevation, description), a "
                            "wrong CRS or a wrong zone?")
