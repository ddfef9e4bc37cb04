"""``check``: the three findings and the overall verdict, on the sample and on synthetic scenes."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pycolmap
import pytest
from helpers import rotate_stored_pose, run_cli
from independent_fit import (
    AGREEMENT_M,
    cv_rmse,
    lsq_rmse,
    model_centres,
    oos_rmse,
    prior_positions,
    rmse,
    umeyama_residuals,
)
from tolerance import assert_same_data

from colmap_holdout import CAVEAT
from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.check import CheckParameters, check_workspace
from colmap_holdout.delivery.findings.finding import FAIL, PASS, UNVERIFIED, WARNING, Finding, overall_verdict
from colmap_holdout.holdout.geometry import camera_centre
from colmap_holdout.holdout.split import choose_holdout
from colmap_holdout.io.workspace import load_workspace, registered_names
from colmap_holdout.sample import sample_workspace

# The sample's kept figures come out of align's Sim3 fits (LAPACK SVD, last bits per CPU): compare them
# through tests/tolerance.py (assert_same_data), never exactly. test_the_kept_sample_figures_are_derived derives
# each one independently (tests/independent_fit.py: the pose priors in ECEF, pycolmap.estimate_sim3d, hashed folds).
#: The sample's out-of-sample RMSE over the split's 2 held-out images.
SAMPLE_OOS_RMSE_M = 0.5480519940529013
#: The sample's cross-validation RMSE over its 18 images (10 folds, seed 42): the figure check judges.
SAMPLE_CV_RMSE_M = 0.49265475249482116
#: The sample's least-squares RMSE over its 18 images (align's rmse_m; no outlier, so also the consensus RMSE).
SAMPLE_LSQ_RMSE_M = 0.43537489543844893


def copy_sample(destination: Path) -> Path:
    """A writable copy of the bundled sample (database and model)."""
    destination.mkdir(parents=True)
    source = sample_workspace()
    shutil.copy2(source / "database.db", destination / "database.db")
    shutil.copytree(source / "sparse", destination / "sparse")
    return destination


def edit_model(root: Path, edit: Callable[[pycolmap.Reconstruction], None], index: int = 0) -> None:
    """Read sparse/<index>, change it, write it back."""
    folder = root / "sparse" / str(index)
    reconstruction = pycolmap.Reconstruction(str(folder))
    edit(reconstruction)
    reconstruction.write_binary(str(folder))


def deregister(reconstruction: pycolmap.Reconstruction, names: list[str]) -> None:
    """Drop images from the model (their observations go with them)."""
    for name in names:
        image = reconstruction.find_image_with_name(name)
        for index, point2D in enumerate(image.points2D):
            if point2D.has_point3D():
                reconstruction.delete_observation(image.image_id, index)
        reconstruction.deregister_frame(image.frame_id)


def bent_gnss(root: Path, bend_m: float = 0.0) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The registered names, their camera centres, and their GNSS in ENU metres: a known similarity, plus a bend.

    The bend adds ``bend_m * (east / half-extent)^2`` metres of height: a smooth, coherent
    distortion that no internal check can see.
    """
    reconstruction = pycolmap.Reconstruction(str(root / "sparse" / "0"))
    names = registered_names(reconstruction)
    centres = np.array([camera_centre(reconstruction.find_image_with_name(n).cam_from_world()) for n in names])
    enu = 12.5 * centres + np.array([10.0, -20.0, 30.0])
    half = float(np.abs(enu[:, 0] - enu[:, 0].mean()).max())
    enu[:, 2] += bend_m * ((enu[:, 0] - enu[:, 0].mean()) / half) ** 2
    return names, centres, enu


def write_gnss_file(root: Path, bend_m: float = 0.0) -> Path:
    """The GNSS of :func:`bent_gnss` as a ``name lat lon h`` file (full float precision)."""
    names, _, enu = bent_gnss(root, bend_m)
    lat, lon, h = LocalFrame(46.84, -91.99, 200.0).geodetic(enu)
    path = root / "gnss.txt"
    lines = [f"{n} {float(la)!r} {float(lo)!r} {float(hh)!r}\n"
             for n, la, lo, hh in zip(names, lat, lon, h, strict=True)]
    path.write_text("".join(lines))
    return path


def test_the_kept_sample_figures_are_derived() -> None:
    """The pinned RMSEs, from the sample's pose priors and model alone, by an independent fit in ECEF."""
    names, centres = model_centres(sample_workspace() / "sparse" / "0")
    positions = prior_positions(sample_workspace() / "database.db")
    gnss = np.array([positions[name] for name in names])
    assert SAMPLE_LSQ_RMSE_M == pytest.approx(lsq_rmse(centres, gnss), abs=AGREEMENT_M)
    assert SAMPLE_CV_RMSE_M == pytest.approx(cv_rmse(names, centres, gnss, seed=42, folds=10), abs=AGREEMENT_M)
    held_out, oos = oos_rmse(names, centres, gnss, seed=42, fraction=0.1)
    assert held_out == ["DJI_0019.JPG", "DJI_0021.JPG"]
    assert SAMPLE_OOS_RMSE_M == pytest.approx(oos, abs=AGREEMENT_M)


