"""The sample's camera GNSS figures derived here, independently of the tool: the numbers its tests pin.

The GNSS positions are read straight from the database's pose priors (SQLite, read-only) or the
images' EXIF (PIL), taken to ECEF by the closed form of the WGS84 ellipsoid (no pyproj),
and fitted with ``pycolmap.estimate_sim3d`` (model centres to ECEF). A similarity fit's
residual norms do not depend on the Cartesian frame, so ECEF gives what the tool computes
in its local ENU frame, up to round-off: measured 3e-11 m for the pose priors' LSQ and CV
RMSE, 1e-10 m for EXIF's LSQ RMSE and 8e-10 m for its out-of-sample RMSE over two images.
Folds and the split are hashed here too: ``sha256(f"{seed}:{name}")`` rank order, fold
``rank mod 10``, the first ``round(0.1 n)`` held out.

With a 25 m inlier threshold (5 x the consumer class sigma of 5 m) and residuals under
1.2 m, every image of the sample is a consensus inlier in every fold, so the consensus fit
is the plain least-squares fit on the training images.
"""

from __future__ import annotations

import hashlib
import sqlite3
from pathlib import Path

import numpy as np
import pycolmap

#: WGS84: semi-major axis (m) and flattening.
WGS84_A, WGS84_F = 6378137.0, 1 / 298.257223563
#: Agreement (metres) of these derivations with the tool's figures: ECEF coordinates of 6.4e6 m carry
#: 6.4e6 x 2.2e-16 = 1.4e-9 m of round-off each; the differences measured are 3e-11 to 8e-10 m.
AGREEMENT_M = 1e-8


def ecef(lat_deg: float, lon_deg: float, height_m: float) -> np.ndarray:
    """WGS84 geodetic (degrees, ellipsoidal metres) to ECEF metres, by the ellipsoid's closed form."""
    e2 = WGS84_F * (2 - WGS84_F)
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = WGS84_A / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    return np.array([(n + height_m) * np.cos(lat) * np.cos(lon), (n + height_m) * np.cos(lat) * np.sin(lon),
                     (n * (1 - e2) + height_m) * np.sin(lat)])


def prior_positions(database: Path) -> dict[str, np.ndarray]:
    """Each image's pose-prior position (WGS84 in the sample) in ECEF, by image name.

    Read with SQLite in read-only mode (``pycolmap.Database.open`` would rewrite the file): the
    COLMAP 4 ``pose_priors`` table, a camera's prior (sensor type 0) holding its image id, the
    position as three little-endian doubles (latitude, longitude, ellipsoidal height).
    """
    connection = sqlite3.connect(f"{database.resolve().as_uri()}?mode=ro", uri=True)
    try:
        rows = connection.execute("SELECT images.name, pose_priors.position FROM pose_priors JOIN images ON "
                                  "pose_priors.corr_data_id = images.image_id WHERE corr_sensor_type = 0").fetchall()
    finally:
        connection.close()
    return {name: ecef(*np.frombuffer(blob, dtype="<f8")) for name, blob in rows}


def exif_positions(images: Path, names: list[str]) -> dict[str, np.ndarray]:
    """Each image's EXIF GPS position (PIL's GPS IFD: degrees, minutes, seconds; GPSAltitude) in ECEF."""
    from PIL import Image

    def degrees(dms: tuple[float, float, float], ref: str, negative: str) -> float:
        value = float(dms[0]) + float(dms[1]) / 60 + float(dms[2]) / 3600
        return -value if ref == negative else value

    positions = {}
    for name in names:
        with Image.open(images / name) as image:
            gps = image.getexif().get_ifd(0x8825)  # GPSInfo
        altitude = -float(gps[6]) if gps.get(5) in (1, b"\x01") else float(gps[6])
        positions[name] = ecef(degrees(gps[2], gps[1], "S"), degrees(gps[4], gps[3], "W"), altitude)
    return positions


def model_centres(model: Path) -> tuple[list[str], np.ndarray]:
    """The registered images' names (sorted) and camera centres."""
    reconstruction = pycolmap.Reconstruction(str(model))
    names = sorted(reconstruction.image(i).name for i in reconstruction.reg_image_ids())
    return names, np.array([reconstruction.find_image_with_name(n).projection_center() for n in names])


def residuals(train_src: np.ndarray, train_tgt: np.ndarray, src: np.ndarray, tgt: np.ndarray) -> np.ndarray:
    """Residual vectors of ``src`` against ``tgt`` under ``pycolmap.estimate_sim3d`` fitted on the training pairs."""
    sim = pycolmap.estimate_sim3d(train_src, train_tgt)
    assert sim is not None
    return sim.scale * src @ sim.rotation.matrix().T + sim.translation - tgt


def umeyama_residuals(train_src: np.ndarray, train_tgt: np.ndarray, src: np.ndarray, tgt: np.ndarray) -> np.ndarray:
    """The same with the least-squares similarity written out (Umeyama 1991), numpy's SVD only."""
    mu_s, mu_t = train_src.mean(axis=0), train_tgt.mean(axis=0)
    a, b = train_src - mu_s, train_tgt - mu_t
    u, d, vt = np.linalg.svd(b.T @ a / len(a))
    sign = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    rotation = u @ sign @ vt
    scale = float(np.trace(np.diag(d) @ sign) / np.mean(np.sum(a ** 2, axis=1)))
    return scale * (src - mu_s) @ rotation.T + mu_t - tgt


def rmse(vectors: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(vectors ** 2, axis=1))))


def hash_order(names: list[str], seed: int = 42) -> list[int]:
    """Indices of ``names`` sorted by ``sha256(f"{seed}:{name}")``."""
    return sorted(range(len(names)), key=lambda i: hashlib.sha256(f"{seed}:{names[i]}".encode()).hexdigest())


def lsq_rmse(centres: np.ndarray, gnss: np.ndarray) -> float:
    """The in-sample RMSE of the least-squares similarity over every image."""
    return rmse(residuals(centres, gnss, centres, gnss))


def cv_rmse(names: list[str], centres: np.ndarray, gnss: np.ndarray, seed: int = 42, folds: int = 10) -> float:
    """The K-fold cross-validation RMSE: each fold measured under the fit on the others."""
    fold = np.zeros(len(names), dtype=int)
    fold[hash_order(names, seed)] = np.arange(len(names)) % min(folds, len(names))
    vectors = np.empty_like(gnss)
    for k in range(min(folds, len(names))):
        test = fold == k
        vectors[test] = residuals(centres[~test], gnss[~test], centres[test], gnss[test])
    return rmse(vectors)


def oos_rmse(names: list[str], centres: np.ndarray, gnss: np.ndarray, seed: int = 42,
             fraction: float = 0.1) -> tuple[list[str], float]:
    """The split's held-out names and their RMSE under the fit on the retained images."""
    held = np.zeros(len(names), dtype=bool)
    held[hash_order(names, seed)[:max(1, round(fraction * len(names)))]] = True
    return ([n for n, h in zip(names, held, strict=True) if h],
            rmse(residuals(centres[~held], gnss[~held], centres[held], gnss[held])))
