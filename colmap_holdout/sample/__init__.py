"""The sample workspace that ships inside the package.

Built from the brighton_beach capture (18 DJI Phantom 3 images, BSD-2, Copyright (c)
2017 Piero Toffanin; see ``brighton_beach/LICENSE``) by ``scripts/build_sample.py``.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def sample_workspace() -> Path:
    """The folder of the bundled sample workspace (treat it as read-only)."""
    return Path(str(files("colmap_holdout.sample").joinpath("brighton_beach")))
