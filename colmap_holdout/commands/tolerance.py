"""``--tolerance``: metres, or a multiple of the ground sampling distance (``3gsd``)."""

from __future__ import annotations

import math
import re
from typing import Any

import click

from colmap_holdout.delivery.tolerance import GsdMultiple

GSD_MULTIPLE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*gsd\s*$", re.IGNORECASE)


class Tolerance(click.ParamType):
    """A positive, finite number of metres, or ``N gsd`` (N times ``gsd_median_m``)."""

    name = "METRES|Ngsd"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float | GsdMultiple:
        """Metres as a float, ``3gsd`` as :class:`GsdMultiple`; anything else a one-line usage error."""
        if isinstance(value, (float, GsdMultiple)):
            return value
        text = str(value)
        match = GSD_MULTIPLE.match(text)
        try:
            number = float(match.group(1) if match else text)
        except ValueError:
            self.fail(f"not a number of metres or a GSD multiple such as 3gsd: {text!r}", param, ctx)
        if not (math.isfinite(number) and number > 0):
            self.fail(f"must be positive and finite (metres, or a GSD multiple such as 3gsd): {text!r}", param, ctx)
        return GsdMultiple(number) if match else number
