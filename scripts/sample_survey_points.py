#!/usr/bin/env python3
"""Write coordinate-only checkpoints on the bundled sample's open ground as a survey point file.

The checkpoints are the ones the elevation tests use (``tests/georeferenced.py``): 30 of the
sample's 3D points on open ground (at least 20 neighbours within 3 m whose heights spread
less than 15 cm), mapped through align's GNSS similarity into UTM 15N (EPSG:32615) with
ellipsoidal heights, named ``rtk00``, ``rtk01``, ... and coded ``NVA``. They carry no
survey noise and no image marks: RTK shots as a surveyor hands them over, but taken from
the model's own frame, so they exercise ``--checkpoints FILE`` on the sample; they are not
a survey of the beach.

The file is ``EPSG:32615`` on its first line, then the header
``name,easting,northing,elevation,code`` and one line per point. ``--raise M`` puts every
height M metres above the point's own; ``--headerless`` writes the lines in PNEZD order
(point, northing, easting, elevation, description) with no CRS line and no header, which
needs ``--checkpoint-crs EPSG:32615``. ``--products DIR`` also writes the sample's 3D points
as a delivery's products would hold them (``tests/elevation_products.py``), in UTM 15N with
ellipsoidal heights: ``cloud.laz`` (LAS 1.4, 1 mm scale, its CRS as WKT), ``cloud_f32.ply``
(float32 vertices and no CRS, as COLMAP's ``fused.ply``: give ``--product-crs EPSG:32615``)
and ``dsm.tif`` (a float32 GeoTIFF at 0.25 m, their linear interpolation, nodata outside).

    python scripts/sample_survey_points.py shots.csv
    python scripts/sample_survey_points.py raised.csv --raise 1
    python scripts/sample_survey_points.py shots.txt --headerless --count 20
    python scripts/sample_survey_points.py shots.csv --products products
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from elevation_products import DSM_CELL_M, sample_points_utm, write_dsm, write_laz, write_ply  # noqa: E402
from georeferenced import UTM, read_sample, write_survey_points  # noqa: E402

#: The product files ``--products DIR`` writes.
LAZ, PLY, DSM = "cloud.laz", "cloud_f32.ply", "dsm.tif"


def main() -> None:
    """Parse the arguments, write the file (and the products asked for) and say what they hold."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, help="the survey point file to write (replaced if present)")
    parser.add_argument("--count", type=int, default=30, help="number of checkpoints (default 30)")
    parser.add_argument("--raise", dest="raise_m", type=float, default=0.0, metavar="M",
                        help="put every height M metres above the point's own (default 0)")
    parser.add_argument("--headerless", action="store_true",
                        help="PNEZD lines with no CRS line and no header (then give --checkpoint-crs EPSG:32615)")
    parser.add_argument("--products", type=Path, metavar="DIR",
                        help=f"also write the sample's 3D points as {LAZ}, {PLY} and {DSM} in DIR (must not exist)")
    args = parser.parse_args()
    if args.count < 1:
        parser.error("--count must be at least 1")
    if args.products is not None and args.products.exists():
        parser.error(f"{args.products} exists")
    sample = read_sample()
    write_survey_points(args.output, sample, args.count, args.raise_m, header=not args.headerless)
    layout = (f"headerless PNEZD lines, no CRS line: give --checkpoint-crs {UTM}" if args.headerless
              else f"a CRS line ({UTM}) and a header row")
    raised = f", raised {args.raise_m:g} m" if args.raise_m else ""
    print(f"wrote {args.output}: {args.count} coordinate-only checkpoints on open ground in UTM 15N, ellipsoidal "
          f"heights{raised}; {layout}")
    if args.products is not None:
        points = sample_points_utm(sample)
        write_laz(args.products / LAZ, points)
        write_ply(args.products / PLY, points)
        write_dsm(args.products / DSM, points)
        print(f"wrote {args.products}: the sample's {len(points)} 3D points in UTM 15N as {LAZ}, {PLY} (float32, "
              f"no CRS) and {DSM} ({DSM_CELL_M:g} m cells)")


if __name__ == "__main__":
    main()
