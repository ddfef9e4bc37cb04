"""The sample workspace that ships inside the package.

Built from the brighton_beach capture (18 DJI Phantom 3 images, BSD-2, Copyright (c)
2017 Piero Toffanin; see ``brighton_beach/LICENSE``) by ``scripts/build_sample.py``.
"""

from __future__ import annotations

from pathlib import Path


def sample_workspace() -> Path:
    """The folder of the bundled sample workspace (treat it as read-only).

    The package is installed as files (pycolmap reads the model from a path), so the folder
    is found beside this module; importlib.resources would add its zip support to every call.
    """
    return Path(__file__).parent / "brighton_beach"
