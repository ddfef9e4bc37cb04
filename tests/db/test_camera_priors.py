"""The database cameras' stored parameters and focal-prior flag (the focal drift's source)."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import pytest

from colmap_holdout.db.cameras import read_camera_priors
from colmap_holdout.errors import BadInputError
from colmap_holdout.sample import sample_workspace


def test_sample_camera_has_the_exif_prior() -> None:
    priors = read_camera_priors(sample_workspace() / "database.db")
    assert list(priors) == [1]
    prior = priors[1]
    assert prior.prior_focal_length and prior.model_id == 2  # SIMPLE_RADIAL
    assert prior.params == pytest.approx((2121.28030398, 2000.0, 1125.0, 0.0))


def test_corrupt_params_blob_is_bad_input(tmp_path: Path) -> None:
    database = tmp_path / "database.db"
    shutil.copy(sample_workspace() / "database.db", database)
    with sqlite3.connect(database) as connection:
        connection.execute("UPDATE cameras SET params = ? WHERE camera_id = 1", (b"\x00" * 7,))
    connection.close()
    with pytest.raises(BadInputError, match="corrupt params blob of camera 1"):
        read_camera_priors(database)
