"""``align --model-frame``: georeferenced copies of the real bundled sample, checked as delivered (no fit).

The copies (tests/georeferenced.py) are made the way COLMAP's ``model_aligner`` makes them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import DATA
from georeferenced import UTM, Sample, make_copies, read_sample
from helpers import assert_one_line_error, run_cli

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.cameras.delivered import parse_model_frame
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.workspace import load_workspace
from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("delivered")

#: Residuals of a model georeferenced by the least-squares fit equal the fitted ones (ECEF and
#: ENU are rigid motions of each other) up to float round-off; 1 cm is the contract.
MATCH_M = 0.01
#: UTM is conformal but not equidistant: its point scale factor here (about 0.99967, 100 km
#: from the central meridian) differs from the Sim3's single scale by under 1e-5 across the
#: 120 m scene, so a UTM delivery departs from the fitted shape by well under 5 cm.
UTM_MATCH_M = 0.05


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


@pytest.fixture(scope="module")
def copies(sample: Sample, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return make_copies(sample, tmp_path_factory.mktemp("delivered"))


def align_json(capsys: pytest.CaptureFixture[str], workspace: Path, *args: str) -> dict[str, Any]:
    run = run_cli(capsys, "align", workspace, *args, "--no-depth-profile", "--json", "-")  # no profile needed
    assert run.code == 0, run.stderr
    return run.json()


@pytest.mark.parametrize(("copy", "frame", "tolerance"), [
    ("ecef", lambda s: "ecef", MATCH_M), ("enu", lambda s: s.enu_frame, MATCH_M), ("utm", lambda s: UTM, UTM_MATCH_M)])
def test_delivered_residuals_match_the_fitted_ones(copies: dict[str, Path], sample: Sample, copy: str,
                                                   frame: Callable[[Sample], str], tolerance: float,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    document = align_json(capsys, copies[copy], "--model-frame", frame(sample))
    s = document["summary"]
    assert s["delivered_frame"] == parse_model_frame(frame(sample)).label
    assert s["n_delivered"] == len(sample.names) == 18
    for row in document["images"]:
        # residual_full_fit_m: the least-squares fit on every image, the one the copy was georeferenced with
        assert row["delivered_residual_m"] == pytest.approx(row["residual_full_fit_m"], abs=tolerance), row["name"]
    assert s["delivered_rmse_m"] == pytest.approx(s["rmse_m"], abs=tolerance)
    assert s["delivered_rmse_h_m"] == pytest.approx(s["rmse_h_m"], abs=tolerance)
    assert s["delivered_rmse_v_m"] == pytest.approx(s["rmse_v_m"], abs=tolerance)
    assert np.allclose(s["delivered_bias_enu_m"], 0.0, atol=tolerance)  # a least-squares fit leaves no mean residual
    assert s["delivered_scale"] == pytest.approx(1.0, abs=1e-4)
    survey = s["survey_delivered"]
    assert survey["n"] == 18 and survey["rmse_3d"] == pytest.approx(s["delivered_rmse_m"], rel=1e-9)
    assert s["sample_of"]["delivered_rmse_m"] == "delivered" and s["sample_of"]["rmse_m"] == "in_sample"
    assert any("--model-frame" in note for note in document["notes"])


def test_a_3m_east_shift_shows_as_delivered_and_not_after_the_fit(copies: dict[str, Path],
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    clean = align_json(capsys, copies["ecef"], "--model-frame", "ecef")["summary"]
    shifted = align_json(capsys, copies["shifted"], "--model-frame", "ecef")["summary"]
    assert np.allclose(shifted["delivered_bias_enu_m"], [3.0, 0.0, 0.0], atol=0.1)
    assert shifted["delivered_rmse_m"] == pytest.approx(np.hypot(3.0, clean["delivered_rmse_m"]), abs=0.05)
    for key in ("rmse_m", "oos_rmse_m", "robust_rmse_m"):  # the fitted shape cannot see the shift
        assert shifted[key] == pytest.approx(clean[key], abs=1e-6)
    survey = shifted["survey_delivered"]
    assert survey["mean_e"] == pytest.approx(3.0, abs=0.1)
    assert any("systematic offset of 3 m east" in w for w in survey["warnings"])
    assert not any("systematic" in w for w in clean["survey_delivered"]["warnings"])


def test_the_depth_profile_is_the_same_in_a_georeferenced_frame(copies: dict[str, Path]) -> None:
    """UTM and ECEF coordinates (10^5 to 10^7 m) refit as well as the local model: the same depth bound.

    Before the refits were centred, the UTM copy's bundle adjustments stopped at their iteration
    cap (a bound of 2.45 m instead of 6.02 m, too tight) and the ECEF copy's were unusable.
    """
    keys = ("depth_uncertainty_m", "depth_stiffness", "focal_tolerance", "depth_per_focal")
    local = align_workspace(load_workspace(sample_workspace()), AlignParameters(ReferenceOptions())).summary
    assert local["depth_uncertainty_m"] == pytest.approx(6.02, abs=0.01)
    for copy in ("utm", "ecef"):
        s = align_workspace(load_workspace(copies[copy]), AlignParameters(ReferenceOptions())).summary
        for key in keys:
            assert s[key] == pytest.approx(local[key], rel=1e-5), (copy, key, s[key], local[key])


@pytest.mark.parametrize(("copy", "frame", "message"), [
    ("sample", "ecef", "km from its GNSS position"),                  # never georeferenced
    ("enu", "enu:-33.9,151.2,20.0", "km from its GNSS position"),      # an origin on another continent
    ("ecef", UTM, "km from its GNSS position"),                        # a UTM code for an ECEF model
    ("enu", "ecef", "km from its GNSS position"),                      # ENU metres read as ECEF
    ("scaled", "ecef", "times as far as their GNSS positions"),        # the right place, 1.5x too big
])
def test_a_frame_that_does_not_fit_is_one_line(copies: dict[str, Path], copy: str, frame: str, message: str,
                                               tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    workspace = sample_workspace() if copy == "sample" else copies[copy]
    output = tmp_path / "align.json"
    run = run_cli(capsys, "align", workspace, "--model-frame", frame, "--output", output)
    assert_one_line_error(run)
    assert "does not fit the data" in run.stderr and message in run.stderr
    assert not output.exists()


@pytest.mark.parametrize(("option", "value", "message"), [
    ("--model-frame", "wgs84", "expected ecef, enu:LAT,LON,H or EPSG:CODE"),
    ("--model-frame", "enu:46.8,-92.0", "expected enu:LAT,LON,H"),
    ("--model-frame", "enu:north,-92.0,200", "expected enu:LAT,LON,H"),
    ("--model-frame", "enu:95,-92.0,200", "not a WGS84 position"),
    ("--model-frame", "EPSG:999999", "unknown coordinate reference system"),
    ("--model-frame", "EPSG:4326", "not projected or geocentric"),
    ("--model-frame", "EPSG:2236", "not metres"),
    ("--checkpoint-accuracy", "0.02", "expected H,V"),
    ("--checkpoint-accuracy", "0.02,0.03,0.04", "expected H,V"),
    ("--checkpoint-accuracy", "a,b", "expected H,V"),
    ("--checkpoint-accuracy", "-0.02,0.03", "non-negative"),
    ("--checkpoint-accuracy", "nan,0.03", "non-negative"),
])
@pytest.mark.parametrize("command", ["align", "check", "report"])
def test_bad_option_values_are_one_line(command: str, option: str, value: str, message: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    output = tmp_path / "out"
    run = run_cli(capsys, command, sample_workspace(), option, value, "--output", output)
    assert_one_line_error(run)
    assert message in run.stderr
    assert not output.exists()


def test_parse_model_frame_normalises() -> None:
    assert parse_model_frame(" ECEF ").label == "ecef"
    assert parse_model_frame("epsg:32615").label == "EPSG:32615"
    assert parse_model_frame("EPSG:4978").label == "EPSG:4978"
    frame = parse_model_frame("enu:46.8426,-91.9946,198.3")
    assert frame.origin == (46.8426, -91.9946, 198.3) and frame.label == "enu:46.8426,-91.9946,198.3"
    with pytest.raises(BadInputError, match="expected"):
        parse_model_frame("utm")


def test_model_frame_needs_gnss(temple_workspace: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "align", temple_workspace, "--reference", DATA / "temple_ring" / "ground_truth" /
                  "colmap_text", "--model-frame", "ecef", "--json", "-")
    assert_one_line_error(run)
    assert "--model-frame needs GNSS" in run.stderr
