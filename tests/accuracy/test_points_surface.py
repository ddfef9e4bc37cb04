"""The nadir scene against a LAS of its true ground: the surface sees the depth error camera GNSS cannot.

The one-altitude nadir scene (``nadir_scene.py``) is delivered with a focal length 15% too
long, so its ground sits 7.5 m too low while its cameras fit their GNSS to centimetres.
A LAS point cloud of the true ground gives dz equal to the planted depth error, and
``check`` FAILs the 3D points on it; without the surface the 3D points are UNVERIFIED.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli
from nadir_scene import FRAME, build_nadir_scene
from pyproj import Transformer
from test_surface import SURFACE

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("points_surface")

UTM_30N = "EPSG:32630"  # the nadir scene's frame (50.82 N, 0.14 W) lies in UTM zone 30N


def true_ground_las(path: Path, height: float, half_width: float = 50.0, cell: float = 0.5) -> Path:
    """A LAS cloud of the flat true ground (ENU height ``height`` in the scene's frame), in UTM 30N."""
    ticks = np.arange(-half_width, half_width + cell / 2, cell)
    east, north = np.meshgrid(ticks, ticks)
    enu = np.column_stack([east.ravel(), north.ravel(), np.full(east.size, height)])
    lat, lon, h = FRAME.geodetic(enu)
    x, y = Transformer.from_crs("EPSG:4326", UTM_30N, always_xy=True).transform(lon, lat)
    return SURFACE.write_cloud(path, np.column_stack([x, y, h]), UTM_30N)


@pytest.fixture(scope="module")
def scene_and_ground(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, float]:
    folder = tmp_path_factory.mktemp("nadir_las")
    scene = build_nadir_scene(folder / "ws", (50.0,), 1.15)
    return scene.root, true_ground_las(folder / "ground.las", scene.ground_height_m), scene.planted_depth_error_m()


def test_a_las_of_the_true_ground_gives_the_planted_depth_error(scene_and_ground: tuple[Path, Path, float],
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    workspace, ground, planted = scene_and_ground
    run = run_cli(capsys, "align", workspace, "--gnss", workspace / "gnss.txt", "--reference-surface", ground,
                  "--json", "-", "-q")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert planted == pytest.approx(-7.5)
    assert s["surface_dz_median_m"] == pytest.approx(planted, rel=0.05)
    assert s["surface_n"] > 300 and s["surface_n_uncovered"] == 0  # every point of the model is over the cloud
    assert s["rmse_m"] < 0.1  # the cameras fit their GNSS: camera GNSS cannot see the 7.5 m
    assert s["surface_transform"]["accuracy_m"] == 0.0 and s["surface_transform"]["best_available"]  # WGS84 UTM


def test_check_fails_the_3d_points_against_the_surface(scene_and_ground: tuple[Path, Path, float],
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    workspace, ground, _ = scene_and_ground
    run = run_cli(capsys, "check", workspace, "--gnss", workspace / "gnss.txt", "--reference-surface", ground,
                  "--json", "-", "-q")
    findings = run.json()["summary"]["findings"]
    assert run.code == 1, run.stderr
    assert findings["external_accuracy"] == "PASS" and findings["points_3d"] == "FAIL"
    assert run.json()["summary"]["verdict"] == "FAIL"


def test_without_the_surface_the_3d_points_are_unverified(scene_and_ground: tuple[Path, Path, float],
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    workspace, _, _ = scene_and_ground
    run = run_cli(capsys, "check", workspace, "--gnss", workspace / "gnss.txt", "--json", "-", "-q")
    s = run.json()["summary"]
    assert run.code == 5, run.stderr
    assert s["findings"]["external_accuracy"] == "PASS" and s["findings"]["points_3d"] == "UNVERIFIED"
    assert s["depth_uncertainty_m"] > 7.5  # the images cannot exclude the planted error
