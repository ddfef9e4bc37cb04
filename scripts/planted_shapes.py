#!/usr/bin/env python3
"""Write the test suite's synthetic lawnmower flights with planted faults, for ``align`` and ``check`` by hand.

Each folder holds ``sparse/0`` (a synthetic pycolmap model whose camera centres are the
flight's positions through a known similarity) and ``gnss.csv`` (``name,lat,lon,alt,time``):

- ``delay``: the GNSS tags are the positions 0.5 s after each exposure (1 m noise per axis);
- ``dome``: the model's edge sits 3 m above its centre (0.2 m GNSS noise);
- ``drift``: the first 8 GNSS heights still converging (+40 m down to +1 m; 0.5 m noise).

The scenes are the ones ``tests/accuracy/test_shapes_align.py`` asserts on.

    python scripts/planted_shapes.py OUT
    colmap-holdout align OUT/delay --gnss OUT/delay/gnss.csv --gnss-accuracy 3
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent.parent / "tests"
sys.path[:0] = [str(TESTS), str(TESTS / "accuracy")]

from test_shapes import lawnmower, noise  # noqa: E402
from test_shapes_align import flown_workspace, write_timed_gnss  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path, help="folder to create (must not exist)")
    out = parser.parse_args().out
    flight = lawnmower()
    n = len(flight.names)
    dome = np.zeros_like(flight.enu)
    dome[:, 2] = 3.0 * flight.rho2
    drift = flight.enu + noise(n, 0.5, 7)
    drift[:8, 2] += [40.0, 32.0, 25.0, 19.0, 14.0, 10.0, 3.0, 1.0]
    scenes = {"delay": (flight.enu + 0.5 * flight.velocity + noise(n, 1.0, 3), None),
              "dome": (flight.enu + noise(n, 0.2, 5), dome), "drift": (drift, None)}
    for name, (gnss, offset) in scenes.items():
        folder = out / name
        names = flown_workspace(folder, flight, offset)
        write_timed_gnss(folder / "gnss.csv", names, gnss, flight.times)
        print(f"wrote {folder}")


if __name__ == "__main__":
    main()
