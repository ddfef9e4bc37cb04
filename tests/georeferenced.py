"""Georeferenced copies of the real bundled sample, and synthetic GCP checkpoints on it.

Copies are made the way COLMAP's ``model_aligner`` makes them: a Sim3 from the model's
camera centres to the GNSS positions (ECEF, ENU at a known origin, or UTM) is fitted with
pycolmap, applied with ``Reconstruction.transform`` and written to a copy of the sample. The
GNSS positions are the sample's pose priors, as ``align`` reads them.

Checkpoints are 3D points of the sample's model, projected into the images that see them
(exact pixel observations), surveyed at the point mapped through align's GNSS similarity
into WGS84 and then UTM, plus seeded Gaussian noise of known sigma.
"""

from __future__ import annotations

import shutil
import sqlite3
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pycolmap
from pyproj import Transformer

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.gnss import LocalFrame, wgs84_to_ecef
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.reference import PosedImages
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

#: Duluth, MN: the sample's UTM zone.
UTM = "EPSG:32615"
#: Per-axis survey noise of the synthetic checkpoints (E, N, U metres): a good RTK survey.
SIGMA = np.array([0.03, 0.03, 0.05])


@dataclass(frozen=True)
class Sample:
    """The sample's GNSS positions (WGS84), camera centres by image name, and align's fit and frame."""

    names: list[str]
    lat: np.ndarray
    lon: np.ndarray
    h: np.ndarray
    centres: np.ndarray
    frame: LocalFrame
    similarity: Similarity

    @property
    def enu_origin(self) -> tuple[float, float, float]:
        """The first image's GNSS position: the origin the ENU copy is written in (as model_aligner takes it)."""
        return float(self.lat[0]), float(self.lon[0]), float(self.h[0])

    @property
    def enu_frame(self) -> str:
        """``--model-frame`` of the ENU copy."""
        return "enu:{!r},{!r},{!r}".format(*self.enu_origin)


def read_sample() -> Sample:
    """The sample as ``align`` sees it."""
    workspace = load_workspace(sample_workspace())
    result = align_workspace(workspace, AlignParameters(ReferenceOptions(depth_profile=False)))  # cameras only
    rows = {row["name"]: row for row in result.rows if row.get("lat") is not None}
    names = sorted(rows)
    s = result.summary
    similarity = Similarity(s["similarity"]["scale"], np.array(s["similarity"]["rotation"]),
                            np.array(s["similarity"]["translation"]))
    origin = s["enu_origin"]
    return Sample(names, *(np.array([rows[n][k] for n in names]) for k in ("lat", "lon", "h")),
                  PosedImages.of(workspace.reconstruction, names).centres,
                  LocalFrame(origin["lat"], origin["lon"], origin["h"]), similarity)


def georeferenced_copy(destination: Path, centres: np.ndarray, target: np.ndarray,
                       after: pycolmap.Sim3d | None = None) -> Path:
    """A copy of the sample whose model is Sim3(centres -> target) applied (then ``after``)."""
    shutil.copytree(sample_workspace(), destination)
    reconstruction = pycolmap.Reconstruction(str(destination / "sparse" / "0"))
    sim3 = pycolmap.estimate_sim3d(centres, target)
    assert sim3 is not None
    reconstruction.transform(sim3)
    if after is not None:
        reconstruction.transform(after)
    reconstruction.write_binary(str(destination / "sparse" / "0"))
    return destination


def east_in_ecef(lon: float) -> np.ndarray:
    """The unit vector pointing east at longitude ``lon``, in ECEF."""
    radians = np.radians(lon)
    return np.array([-np.sin(radians), np.cos(radians), 0.0])


def make_copies(sample: Sample, root: Path) -> dict[str, Path]:
    """ECEF, ENU (known origin), UTM, ECEF shifted 3 m east (at the scene), and ECEF scaled 1.5x."""
    ecef = wgs84_to_ecef(sample.lat, sample.lon, sample.h)
    east, north, _ = Transformer.from_crs("EPSG:4979", UTM, always_xy=True).transform(sample.lon, sample.lat,
                                                                                      sample.h)
    shift = pycolmap.Sim3d(1.0, pycolmap.Rotation3d(), 3.0 * east_in_ecef(sample.frame.lon0))
    scale = pycolmap.Sim3d(1.5, pycolmap.Rotation3d(), -0.5 * ecef.mean(axis=0))  # 1.5x about the centroid
    return {
        "ecef": georeferenced_copy(root / "ecef", sample.centres, ecef),
        "enu": georeferenced_copy(root / "enu", sample.centres,
                                  LocalFrame(*sample.enu_origin).enu(sample.lat, sample.lon, sample.h)),
        "utm": georeferenced_copy(root / "utm", sample.centres, np.column_stack([east, north, sample.h])),
        "shifted": georeferenced_copy(root / "shifted", sample.centres, ecef, shift),
        "scaled": georeferenced_copy(root / "scaled", sample.centres, ecef, scale),
    }


