#!/usr/bin/env python3
"""Rebuild the bundled sample workspace from ../shared/data/brighton_beach.

    python scripts/build_sample.py [--data ../shared/data/brighton_beach]

Writes colmap_holdout/sample/brighton_beach/{database.db, sparse/0/*.bin, LICENSE,
README.md}. Features are extracted at 1600 px with at most 2048 SIFT features per
image to keep the package small; EXIF GPS lands in the database's pose_priors.
"""

from __future__ import annotations

import argparse
import shutil
import sqlite3
import tempfile
from pathlib import Path

from colmap_holdout.io.reconstruct import ReconstructionSettings, reconstruct_workspace

ROOT = Path(__file__).resolve().parent.parent
TARGET = ROOT / "colmap_holdout" / "sample" / "brighton_beach"
SETTINGS = ReconstructionSettings(max_image_size=1600, max_num_features=2048, single_camera=True, seed=0)

README = """# Sample workspace: brighton_beach

A COLMAP workspace built by `scripts/build_sample.py` with pycolmap from the 18
DJI Phantom 3 images of the brighton_beach capture (SIFT at 1600 px, 2048 features,
exhaustive matching, incremental mapping, seed 0). The images themselves are not
included; the database holds their features, matches, and EXIF GPS as pose priors.

Derived from images Copyright (c) 2017 Piero Toffanin, BSD 2-Clause (see LICENSE).
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data" / "brighton_beach")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch) / "ws"
        models = reconstruct_workspace(args.data / "images", work, SETTINGS)
        best = max(models, key=lambda k: models[k].num_reg_images())
        if best != 0:
            raise SystemExit(f"expected one model 0, got {sorted(models)}")
        connection = sqlite3.connect(work / "database.db")
        connection.execute("PRAGMA journal_mode=DELETE")  # one self-contained file, no -wal/-shm
        connection.execute("VACUUM")
        connection.close()
        if TARGET.exists():
            shutil.rmtree(TARGET)
        (TARGET / "sparse").mkdir(parents=True)
        shutil.copy2(work / "database.db", TARGET / "database.db")
        shutil.copytree(work / "sparse" / "0", TARGET / "sparse" / "0")
    (TARGET / "LICENSE").write_bytes((args.data / "LICENSE").read_bytes())
    (TARGET / "README.md").write_text(README)
    print(models[best].summary())


if __name__ == "__main__":
    main()
