"""The options of the elevation test that ``align``, ``check`` and ``elevation`` share (SPEC "Elevation")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from colmap_holdout.accuracy.elevation.states import (
    DEFAULT_MAX_EDGE_M,
    DEFAULT_MAX_SLOPE_PERCENT,
    DEFAULT_POINT_RADIUS_M,
    ElevationSettings,
)

#: ``--product-crs model``: a PLY in the delivery's model frame (through the 3D points' transform).
MODEL_FRAME = "model"


@dataclass(frozen=True)
class ElevationOptions:
    """How the checkpoints are read and the surfaces tested; ``vertical_tolerance_m`` None: the caller's tolerance."""

    point_order: str | None = None
    checkpoint_crs: str | None = None
    products: tuple[Path, ...] = ()
    product_crs: str | None = None
    #: ``--no-products``: the delivery's products are not looked for, nor tested (and the output says so).
    no_products: bool = False
    excluded: tuple[str, ...] = ()
    vegetated_codes: tuple[str, ...] = ()
    point_radius_m: float = DEFAULT_POINT_RADIUS_M
    max_edge_m: float = DEFAULT_MAX_EDGE_M
    max_slope_percent: float = DEFAULT_MAX_SLOPE_PERCENT
    vertical_tolerance_m: float | None = None
    #: ``--vertical-tolerance Ngsd``: N times gsd_median_m (``check`` only; resolved once the GSD is known).
    vertical_tolerance_gsd: float | None = None

    def is_default(self) -> bool:
        """Nothing given (the JSON ``parameters`` then leave the block out, as older outputs do)."""
        return self == ElevationOptions()

    def settings(self, tolerance_m: float, checkpoint_accuracy: tuple[float, float] | None) -> ElevationSettings:
        """The per-surface settings at a resolved vertical tolerance."""
        return ElevationSettings(vertical_tolerance_m=tolerance_m, max_slope_percent=self.max_slope_percent,
                                 point_radius_m=self.point_radius_m, max_edge_m=self.max_edge_m,
                                 checkpoint_vertical_m=checkpoint_accuracy[1] if checkpoint_accuracy else None,
                                 vegetated_codes=frozenset(self.vegetated_codes), excluded=frozenset(self.excluded))

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON ``parameters`` (paths as strings, tuples as lists)."""
        return {"point_order": self.point_order, "checkpoint_crs": self.checkpoint_crs,
                "products": [str(p) for p in self.products], "product_crs": self.product_crs,
                "no_products": self.no_products, "exclude": list(self.excluded),
                "vegetated_codes": list(self.vegetated_codes), "point_radius_m": self.point_radius_m,
                "max_edge_m": self.max_edge_m, "max_slope_percent": self.max_slope_percent,
                "vertical_tolerance_m": self.vertical_tolerance_m,
                "vertical_tolerance_gsd": self.vertical_tolerance_gsd}
