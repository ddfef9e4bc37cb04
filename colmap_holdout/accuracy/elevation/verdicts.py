"""The verdict of one surface and of the Products finding (SPEC "Verdicts").

A surface is judged on its NVA ``rmse_m`` (``product_rmse_m`` where the checkpoints'
accuracy is given) against the vertical tolerance: with 3 or more measured NVA points
it PASSes within and FAILs beyond; with 1 or 2 it FAILs beyond and is UNVERIFIED
within; with none, or with ``low_measured_share``, it is UNVERIFIED naming the count
(a FAIL beyond the tolerance stands: too few points never make a failure pass). The
Products finding FAILs if any product FAILs, else is UNVERIFIED if any is (or there is
none), else PASSes.
"""

from __future__ import annotations

from collections.abc import Iterable

from colmap_holdout.accuracy.elevation.figures import DzFigures

PASS = "PASS"
FAIL = "FAIL"
UNVERIFIED = "UNVERIFIED"
#: Measured NVA points a surface needs to PASS.
MIN_PASS_POINTS = 3


def surface_verdict(nva: DzFigures, tolerance_m: float, n_testing: int, low_measured_share: bool = False
                    ) -> tuple[str, str]:
    """(verdict, one-line reason) of a surface; ``n_testing`` counts the checkpoints that test it."""
    rmse = nva.judged_rmse_m
    if not nva.n or rmse is None:
        return UNVERIFIED, f"no measured NVA checkpoint (0 of {n_testing})"
    figure = "NVA product RMSE" if nva.product_rmse_m is not None else "NVA RMSE"
    measured = f"{nva.n} measured NVA point{'s' if nva.n != 1 else ''} of {n_testing}"
    if rmse > tolerance_m:
        return FAIL, f"{figure} {rmse:.3g} m beyond the vertical tolerance {tolerance_m:g} m ({measured})"
    within = f"{figure} {rmse:.3g} m within the vertical tolerance {tolerance_m:g} m"
    if nva.n < MIN_PASS_POINTS:
        return UNVERIFIED, f"{within}, but only {measured} ({MIN_PASS_POINTS} needed to pass)"
    if low_measured_share:
        return UNVERIFIED, f"{within}, but only {measured}: fewer than half the checkpoints in its extent"
    return PASS, f"{within} ({measured})"


def products_verdict(verdicts: Iterable[str]) -> str:
    """The Products finding: FAIL if any product FAILs, else UNVERIFIED if any is or none was given, else PASS."""
    found = list(verdicts)
    if FAIL in found:
        return FAIL
    if not found or any(verdict != PASS for verdict in found):
        return UNVERIFIED
    return PASS
