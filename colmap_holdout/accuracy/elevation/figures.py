"""The NVA and VVA figures of one surface's dz (SPEC "Figures per surface"), in metres.

NVA over the measured non-vegetated checkpoints, VVA over the measured vegetated ones:
``n``, ``mean_m`` (the bias), ``std_m`` (ddof 1, null below 2 points), ``rmse_m`` (ASPRS
Edition 2's figure), ``nmad_m``, ``max_abs_m``, ``p95_abs_m`` (numpy's linear
percentile) and, for NVA only, ``nva_95_m = 1.96 x rmse_m``, the legacy (ASPRS 2014,
NSSDA) 95% figure. With the checkpoints' own vertical accuracy V,
``product_rmse_m = sqrt(rmse_m^2 + V^2)``. Every figure is null when n is 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from colmap_holdout.accuracy.points.surface import nmad
from colmap_holdout.accuracy.sim3 import rms
from colmap_holdout.accuracy.survey import NSSDA_V_FACTOR

Array = NDArray[np.float64]

#: The keys of an NVA block, in order (a VVA block has them without ``nva_95_m``).
NVA_KEYS = ("n", "mean_m", "std_m", "rmse_m", "nmad_m", "max_abs_m", "p95_abs_m", "nva_95_m", "product_rmse_m")


@dataclass(frozen=True)
class DzFigures:
    """The figures of one set of dz (NVA when ``legacy_95`` is true, VVA otherwise)."""

    n: int
    mean_m: float | None
    std_m: float | None
    rmse_m: float | None
    nmad_m: float | None
    max_abs_m: float | None
    p95_abs_m: float | None
    nva_95_m: float | None
    product_rmse_m: float | None
    legacy_95: bool = True

    @property
    def judged_rmse_m(self) -> float | None:
        """The RMSE a verdict is judged on: the product RMSE where the checkpoints' accuracy is given."""
        return self.product_rmse_m if self.product_rmse_m is not None else self.rmse_m

    def to_dict(self) -> dict[str, Any]:
        """SPEC's keys (``nva_95_m`` only for NVA)."""
        return {key: getattr(self, key) for key in NVA_KEYS if self.legacy_95 or key != "nva_95_m"}


def dz_figures(dz: Array, checkpoint_vertical_m: float | None = None, legacy_95: bool = True) -> DzFigures:
    """The figures of the measured dz (metres); ``legacy_95`` adds NVA's 1.96 x RMSE."""
    values = np.asarray(dz, dtype=np.float64).reshape(-1)
    n = len(values)
    if not n:
        return DzFigures(0, None, None, None, None, None, None, None, None, legacy_95)
    rmse = float(rms(values) or 0.0)  # rms is None only without values
    absolute = np.abs(values)
    return DzFigures(
        n=n, mean_m=float(values.mean()), std_m=float(values.std(ddof=1)) if n > 1 else None, rmse_m=rmse,
        nmad_m=nmad(values), max_abs_m=float(absolute.max()), p95_abs_m=float(np.percentile(absolute, 95)),
        nva_95_m=NSSDA_V_FACTOR * rmse if legacy_95 else None,
        product_rmse_m=math.hypot(rmse, checkpoint_vertical_m) if checkpoint_vertical_m is not None else None,
        legacy_95=legacy_95)
