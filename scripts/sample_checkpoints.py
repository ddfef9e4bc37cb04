#!/usr/bin/env python3
"""Write synthetic GCP checkpoints on the bundled sample as an OpenDroneMap ``gcp_list.txt``.

The checkpoints are the ones the tests use (``tests/georeferenced.py``): 3D points of the
sample's model seen by at least three images, with exact pixel projections, surveyed where
align's GNSS similarity puts them (UTM 15N, ellipsoidal heights) plus seeded Gaussian noise
of 3 cm (E, N) and 5 cm (U). They exercise ``--gcps`` on the sample; they are not a survey.

``--without-gnss DIR`` also writes a copy of the sample with its pose priors deleted (no
camera GNSS at all), and ``--utm-delivery DIR`` the sample georeferenced in UTM 15N the way
COLMAP's ``model_aligner`` does it, without its database (checked with ``--model-frame
EPSG:32615``): the deliveries of the checkpoint acceptance test. ``--unnamed`` writes the
lines without GCP names, as a ``--checkpoints FILE`` beside another GCP file needs.

    python scripts/sample_checkpoints.py gcp_list.txt --count 25 --seed 3
    python scripts/sample_checkpoints.py gcp_list.txt --without-gnss sample_nognss --utm-delivery delivery_utm
    python scripts/sample_checkpoints.py checkpoints.txt --count 5 --seed 4 --unnamed
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from georeferenced import SIGMA, UTM, read_sample, utm_delivery, without_gnss, write_checkpoints  # noqa: E402


def main() -> None:
    """Parse the arguments, write the file (and the copies asked for) and say what they hold."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, help="the gcp_list.txt to write (replaced if present)")
    parser.add_argument("--count", type=int, default=25, help="number of checkpoints (default 25)")
    parser.add_argument("--seed", type=int, default=3, help="seed of the survey noise (default 3)")
    parser.add_argument("--unnamed", action="store_true",
                        help="write no GCP names (a --checkpoints FILE then names them chk1, chk2, ...)")
    parser.add_argument("--without-gnss", type=Path, metavar="DIR",
                        help="also write a copy of the sample with its pose priors deleted (must not exist)")
    parser.add_argument("--utm-delivery", type=Path, metavar="DIR",
                        help="also write the sample georeferenced in UTM 15N, without its database (must not exist)")
    args = parser.parse_args()
    for folder in (args.without_gnss, args.utm_delivery):
        if folder is not None and folder.exists():
            parser.error(f"{folder} exists")
    sample = read_sample()
    noise = write_checkpoints(args.output, sample, args.count, args.seed,
                              prefix=None if args.unnamed else "cp")
    rms = (noise ** 2).mean(axis=0) ** 0.5
    print(f"wrote {args.output}: {args.count} checkpoints in UTM 15N ({UTM}, ellipsoidal heights)")
    print(f"  survey noise sigma {SIGMA[0]:g}/{SIGMA[1]:g}/{SIGMA[2]:g} m (E/N/U), "
          f"drawn RMS {rms[0]:.3f}/{rms[1]:.3f}/{rms[2]:.3f} m")
    if args.without_gnss is not None:
        without_gnss(args.without_gnss)
        print(f"wrote {args.without_gnss}: the sample with its pose priors deleted (no camera GNSS)")
    if args.utm_delivery is not None:
        utm_delivery(args.utm_delivery, sample)
        print(f"wrote {args.utm_delivery}: the sample georeferenced in UTM 15N ({UTM}), without its database")


if __name__ == "__main__":
    main()
