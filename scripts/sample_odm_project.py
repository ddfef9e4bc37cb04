#!/usr/bin/env python3
"""Write the bundled sample as an OpenDroneMap project, georeferenced as ODM delivers it.

The sample's model is fitted to its own GNSS positions (a Sim3, as COLMAP's ``model_aligner``
does) in ENU at its first GNSS position, and written as ODM writes a project: ``images/``
(empty placeholders), ``opensfm/reconstruction.topocentric.json``, ``reference_lla.json``,
``tracks.csv`` and ``exif/``. The writers are the tests' (``tests/georeferenced.py``,
``tests/io/opensfm_writer.py``). ``--shift-north`` moves ``reference_lla`` by that many
degrees of latitude: a georeferencing error that a fit would absorb.

    python scripts/sample_odm_project.py odm_project
    python scripts/sample_odm_project.py odm_shifted --shift-north 1e-4
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path[:0] = [str(TESTS), str(TESTS / "io")]

import pycolmap  # noqa: E402
from georeferenced import georeferenced_copy, read_sample  # noqa: E402
from opensfm_writer import write_odm_project  # noqa: E402

from colmap_holdout.accuracy.gnss import LocalFrame  # noqa: E402


def main() -> None:
    """Parse the arguments, write the project and say where its reference is."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("project", type=Path, help="the project folder to make (must not exist)")
    parser.add_argument("--shift-north", type=float, default=0.0, metavar="DEG",
                        help="move reference_lla this many degrees north (default 0)")
    args = parser.parse_args()
    if args.project.exists():
        parser.error(f"{args.project} exists")
    sample = read_sample()
    lat, lon, h = sample.enu_origin
    enu = LocalFrame(lat, lon, h).enu(sample.lat, sample.lon, sample.h)
    gnss = {name: (float(sample.lat[k]), float(sample.lon[k]), float(sample.h[k]))
            for k, name in enumerate(sample.names)}
    with tempfile.TemporaryDirectory() as scratch:
        copy = georeferenced_copy(Path(scratch) / "colmap", sample.centres, enu)
        reconstruction = pycolmap.Reconstruction(str(copy / "sparse" / "0"))
    write_odm_project(reconstruction, args.project, gnss, (lat + args.shift_north, lon, h))
    print(f"wrote {args.project}: {len(gnss)} shots in ENU at reference_lla")
    print(f"  {lat + args.shift_north!r}, {lon!r}, {h!r}")


if __name__ == "__main__":
    main()
