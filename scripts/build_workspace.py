#!/usr/bin/env python3
"""Build a COLMAP workspace (database.db, sparse/N) from a folder of images with pycolmap.

SIFT features (EXIF GPS lands in the database's pose priors), exhaustive matching and
incremental mapping, seeded. The defaults are the test suite's temple_ring settings
(``TEMPLE_SETTINGS`` in ``tests/conftest.py``: 640 px, 4096 features, one camera, seed 0),
so a fresh clone builds the workspace the paper walkthrough sweeps:

    python scripts/build_workspace.py ../shared/data/temple_ring/images temple
"""

from __future__ import annotations

import argparse
from pathlib import Path

from colmap_holdout.io.reconstruct import ReconstructionSettings, reconstruct_workspace
from colmap_holdout.remap.mapping import colmap_log


def main() -> None:
    """Parse the arguments, build the workspace and say what it holds."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("images", type=Path, help="the folder of images")
    parser.add_argument("workspace", type=Path, help="the workspace to make (must not exist)")
    parser.add_argument("--max-image-size", type=int, default=640, help="feature extraction size (default 640)")
    parser.add_argument("--max-features", type=int, default=4096, help="SIFT features per image (default 4096)")
    parser.add_argument("--seed", type=int, default=0, help="seed of matching and mapping (default 0)")
    parser.add_argument("-v", "--verbose", action="store_true", help="show COLMAP's own log")
    args = parser.parse_args()
    if args.workspace.exists():
        parser.error(f"{args.workspace} exists")
    if not args.images.is_dir():
        parser.error(f"{args.images} is not a folder of images")
    settings = ReconstructionSettings(max_image_size=args.max_image_size, max_num_features=args.max_features,
                                      seed=args.seed)
    with colmap_log(args.verbose):
        models = reconstruct_workspace(args.images, args.workspace, settings)
    sizes = ", ".join(f"sparse/{k}: {model.num_reg_images()} images" for k, model in sorted(models.items()))
    print(f"wrote {args.workspace}: {len(models)} model(s) ({sizes or 'none'})")


if __name__ == "__main__":
    main()