def checkpoints(count: int) -> list[tuple[np.ndarray, list[tuple[str, float, float]]]]:
    """``count`` model points seen by at least 3 images, spread over the model, with exact projections."""
    reconstruction = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    candidates = [reconstruction.point3D(i) for i in sorted(reconstruction.point3D_ids())]
    candidates = [p for p in candidates if p.track.length() >= 3]
    chosen = []
    for point in candidates[:: len(candidates) // count][:count]:
        xyz = np.asarray(point.xyz, dtype=np.float64)
        observations = []
        for element in point.track.elements[:6]:
            image = reconstruction.image(element.image_id)
            xy = image.project_point(xyz)
            assert xy is not None
            observations.append((image.name, float(xy[0]), float(xy[1])))
        chosen.append((xyz, observations))
    assert len(chosen) == count
    return chosen


def write_checkpoints(path: Path, sample: Sample, count: int, seed: int, sigma: np.ndarray | float = SIGMA,
                      crs: str = UTM, header: str = "WGS84 UTM 15N", height_factor: float = 1.0,
                      shift_enu: dict[int, np.ndarray] | None = None, prefix: str | None = "cp") -> np.ndarray:
    """An OpenDroneMap gcp_list.txt (default UTM 15N); returns the added noise (ENU metres), one row per GCP.

    ``crs`` and ``header`` give another CRS (its X Y in easting-northing order); heights are
    divided by ``height_factor`` (metres per unit of the file's heights). ``shift_enu``
    moves the survey of some points (index to ENU metres) beyond the noise. With ``prefix``
    None the lines carry no GCP name (the reader groups them by coordinates).
    """
    points = checkpoints(count)
    noise = np.random.default_rng(seed).normal(0.0, sigma, size=(count, 3))
    for index, shift in (shift_enu or {}).items():
        noise[index] += shift
    survey = sample.similarity.apply(np.array([xyz for xyz, _ in points])) + noise
    lat, lon, h = sample.frame.geodetic(survey)
    east, north, up = Transformer.from_crs("EPSG:4979", crs, always_xy=True).transform(lon, lat, h)
    lines = [header]
    for k, (_, observations) in enumerate(points):
        xyz = f"{float(east[k])!r} {float(north[k])!r} {float(up[k]) / height_factor!r}"
        label = f" {prefix}{k:02d}" if prefix is not None else ""
        lines += [f"{xyz} {px!r} {py!r} {name}{label}" for name, px, py in observations]
    path.write_text("\n".join(lines) + "\n")
    return noise


def without_gnss(destination: Path) -> Path:
    """A copy of the sample with its pose priors deleted (and, as the sample has none, no images folder)."""
    shutil.copytree(sample_workspace(), destination)
    with sqlite3.connect(destination / "database.db") as connection:
        connection.execute("DELETE FROM pose_priors")
    connection.close()
    return destination


def utm_delivery(destination: Path, sample: Sample) -> Path:
    """The sample georeferenced in UTM 15N (a Sim3 from its centres to its GNSS), without its database."""
    east, north, _ = Transformer.from_crs("EPSG:4979", UTM, always_xy=True).transform(sample.lon, sample.lat,
                                                                                      sample.h)
    copy = georeferenced_copy(destination, sample.centres, np.column_stack([east, north, sample.h]))
    (copy / "database.db").unlink()  # no database, no images: no camera GNSS at all
    return copy


def open_ground_points(sample: Sample, count: int, radius_m: float = 3.0, max_spread_m: float = 0.15,
                       min_neighbours: int = 20) -> np.ndarray:
    """``count`` of the sample's 3D points on open ground, in ENU metres (align's similarity), spread over the model.

    Open ground: at least ``min_neighbours`` points within ``radius_m`` horizontally whose
    heights spread (std) less than ``max_spread_m``: flat beach, not a wall, a car or a roof edge.
    """
    from scipy.spatial import cKDTree

    reconstruction = pycolmap.Reconstruction(str(sample_workspace() / "sparse" / "0"))
    ids = sorted(reconstruction.point3D_ids())
    enu = sample.similarity.apply(np.array([reconstruction.point3D(i).xyz for i in ids], dtype=np.float64))
    tree = cKDTree(enu[:, :2])
    flat = []
    for index, neighbours in enumerate(tree.query_ball_point(enu[:, :2], radius_m)):
        if len(neighbours) >= min_neighbours and float(np.std(enu[neighbours, 2])) < max_spread_m:
            flat.append(index)
    chosen = np.array(flat)[np.linspace(0, len(flat) - 1, count).round().astype(int)]
    assert len(set(chosen.tolist())) == count, "too few points on open ground"
    return enu[chosen]


def write_survey_points(path: Path, sample: Sample, count: int = 30, raise_m: float = 0.0, header: bool = True,
                        crs: str = UTM) -> np.ndarray:
    """A survey point file of coordinate-only checkpoints on the sample's open ground (UTM 15N, ellipsoidal
    heights ``raise_m`` above the points' own), and their ENU positions (before the raise).

    With ``header`` the file opens with its CRS line and a header row ``name,easting,northing,elevation,code``;
    without, it is headerless PNEZD (point, northing, easting, elevation, description) with no CRS line.
    """
    enu = open_ground_points(sample, count)
    lat, lon, h = sample.frame.geodetic(enu)
    east, north, up = Transformer.from_crs("EPSG:4979", crs, always_xy=True).transform(lon, lat, h + raise_m)
    lines = [crs, "name,easting,northing,elevation,code"] if header else []
    for k in range(count):
        e, n, z = (float(v[k]) for v in (east, north, up))
        lines.append(f"rtk{k:02d},{e!r},{n!r},{z!r},NVA" if header else f"rtk{k:02d},{n!r},{e!r},{z!r},NVA")
    path.write_text("\n".join(lines) + "\n")
    return enu
