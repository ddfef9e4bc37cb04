"""The optional readers (the ``surface`` extra: laspy with lazrs, rasterio, plyfile), imported when used."""

from __future__ import annotations

import importlib
from typing import Any

from colmap_holdout.errors import BadInputError
from colmap_holdout.meta import install_hint


def import_extra(module: str, what: str = "--reference-surface") -> Any:
    """laspy, rasterio or plyfile, or bad input naming the extra (``what`` names the option or the product)."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise BadInputError(f"{what} needs {module} (the 'surface' extra): {install_hint('surface')}") from None