def test_sample_passes_with_tolerance_stated_and_caveat(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """At 12 m the depth profile's +-6 m verifies the 3D points; at the default 1 m it cannot (tests/delivery/
    test_points_finding.py)."""
    monkeypatch.chdir(tmp_path)
    run = run_cli(capsys, "check", "--sample", "--tolerance", "12")
    assert run.code == 0, run.stderr
    assert "CHECK: PASS (tolerance 12 m)" in run.stdout
    assert "internally consistent" in run.stdout and "accurate" not in run.stdout.replace("accuracy", "")
    assert " ".join(CAVEAT.split()[:8]) in " ".join(run.stdout.split())
    document = json.loads((tmp_path / "holdout_check.json").read_text())
    s = document["summary"]
    assert s["verdict"] == PASS and s["findings"] == {"completeness": PASS, "internal_consistency": PASS,
                                                      "external_accuracy": PASS, "points_3d": PASS}
    assert s["tolerance_m"] == 12.0 and s["confidence"] == 1.0 and s["registration_rate"] == 1.0
    assert_same_data(s["oos_rmse_m"], SAMPLE_OOS_RMSE_M, "oos_rmse_m")
    assert document["align"]["summary"]["n_oos"] == 2 and len(document["score"]["views"]) == 2
    assert all(finding["caveat"] == CAVEAT for finding in document["findings"])
    assert document["caveat"] == CAVEAT
    default = run_cli(capsys, "check", "--sample", "--json", "-", "-q")
    assert default.code == 5 and "the default: set --tolerance" in " ".join(default.json()["findings"][2]["lines"])


def test_sample_beyond_a_tight_tolerance_fails(capsys: pytest.CaptureFixture[str]) -> None:
    """The judged figure is the CV RMSE over all 18 images (0.493 m), not the split's 2 images (0.548 m)."""
    run = run_cli(capsys, "check", "--sample", "--tolerance", "0.45", "--json", "-")
    assert run.code == 1
    s = run.json()["summary"]
    assert s["findings"]["external_accuracy"] == FAIL and s["findings"]["internal_consistency"] == PASS
    assert_same_data(s["cv_rmse_m"], SAMPLE_CV_RMSE_M, "cv_rmse_m")
    assert s["n_cv"] == 18
    external = run.json()["findings"][2]
    assert s["verdict"] == FAIL and "0.493 m > 0.45 m" in external["headline"]
    assert "cross-validation RMSE over 18 images" in external["headline"]
    assert external["evidence"]["judged"] == "cv_rmse_m"
    between = run_cli(capsys, "check", "--sample", "--tolerance", "0.5", "--json", "-")  # the split alone failed it
    assert between.code == 5 and between.json()["summary"]["oos_rmse_m"] > 0.5  # 3D points: UNVERIFIED
    assert between.json()["summary"]["findings"]["external_accuracy"] == PASS
    assert run.stderr.strip().splitlines()[-1].startswith("colmap-holdout: check: FAIL (")


def test_no_gnss_is_unverified_not_an_error(capsys: pytest.CaptureFixture[str],
                                            synthetic_workspace: Callable[..., Path]) -> None:
    root = synthetic_workspace(20, 400)
    run = run_cli(capsys, "check", root)
    assert run.code == 5, run.stderr
    document = json.loads((root / "holdout_check.json").read_text())
    assert document["summary"]["findings"] == {"completeness": PASS, "internal_consistency": PASS,
                                               "external_accuracy": UNVERIFIED, "points_3d": UNVERIFIED}
    assert document["summary"]["verdict"] == UNVERIFIED and document["align"] is None
    assert "only 0 of 20 registered images have a GNSS position" in document["findings"][2]["headline"]
    assert "CHECK: UNVERIFIED" in run.stdout


def test_split_delivery_fails_completeness(capsys: pytest.CaptureFixture[str],
                                           synthetic_workspace: Callable[..., Path]) -> None:
    """sparse/0 holds 14 images, sparse/1 the other 6: the delivery is fragmented."""
    root = synthetic_workspace(20, 400)
    shutil.copytree(root / "sparse" / "0", root / "sparse" / "1")
    names = registered_names(pycolmap.Reconstruction(str(root / "sparse" / "0")))
    edit_model(root, lambda r: deregister(r, names[14:]), 0)
    edit_model(root, lambda r: deregister(r, names[:14]), 1)
    run = run_cli(capsys, "check", root, "--json", "-")
    assert run.code == 1, run.stderr
    document = run.json()
    completeness = document["findings"][0]
    assert completeness["verdict"] == FAIL
    assert "split into 2 models (sparse/0: 14, sparse/1: 6 images)" in completeness["headline"]
    assert completeness["evidence"]["registration_rate"] == pytest.approx(0.7)
    assert completeness["evidence"]["scored_model_share"] == pytest.approx(0.7)
    assert document["summary"]["findings"]["internal_consistency"] == PASS  # consistent, yet incomplete
    assert document["summary"]["confidence"] == 1.0


def test_registration_rate_against_the_threshold(synthetic_workspace: Callable[..., Path]) -> None:
    root = synthetic_workspace(20, 400)
    names = registered_names(pycolmap.Reconstruction(str(root / "sparse" / "0")))
    edit_model(root, lambda r: deregister(r, names[:3]))  # 17 of 20 registered
    workspace = load_workspace(root)
    strict = check_workspace(workspace, CheckParameters())
    assert strict.rows[0]["verdict"] == FAIL and strict.summary["registration_rate"] == pytest.approx(0.85)
    assert "0.850 is below --min-registration 0.95" in strict.rows[0]["headline"]
    lenient = check_workspace(workspace, CheckParameters(min_registration=0.8))
    assert lenient.rows[0]["verdict"] == PASS and lenient.summary["verdict"] == UNVERIFIED


def test_coherent_bend_fails_externally_while_internally_perfect(capsys: pytest.CaptureFixture[str],
                                                                 synthetic_workspace: Callable[..., Path]) -> None:
    """The paper's blind spot: a smooth distortion keeps confidence at 1.0; withheld GNSS sees it."""
    root = synthetic_workspace(20, 400)
    exact = check_workspace(load_workspace(root), CheckParameters(
        options=ReferenceOptions(gnss_file=write_gnss_file(root))))
    assert exact.summary["verdict"] == PASS and exact.summary["oos_rmse_m"] < 1e-6
    bent = check_workspace(load_workspace(root), CheckParameters(tolerance_m=0.5, tolerance_given=True,
        options=ReferenceOptions(gnss_file=write_gnss_file(root, bend_m=5.0))))
    assert bent.summary["confidence"] == 1.0 and bent.summary["findings"]["internal_consistency"] == PASS
    assert bent.summary["findings"]["external_accuracy"] == FAIL and bent.summary["verdict"] == FAIL
    # The fit cannot absorb the bend: the Umeyama residuals of the centres against the bent GNSS, written out
    # here (tests/independent_fit.py), in the ENU frame the file was written from (the tool's ENU frame has
    # another origin: a rigid motion, which leaves a similarity's residuals unchanged).
    names, centres, enu = bent_gnss(root, bend_m=5.0)
    assert bent.parts["align"]["summary"]["rmse_m"] == pytest.approx(
        rmse(umeyama_residuals(centres, enu, centres, enu)), abs=AGREEMENT_M)  # 1.137 m over all 20
    held = np.isin(names, choose_holdout(names, 0.1, 42))
    assert held.sum() == 2 and bent.summary["oos_rmse_m"] == pytest.approx(
        rmse(umeyama_residuals(centres[~held], enu[~held], centres[held], enu[held])), abs=AGREEMENT_M)  # 1.014 m


def test_failed_views_warn_and_no_evaluable_view_fails(synthetic_workspace: Callable[..., Path]) -> None:
    root = synthetic_workspace(20, 400)
    held_out = choose_holdout(registered_names(pycolmap.Reconstruction(str(root / "sparse" / "0"))), 0.1, 42)
    assert len(held_out) == 2
    edit_model(root, lambda r: rotate_stored_pose(r, held_out[0], [0.0, 0.0, 4.0]))
    warned = check_workspace(load_workspace(root), CheckParameters())
    internal = warned.rows[1]
    assert internal["verdict"] == WARNING and internal["headline"].startswith("fragmentation warning")
    assert internal["evidence"]["confidence"] == pytest.approx(2 / 3)  # one view fails at 1 and 3 deg, not 5
    assert warned.summary["verdict"] == UNVERIFIED  # a warning is not a FAIL: no external reference decides

    def strip(reconstruction: pycolmap.Reconstruction) -> None:
        for name in held_out:
            image = reconstruction.find_image_with_name(name)
            for index, point2D in enumerate(image.points2D):
                if point2D.has_point3D():
                    reconstruction.delete_observation(image.image_id, index)
    edit_model(root, strip)
    failed = check_workspace(load_workspace(root), CheckParameters())
    assert failed.rows[1]["verdict"] == FAIL and failed.summary["confidence"] is None
    assert "never a pass" in failed.rows[1]["headline"] and failed.summary["verdict"] == FAIL


def test_skip_done_reuses_until_an_input_changes(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    root = copy_sample(tmp_path / "ws")
    first = run_cli(capsys, "check", root, "--skip-done", "--tolerance", "12")
    assert first.code == 0 and "wrote" in first.stdout
    written = (root / "holdout_check.json").stat().st_mtime_ns
    again = run_cli(capsys, "check", root, "--skip-done", "--tolerance", "12")
    assert again.code == 0 and "reused" in again.stdout
    assert (root / "holdout_check.json").stat().st_mtime_ns == written
    other = run_cli(capsys, "check", root, "--skip-done", "--tolerance", "0.45")  # other parameters: rerun
    assert other.code == 1 and "reused" not in other.stdout
    run_cli(capsys, "check", root, "--tolerance", "12")
    edit_model(root, lambda r: rotate_stored_pose(r, "DJI_0020.JPG", [0.0, 0.0, 0.0]))  # rewritten: new bytes
    changed = run_cli(capsys, "check", root, "--skip-done", "--tolerance", "12")
    assert changed.code == 0 and "reused" not in changed.stdout


def test_overall_rule() -> None:
    def finding(verdict: str) -> Finding:
        return Finding("completeness", verdict, "", [], {})
    assert overall_verdict([finding(PASS), finding(WARNING), finding(PASS)]) == PASS
    assert overall_verdict([finding(PASS), finding(PASS), finding(UNVERIFIED)]) == UNVERIFIED
    assert overall_verdict([finding(FAIL), finding(PASS), finding(UNVERIFIED)]) == FAIL


def test_bad_input_is_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    run = run_cli(capsys, "check", tmp_path / "absent")
    assert run.code == 2 and "workspace not found" in run.stderr


def test_gcp_file_given_is_an_external_reference_and_one_beside_is_not_used(tmp_path: Path) -> None:
    """--gcps is used (its RMSE, 0.0630 m of injected survey error, meets the tolerance); WORKSPACE/gcp_list.txt
    of a COLMAP workspace is not, unasked (SPEC "Survey control": found, not given)."""
    from test_align import centres_by_name, synthetic_model, true_metric
    from test_align import write_gnss_file as write_true_gnss
    from test_gcps import INJECTED, gcp_points, write_gcp_list

    root, reconstruction = synthetic_model(tmp_path / "ws")
    gnss = write_true_gnss(tmp_path / "gnss.txt",
                           {n: true_metric(c[None])[0] for n, c in centres_by_name(reconstruction).items()})
    gcps = root / "gcp_list.txt"
    write_gcp_list(gcps, "WGS84 UTM 32N", gcp_points(reconstruction, len(INJECTED)), INJECTED)
    expected = float(np.sqrt(np.mean(np.sum(INJECTED ** 2, axis=1))))
    workspace = load_workspace(root)
    unasked = check_workspace(workspace, CheckParameters(tolerance_m=0.1, tolerance_given=True,
                                                         options=ReferenceOptions(gnss_file=gnss)))
    assert unasked.inputs["gcps"] is None and "gcp_reference" not in unasked.parts["align"]["summary"]
    assert unasked.summary["gcp_rmse_m"] is None and str(gcps.resolve()) not in unasked.summary["input_hashes"]
    loose = check_workspace(workspace, CheckParameters(tolerance_m=0.1, tolerance_given=True,
                                                       options=ReferenceOptions(gnss_file=gnss, gcps=gcps)))
    assert loose.inputs["gcps"] == str(gcps)
    assert loose.summary["gcp_rmse_m"] == pytest.approx(expected, abs=1e-6) and expected == pytest.approx(0.0630, 1e-3)
    assert loose.summary["oos_rmse_m"] < 1e-6 and loose.rows[2]["verdict"] == PASS
    assert loose.rows[3]["finding"] == "points_3d" and loose.rows[3]["verdict"] == PASS  # the checkpoints verify them
    assert loose.summary["verdict"] == UNVERIFIED  # no database: completeness cannot be verified
    tight = check_workspace(workspace, CheckParameters(tolerance_m=0.05, tolerance_given=True,
                                                       options=ReferenceOptions(gnss_file=gnss, gcps=gcps)))
    assert tight.rows[2]["verdict"] == PASS  # the cameras fit exactly: external accuracy judges them alone
    assert tight.rows[3]["verdict"] == FAIL and "GCP RMSE over 4 points" in tight.rows[3]["headline"]
    assert tight.summary["verdict"] == FAIL
    blind = check_workspace(workspace, CheckParameters(options=ReferenceOptions(gcps=gcps)))  # no camera GNSS
    assert blind.summary["gcp_reference"] == "control" and blind.summary["n_checkpoints"] == 0
    assert "judged: 4 checkpoints (control: 3 points)" in blind.rows[2]["lines"]
    assert "GCP cross-validation RMSE over 4 points" in blind.rows[3]["headline"]
