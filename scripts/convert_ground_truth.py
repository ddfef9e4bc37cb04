#!/usr/bin/env python3
"""Convert ground-truth camera calibrations into a COLMAP text model (cameras.txt, images.txt, points3D.txt).

Formats:

- ``middlebury FILE_par.txt``: the Middlebury multi-view stereo format. The first line
  is the image count; each further line is ``name k11 k12 k13 k21 k22 k23 k31 k32 k33
  r11 .. r33 t1 t2 t3`` with the projection ``K [R | t]`` (world to camera). The file
  does not hold the image size: give ``--size WxH`` (Middlebury: 640x480) or ``--images
  DIR`` to read it from the images (then only the images present in DIR are converted).
- ``strecha DIR``: the Strecha/EPFL dense multi-view format, one ``<image>.camera`` file
  per image: K (3 rows), radial distortion (one row, ignored unless all zero: warned),
  R (3 rows, camera-to-world), the camera centre C in world (one row), then
  ``width height``. The projection is ``K R^T (X - C)``.

The output model has one PINHOLE camera per distinct (K, size); skew must be zero.
It holds poses only: points3D.txt is empty.

Examples:
  python scripts/convert_ground_truth.py middlebury templeR_par.txt gt/ --size 640x480
  python scripts/convert_ground_truth.py middlebury templeR_par.txt gt/ --images temple_ring/images
  python scripts/convert_ground_truth.py strecha fountain-P11/gt_dense_cameras gt/
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pycolmap
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class GroundTruthCamera:
    """One image's calibration: intrinsics, world-to-camera rotation and translation, size."""

    name: str
    k: np.ndarray
    r: np.ndarray
    t: np.ndarray
    width: int
    height: int


class ConversionError(ValueError):
    """The input is not in the expected format."""


def numbers(text: str, count: int, where: str) -> list[float]:
    """Exactly ``count`` floats from whitespace-separated text."""
    parts = text.split()
    if len(parts) != count:
        raise ConversionError(f"{where}: expected {count} numbers, got {len(parts)}")
    try:
        return [float(p) for p in parts]
    except ValueError:
        raise ConversionError(f"{where}: not a number in {text.strip()!r}") from None


def image_size(images: Path | None, name: str, size: tuple[int, int] | None) -> tuple[int, int]:
    """The size from ``--size``, or read from the image with pycolmap."""
    if size is not None:
        return size
    if images is None:
        raise ConversionError("the Middlebury format holds no image size: give --size WxH or --images DIR")
    bitmap = pycolmap.Bitmap.read(str(images / name), False)
    if bitmap is None:
        raise ConversionError(f"cannot read image {images / name}")
    return int(bitmap.width), int(bitmap.height)


def read_middlebury(path: Path, size: tuple[int, int] | None, images: Path | None) -> list[GroundTruthCamera]:
    """Cameras of a Middlebury ``*_par.txt`` file."""
    lines = [line for line in path.read_text().splitlines() if line.strip()]
    if not lines:
        raise ConversionError(f"{path} is empty")
    count = int(lines[0].split()[0])
    if len(lines) - 1 != count:
        raise ConversionError(f"{path}: header says {count} images, found {len(lines) - 1} lines")
    cameras = []
    for number, line in enumerate(lines[1:], start=2):
        name, _, rest = line.strip().partition(" ")
        values = numbers(rest, 21, f"{path.name} line {number}")
        if size is None and images is not None and not (images / name).is_file():
            continue
        width, height = image_size(images, name, size)
        cameras.append(GroundTruthCamera(name, np.reshape(values[:9], (3, 3)), np.reshape(values[9:18], (3, 3)),
                                         np.array(values[18:21]), width, height))
    return cameras


