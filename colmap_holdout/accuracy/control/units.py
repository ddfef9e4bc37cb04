"""GCP coordinates and units (SPEC "Survey control", "Coordinates and units"): to WGS84, heights in the right unit.

X and Y are easting-northing (longitude-latitude for a geographic CRS) whatever the CRS's
own axis order, as OpenDroneMap reads them. Heights are in the CRS's vertical unit: a
compound CRS states it (pyproj converts it, and applies the geoid); a projected CRS
without one has its heights in its horizontal unit (a State Plane file in feet has feet
heights); a geographic CRS has metres. ``--gcp-height-unit`` overrides. A vertical datum
whose geoid grid pyproj does not have is bad input naming the grid, never a silent
fallback to ellipsoidal heights.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.gnss.datum import missing_grids
from colmap_holdout.accuracy.gnss.frames import WGS84_3D, to_wgs84
from colmap_holdout.errors import BadInputError

if TYPE_CHECKING:
    from pyproj import CRS

Array = NDArray[np.float64]

#: ``--gcp-height-unit`` choices, in metres per unit.
HEIGHT_UNITS = {"m": 1.0, "ft": 0.3048, "us-ft": 1200.0 / 3937.0}


def unit_label(factor: float, name: str) -> str:
    """``m``, ``ft`` or ``us-ft`` for a unit of those sizes, else pyproj's name of it."""
    for label, size in HEIGHT_UNITS.items():
        if abs(factor - size) < 1e-12:
            return label
    return name


def vertical_axis(crs: CRS) -> tuple[float, str] | None:
    """The metres per unit and the name of the CRS's own height axis, or None when it has none."""
    axes = crs.axis_info
    if len(axes) >= 3:
        return axes[2].unit_conversion_factor, axes[2].unit_name
    return None


def has_vertical_datum(crs: CRS) -> bool:
    """A compound (or vertical) CRS: its heights need a vertical transformation, often a geoid grid."""
    return bool(crs.is_compound or crs.is_vertical or any(sub.is_vertical for sub in crs.sub_crs_list))


def require_grids(crs: CRS, what: str) -> None:
    """Bad input when the best transformation to WGS84 needs a grid pyproj does not have (named)."""
    available, missing = missing_grids(crs, WGS84_3D)
    if available:
        return
    raise BadInputError(f"{what}: the vertical datum of {crs.name} needs the grid {', '.join(missing) or '(unnamed)'}, "
                        "which pyproj does not have (install it with projsync, or give ellipsoidal heights); "
                        "there is no fallback to ellipsoidal heights")


def height_unit(crs: CRS, override: str | None) -> tuple[float, str]:
    """Metres per unit of the GCP heights and its label: the override, else the CRS's vertical or horizontal unit."""
    if override is not None:
        return HEIGHT_UNITS[override], override
    vertical = vertical_axis(crs)
    if vertical is not None:
        return vertical[0], unit_label(*vertical)
    if crs.is_projected:
        axis = crs.axis_info[0]
        return axis.unit_conversion_factor, unit_label(axis.unit_conversion_factor, axis.unit_name)
    return 1.0, "m"


def check_geographic(crs: CRS, x: Array, y: Array, what: str) -> None:
    """Longitude then latitude: a latitude beyond 90 or a longitude beyond 180 is bad input (swapped columns?)."""
    if not crs.is_geographic:
        return
    bad = np.flatnonzero((np.abs(y) > 90) | (np.abs(x) > 180))
    if bad.size:
        first = bad[0]  # Python floats: a message never shows numpy's repr (np.float64(...))
        raise BadInputError(f"{what}: {crs.name} coordinate ({float(x[first])!r}, {float(y[first])!r}) is out of "
                            "range: the columns must be longitude then latitude")


def survey_to_wgs84(crs: CRS, x: Array, y: Array, z: Array, override: str | None,
                    what: str) -> tuple[Array, Array, Array, str]:
    """(lat, lon, ellipsoidal h) of surveyed points, and the height unit used.

    With a vertical axis, z goes to pyproj in that axis's unit (converted from the override
    when there is one); without one, z is converted to metres here and passed through.
    """
    x, y, z = (np.asarray(v, dtype=np.float64) for v in (x, y, z))
    check_geographic(crs, x, y, what)
    factor, label = height_unit(crs, override)
    vertical = vertical_axis(crs)
    if has_vertical_datum(crs):
        require_grids(crs, what)
    heights = z * factor / vertical[0] if vertical is not None else z * factor
    try:
        lat, lon, h = to_wgs84(crs, x, y, heights)
    except BadInputError as exc:
        raise BadInputError(f"{what}: {exc}") from None
    if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon)) and np.all(np.isfinite(h))):
        raise BadInputError(f"{what}: some coordinates are not positions in {crs.name} (a wrong CRS or swapped "
                            "columns?)")
    return lat, lon, h, label
