#!/usr/bin/env python3
"""Write synthetic GCP checkpoints on the bundled sample as an OpenDroneMap ``gcp_list.txt``.

The checkpoints are the ones the tests use (``tests/georeferenced.py``): 3D points of the
sample's model seen by at least three images, with exact pixel projections, surveyed where
align's GNSS similarity puts them (UTM 15N, ellipsoidal heights) plus seeded Gaussian noise
of 3 cm (E, N) and 5 cm (U). They exercise ``--gcps`` on the sample; they are not a survey.

    python scripts/sample_checkpoints.py gcp_list.txt --count 25 --seed 3
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from georeferenced import SIGMA, read_sample, write_checkpoints  # noqa: E402


def main() -> None:
    """Parse the arguments, write the file and say what it holds."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", type=Path, help="the gcp_list.txt to write (replaced if present)")
    parser.add_argument("--count", type=int, default=25, help="number of checkpoints (default 25)")
    parser.add_argument("--seed", type=int, default=3, help="seed of the survey noise (default 3)")
    args = parser.parse_args()
    noise = write_checkpoints(args.output, read_sample(), args.count, args.seed)
    rms = (noise ** 2).mean(axis=0) ** 0.5
    print(f"wrote {args.output}: {args.count} checkpoints in UTM 15N, survey noise sigma "
          f"{SIGMA[0]:g}/{SIGMA[1]:g}/{SIGMA[2]:g} m (E/N/U), drawn RMS {rms[0]:.3f}/{rms[1]:.3f}/{rms[2]:.3f} m")


if __name__ == "__main__":
    main()
