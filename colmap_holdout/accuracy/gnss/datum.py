"""The datum transformation pyproj chooses for surveyed coordinates, and when it is too coarse (SPEC "Survey control").

pyproj takes NAD83 to WGS84 through "NAD83 to WGS 84 (1)", a zero shift with a stated
accuracy of 4 m; its better grid may be missing (``TransformerGroup.best_available``
false). :func:`inspect_transform` reads what pyproj does with a CRS near the surveyed
points: the operation it used, its stated accuracy (None when unknown, as a ballpark's
is) and any missing grid. :func:`coarse_warning` names it when its accuracy is above a
tenth of the tolerance, unknown, or not the best. GCPs, checkpoints, reference surfaces
and survey point files share it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from colmap_holdout.accuracy.gnss.frames import WGS84_3D

if TYPE_CHECKING:
    from pyproj import CRS

#: A transformation is coarse when its stated accuracy is above this share of the tolerance.
TOLERANCE_SHARE = 0.1
BALLPARK = "ballpark"


@dataclass(frozen=True)
class DatumTransform:
    """What pyproj does to take ``what``'s CRS to WGS84 (EPSG:4979) near its points."""

    what: str  # the input, e.g. "--gcps gcp_list.txt"
    crs: str  # the CRS's name
    transformation: str  # the datum step(s) pyproj used, e.g. "NAD83 to WGS 84 (1)"
    accuracy_m: float | None  # its stated accuracy; None when unknown (a ballpark)
    ballpark: bool
    best_available: bool
    missing_grids: tuple[str, ...]  # the grids of the better transformation pyproj does not have

    @property
    def exact(self) -> bool:
        """A zero-accuracy, best-available transformation (a projection, or WGS84 itself): nothing to say."""
        return self.accuracy_m == 0 and self.best_available

    def coarse_for(self, tolerance_m: float) -> bool:
        """Accuracy above a tenth of the tolerance, unknown, or a better transformation missing."""
        return self.accuracy_m is None or self.accuracy_m > TOLERANCE_SHARE * tolerance_m or not self.best_available

    def describe(self) -> str:
        """``--gcps gcp_list.txt: NAD83 / Michigan North (ft) goes to WGS84 through NAD83 to WGS 84 (1) (...)``."""
        accuracy = (f"stated accuracy {self.accuracy_m:g} m" if self.accuracy_m is not None
                    else "accuracy unknown" + (", a ballpark transformation" if self.ballpark else ""))
        text = f"{self.what}: {self.crs} goes to WGS84 through {self.transformation}, {accuracy}"
        if not self.best_available:
            grids = ", ".join(self.missing_grids) or "(unnamed)"
            text += (f"; the better transformation needs the grid {grids}, which pyproj does not have (install it "
                     "with projsync)")
        return text

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the grids as a list)."""
        return {**asdict(self), "missing_grids": list(self.missing_grids)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DatumTransform:
        """The inverse of :meth:`to_dict`."""
        return cls(**{**data, "missing_grids": tuple(data["missing_grids"])})


def missing_grids(source: CRS | str, target: CRS | str) -> tuple[bool, tuple[str, ...]]:
    """Whether pyproj's best transformation from ``source`` to ``target`` is available, and the grids it lacks."""
    from pyproj.transformer import TransformerGroup

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pyproj warns about a missing grid: the caller names it
        group = TransformerGroup(source, target, always_xy=True)
    if group.best_available:
        return True, ()
    return False, tuple(sorted({grid.short_name for operation in group.unavailable_operations[:1]
                                for grid in operation.grids if not grid.available}))


def operation_name(operation: Any) -> str:
    """The datum steps of a pyproj operation (its conversions left out), else its whole description."""
    steps = getattr(operation, "operations", None) or []
    names = [step.name for step in steps if step.type_name != "Conversion"]
    return " + ".join(names) or operation.description or operation.name


def inspect_transform(crs: CRS, what: str, lon: float, lat: float) -> DatumTransform:
    """The transformation pyproj uses from ``crs`` to WGS84 at (lon, lat), as ``to_wgs84`` runs it.

    The point goes from WGS84 into ``crs`` and back; the way back is the operation read
    (``get_last_used_operation``: pyproj may choose by position). ``best_available`` and the
    missing grids are those of the ``TransformerGroup``, as for a vertical datum.
    """
    from pyproj import Transformer
    from pyproj.exceptions import CRSError, ProjError
    from pyproj.transformer import TransformerGroup

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pyproj warns about a missing grid: the description says it
            group = TransformerGroup(crs, WGS84_3D, always_xy=True)
            forward = Transformer.from_crs(crs, WGS84_3D, always_xy=True)
            x, y, z = Transformer.from_crs(WGS84_3D, crs, always_xy=True).transform(lon, lat, 0.0)
            forward.transform(x, y, z)
    except (ProjError, CRSError):  # pyproj cannot say: an unknown accuracy, which warns (fail closed)
        return DatumTransform(what, crs.name, "a transformation pyproj cannot describe", None, False, True, ())
    try:
        operation: Any = forward.get_last_used_operation()
    except ProjError:  # no operation ran: read the transformer itself
        operation = forward
    name = operation_name(operation)
    ballpark = BALLPARK in f"{name} {operation.description}".lower()
    accuracy = float(operation.accuracy)
    missing = () if group.best_available else tuple(sorted(
        {grid.short_name for op in group.unavailable_operations[:1] for grid in op.grids if not grid.available}))
    return DatumTransform(what, crs.name, name, None if ballpark or not math.isfinite(accuracy) or accuracy < 0
                          else accuracy, ballpark, bool(group.best_available), missing)


def coarse_warning(transform: DatumTransform, tolerance_m: float, where: str) -> str | None:
    """The warning for a transformation too coarse for the tolerance (None when it is fine).

    ``where`` says where no fit absorbs a constant shift ("against the camera GNSS", "as delivered").
    """
    if not transform.coarse_for(tolerance_m):
        return None
    return f"{transform.describe()}; nothing absorbs a constant datum shift {where} (tolerance {tolerance_m:g} m)"
