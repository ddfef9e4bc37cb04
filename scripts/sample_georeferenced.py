#!/usr/bin/env python3
"""Write the bundled sample georeferenced the way COLMAP's ``model_aligner`` does, and copies with planted errors.

A Sim3 from the sample's camera centres to their GNSS positions is fitted with pycolmap
and applied to a copy of the sample (``tests/georeferenced.py``, the copies the tests
check): ``ecef`` (model_aligner's default frame), ``enu`` (ENU at the first GNSS position),
``utm`` (UTM 15N), ``shifted`` (the ECEF copy moved 3 m east at the scene) and ``scaled``
(the ECEF copy scaled 1.5 times about its centroid). Check them with ``--model-frame``.

    python scripts/sample_georeferenced.py georef
    colmap-holdout align georef/shifted --model-frame ecef
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from georeferenced import make_copies, read_sample  # noqa: E402


def main() -> None:
    """Parse the arguments, write the copies and say which frame each is in."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the folder to make (must not exist)")
    args = parser.parse_args()
    if args.folder.exists():
        parser.error(f"{args.folder} exists")
    sample = read_sample()
    args.folder.mkdir(parents=True)
    copies = make_copies(sample, args.folder)
    frames = {"ecef": "ecef", "enu": "enu:LAT,LON,H of the first GNSS position", "utm": "EPSG:32615",
              "shifted": "ecef (moved 3 m east)", "scaled": "ecef (scaled 1.5x)"}
    for name, path in copies.items():
        print(f"wrote {path}: --model-frame {frames[name]}")
    print(f"  the first GNSS position: {sample.enu_frame}")


if __name__ == "__main__":
    main()
