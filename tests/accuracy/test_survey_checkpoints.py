"""Survey statistics of synthetic GCP checkpoints on the real bundled sample (``align --gcps``).

Checkpoints are 3D points of the sample's model, projected into the images that see them
(exact pixel observations), and surveyed at the point mapped through align's GNSS
similarity into WGS84 and then UTM, plus seeded Gaussian noise of known sigma. A GCP's
error is the model position minus the survey, so it is minus the added noise: the survey
statistics must follow that noise exactly, and its sigma within sampling error.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from georeferenced import SIGMA, Sample, make_copies, read_sample, write_checkpoints
from helpers import run_cli

from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("survey_checkpoints")

CHECKPOINT_ACCURACY = (0.02, 0.03)


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


def align_summary(capsys: pytest.CaptureFixture[str], workspace: Path, *args: str | Path) -> dict[str, Any]:
    run = run_cli(capsys, "align", workspace, *args, "--no-depth-profile", "--json", "-")  # no depth figure read
    assert run.code == 0, run.stderr
    return dict(run.json()["summary"])


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values ** 2)))


@pytest.mark.parametrize(("count", "seed"), [(12, 1), (25, 2)])
def test_checkpoint_statistics_follow_the_survey_noise(sample: Sample, tmp_path: Path, count: int, seed: int,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    noise = write_checkpoints(tmp_path / "gcp_list.txt", sample, count, seed)
    s = align_summary(capsys, sample_workspace(), "--gcps", tmp_path / "gcp_list.txt", "--checkpoint-accuracy",
                      ",".join(map(str, CHECKPOINT_ACCURACY)))
    assert s["n_gcps_triangulated"] == count
    rows = sorted(s["gcp_points"], key=lambda row: row["gcp"])
    errors = np.array([row["error_enu_m"] for row in rows])
    assert np.allclose(errors, -noise, atol=2e-3)  # exact projections: the error is the survey noise, negated
    survey = s["survey_gcp"]
    assert survey["n"] == count
    for axis, name in enumerate("enu"):
        assert survey[f"mean_{name}"] == pytest.approx(-noise[:, axis].mean(), abs=1e-3)
        assert survey[f"std_{name}"] == pytest.approx(noise[:, axis].std(ddof=1), abs=1e-3)
        assert survey[f"rmse_{name}"] == pytest.approx(rms(noise[:, axis]), abs=1e-3)
        # the sample RMS of n Gaussian draws has a relative standard error of about 1/sqrt(2n)
        # (0.20 for 12, 0.14 for 25): three of them bound it at any seed but a 1-in-300 one
        assert abs(survey[f"rmse_{name}"] / SIGMA[axis] - 1) < 3 / math.sqrt(2 * count)
    assert survey["rmse_h"] == pytest.approx(math.hypot(survey["rmse_e"], survey["rmse_n"]), rel=1e-12)
    assert survey["rmse_3d"] == pytest.approx(s["gcp_rmse_m"], rel=1e-9)
    assert survey["nssda_v95"] == pytest.approx(1.96 * survey["rmse_v"], rel=1e-12)
    assert survey["product_rmse_h"] == pytest.approx(math.hypot(survey["rmse_h"], CHECKPOINT_ACCURACY[0]), rel=1e-12)
    assert survey["product_rmse_v"] == pytest.approx(math.hypot(survey["rmse_v"], CHECKPOINT_ACCURACY[1]), rel=1e-12)
    nssda = [w for w in survey["warnings"] if "below the NSSDA minimum of 20" in w]
    asprs = [w for w in survey["warnings"] if "below the ASPRS Edition 2 minimum of 30" in w]
    assert len(asprs) == 1 and len(nssda) == (1 if count < 20 else 0)
    assert f"{count} points" in asprs[0]


def test_checkpoints_as_delivered(sample: Sample, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    noise = write_checkpoints(tmp_path / "gcp_list.txt", sample, 25, 3)
    copies = make_copies(sample, tmp_path / "copies")
    gcps = ("--gcps", tmp_path / "gcp_list.txt", "--model-frame", "ecef")
    clean = align_summary(capsys, copies["ecef"], *gcps)
    assert clean["gcp_delivered_rmse_m"] == pytest.approx(clean["gcp_rmse_m"], abs=0.01)
    assert np.allclose(clean["gcp_delivered_bias_enu_m"], -noise.mean(axis=0), atol=0.01)
    assert clean["survey_gcp_delivered"]["n"] == 25
    assert clean["survey_gcp_delivered"]["product_rmse_h"] is None  # no --checkpoint-accuracy
    shifted = align_summary(capsys, copies["shifted"], *gcps, "--checkpoint-accuracy", "0.02,0.03")
    assert np.allclose(shifted["gcp_delivered_bias_enu_m"], np.array([3.0, 0, 0]) - noise.mean(axis=0), atol=0.01)
    assert shifted["gcp_rmse_m"] == pytest.approx(clean["gcp_rmse_m"], abs=1e-6)  # after the fit: unseen
    survey = shifted["survey_gcp_delivered"]
    assert survey["mean_e"] == pytest.approx(3.0, abs=0.05)
    assert survey["product_rmse_h"] == pytest.approx(math.hypot(survey["rmse_h"], 0.02), rel=1e-12)
    assert any("systematic offset" in w and "east" in w for w in survey["warnings"])
    for row in shifted["gcp_points"]:
        assert row["delivered_error_enu_m"][0] == pytest.approx(3.0 + row["error_enu_m"][0], abs=0.01)
    assert shifted["sample_of"]["gcp_delivered_rmse_m"] == "delivered"


def test_survey_tables_on_the_terminal(sample: Sample, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_checkpoints(tmp_path / "gcp_list.txt", sample, 12, 4)
    run = run_cli(capsys, "align", sample_workspace(), "--gcps", tmp_path / "gcp_list.txt", "--output",
                  tmp_path / "align.json")
    assert run.code == 0, run.stderr
    words = " ".join(run.stdout.split())  # rich wraps long lines at the terminal width
    for text in ("survey statistics: GCP checkpoints", "X / E error", "Y / N error", "Z / U error", "mean (bias) m",
                 "sigma m", "RMS m", "RMSE_H / RMSE_V / RMSE_3D", "NSSDA 95%", "CE90 / LE90 parametric",
                 "CE90 / LE90 empirical", "below the NSSDA minimum of 20"):
        assert text in words, text
