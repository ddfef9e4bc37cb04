"""The real workspaces register every image (they underpin the other tests).

temple_ring is built here from its images with pycolmap; brighton_beach is the bundled sample,
built from its images by ``scripts/build_sample.py`` with the same pipeline.
"""

from pathlib import Path

import pycolmap


def test_brighton_registers_all_images(brighton_workspace: Path) -> None:
    reconstruction = pycolmap.Reconstruction(brighton_workspace / "sparse" / "0")
    assert reconstruction.num_reg_images() == 18


def test_temple_registers_all_images(temple_workspace: Path) -> None:
    reconstruction = pycolmap.Reconstruction(temple_workspace / "sparse" / "0")
    assert reconstruction.num_reg_images() == 19