def read_strecha(folder: Path) -> list[GroundTruthCamera]:
    """Cameras of a folder of Strecha/EPFL ``*.camera`` files (the image name is the file name minus ``.camera``)."""
    files = sorted(folder.glob("*.camera"))
    if not files:
        raise ConversionError(f"no *.camera file in {folder}")
    cameras = []
    for path in files:
        rows = [line for line in path.read_text().splitlines() if line.strip()]
        if len(rows) != 9:
            raise ConversionError(f"{path.name}: expected 9 non-empty lines, got {len(rows)}")
        k = np.array([numbers(rows[i], 3, f"{path.name} line {i + 1}") for i in range(3)])
        distortion = numbers(rows[3], 3, f"{path.name} line 4")
        if any(distortion):
            print(f"warning: {path.name}: radial distortion {distortion} ignored (PINHOLE)", file=sys.stderr)
        r_cam_to_world = np.array([numbers(rows[4 + i], 3, f"{path.name} line {5 + i}") for i in range(3)])
        centre = np.array(numbers(rows[7], 3, f"{path.name} line 8"))
        width, height = (int(v) for v in numbers(rows[8], 2, f"{path.name} line 9"))
        r = r_cam_to_world.T
        cameras.append(GroundTruthCamera(path.name[: -len(".camera")], k, r, -r @ centre, width, height))
    return cameras


def write_colmap_text(cameras: list[GroundTruthCamera], output: Path) -> None:
    """cameras.txt, images.txt and an empty points3D.txt."""
    output.mkdir(parents=True, exist_ok=True)
    camera_ids: dict[tuple[float, ...], int] = {}
    camera_lines = ["# Camera list with one line of data per camera:", "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]"]
    image_lines = ["# Image list with two lines of data per image:",
                   "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME", "#   POINTS2D[] as (X, Y, POINT3D_ID)"]
    for image_id, camera in enumerate(sorted(cameras, key=lambda c: c.name), start=1):
        k = camera.k / camera.k[2, 2]
        if abs(k[0, 1]) > 1e-9 * abs(k[0, 0]) or abs(k[1, 0]) > 0 or abs(k[2, 0]) > 0 or abs(k[2, 1]) > 0:
            raise ConversionError(f"{camera.name}: K has skew or is not upper triangular; PINHOLE cannot hold it")
        fx, fy, cx, cy = (float(v) for v in (k[0, 0], k[1, 1], k[0, 2], k[1, 2]))
        key = (camera.width, camera.height, fx, fy, cx, cy)
        if key not in camera_ids:
            camera_ids[key] = len(camera_ids) + 1
            camera_lines.append(f"{camera_ids[key]} PINHOLE {camera.width} {camera.height} "
                                f"{fx!r} {fy!r} {cx!r} {cy!r}")
        if abs(np.linalg.det(camera.r) - 1.0) > 1e-3:
            raise ConversionError(f"{camera.name}: R is not a rotation (det {np.linalg.det(camera.r):.6f})")
        x, y, z, w = (float(v) for v in Rotation.from_matrix(camera.r).as_quat())
        tx, ty, tz = (float(v) for v in camera.t)
        image_lines.append(f"{image_id} {w!r} {x!r} {y!r} {z!r} {tx!r} {ty!r} {tz!r} {camera_ids[key]} {camera.name}")
        image_lines.append("")
    (output / "cameras.txt").write_text("\n".join(camera_lines) + "\n")
    (output / "images.txt").write_text("\n".join(image_lines) + "\n")
    (output / "points3D.txt").write_text("# 3D point list (empty: ground-truth poses only)\n")


def parse_size(text: str) -> tuple[int, int]:
    """``640x480`` to (640, 480)."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must look like 640x480, got {text!r}") from None
    return width, height


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit code (2 on bad input)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("format", choices=["middlebury", "strecha"])
    parser.add_argument("source", type=Path, help="the *_par.txt file, or the folder of *.camera files")
    parser.add_argument("output", type=Path, help="output folder for the COLMAP text model")
    parser.add_argument("--size", type=parse_size, help="image size WxH (Middlebury)")
    parser.add_argument("--images", type=Path, help="images folder to read sizes from (Middlebury)")
    args = parser.parse_args(argv)
    try:
        if args.format == "middlebury":
            cameras = read_middlebury(args.source, args.size, args.images)
        else:
            cameras = read_strecha(args.source)
        write_colmap_text(cameras, args.output)
        reconstruction = pycolmap.Reconstruction(str(args.output))
    except (ConversionError, OSError, ValueError) as exc:
        print(f"convert_ground_truth: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.output}: {reconstruction.num_reg_images()} posed images, "
          f"{reconstruction.num_cameras()} camera(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
