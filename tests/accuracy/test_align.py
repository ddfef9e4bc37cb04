"""``align``: exact recovery on synthetic scenes, injected distortion, brighton GNSS, the CLI and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pycolmap
import pytest
from conftest import DATA, synthetic_reconstruction
from helpers import assert_one_line_error, run_cli
from independent_fit import AGREEMENT_M, cv_rmse, exif_positions, lsq_rmse, model_centres, oos_rmse, prior_positions
from scipy.spatial.transform import Rotation

from colmap_holdout.accuracy.align import AlignParameters, align_workspace
from colmap_holdout.accuracy.gnss import LocalFrame
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.sim3 import ResidualStats, fit_similarity, residual_vectors, robust_refit
from colmap_holdout.holdout.split import hashed_holdout
from colmap_holdout.io.workspace import load_workspace

TRUE_SCALE = 12.5
TRUE_ROTATION = Rotation.from_euler("zyx", [30.0, 10.0, -5.0], degrees=True).as_matrix()
TRUE_TRANSLATION = np.array([12.0, -7.0, 40.0])
FRAME = LocalFrame(47.3769, 8.5417, 450.0)
BRIGHTON_IMAGES = DATA / "brighton_beach" / "images"
SUMMARY_FIELDS = {"source", "n_common", "rmse_m", "median_m", "p90_m", "max_m", "rmse_h_m", "rmse_v_m",
                  "robust_rmse_m", "rmse_rel_extent", "n_oos", "oos_rmse_m", "oos_median_m", "scale"}
A, B = "camera000001_frame000000.png", "camera000001_frame000001.png"  # synthetic image names
ROW_FIELDS = {"name", "residual_m", "in_sample", "source", "rtk_flag"}


def true_metric(points: np.ndarray) -> np.ndarray:
    """The known similarity from model units to ENU metres."""
    return TRUE_SCALE * points @ TRUE_ROTATION.T + TRUE_TRANSLATION


def centres_by_name(reconstruction: pycolmap.Reconstruction) -> dict[str, np.ndarray]:
    return {reconstruction.image(i).name: np.asarray(reconstruction.image(i).projection_center())
            for i in reconstruction.reg_image_ids()}


def write_gnss_file(path: Path, enu_by_name: dict[str, np.ndarray], frame: LocalFrame = FRAME) -> Path:
    """``name lat lon h`` lines, full float precision, from ENU metres."""
    names = sorted(enu_by_name)
    lat, lon, h = frame.geodetic(np.array([enu_by_name[n] for n in names]))
    path.write_text("# synthetic GNSS\n" + "".join(f"{n} {float(la)!r} {float(lo)!r} {float(hh)!r}\n"
                                                   for n, la, lo, hh in zip(names, lat, lon, h, strict=True)))
    return path


def synthetic_model(root: Path, num_images: int = 20) -> tuple[Path, pycolmap.Reconstruction]:
    """A workspace folder with sparse/0 holding a noise-free synthetic scene (no database)."""
    reconstruction = synthetic_reconstruction(num_images, 300)
    (root / "sparse" / "0").mkdir(parents=True)
    reconstruction.write_binary(str(root / "sparse" / "0"))
    return root, reconstruction


def bend(centres: np.ndarray, amplitude: float) -> np.ndarray:
    """A quadratic sag along the first axis, with its similarity-absorbable part projected out.

    What remains is orthogonal to every infinitesimal similarity (translation, rotation,
    scale) at the points, so a least-squares similarity cannot absorb it: the fit's RMSE
    is the RMS of this displacement (up to second order in amplitude / extent).
    """
    x = centres - centres.mean(axis=0)
    span = np.ptp(x[:, 0])
    raw = np.zeros_like(x)
    raw[:, 2] = amplitude * ((x[:, 0] / span) ** 2 * 4 - 1 / 3)
    basis = []
    for axis in range(3):
        t = np.zeros_like(x)
        t[:, axis] = 1
        basis.append(t)
        omega = np.zeros(3)
        omega[axis] = 1
        basis.append(np.cross(omega, x))
    basis.append(x)
    design = np.stack([b.ravel() for b in basis], axis=1)
    coefficients, *_ = np.linalg.lstsq(design, raw.ravel(), rcond=None)
    return (raw.ravel() - design @ coefficients).reshape(x.shape)


def test_umeyama_recovers_exact_similarity() -> None:
    rng = np.random.default_rng(0)
    source = rng.normal(size=(12, 3))
    fit = fit_similarity(source, true_metric(source))
    assert fit.scale == pytest.approx(TRUE_SCALE, rel=1e-12)
    assert np.allclose(fit.rotation, TRUE_ROTATION, atol=1e-12)
    assert np.allclose(fit.translation, TRUE_TRANSLATION, atol=1e-10)
    assert ResidualStats.of(residual_vectors(fit, source, true_metric(source))).rmse < 1e-10


def test_robust_refit_drops_the_worst_fifth() -> None:
    rng = np.random.default_rng(1)
    source = rng.normal(size=(10, 3))
    target = true_metric(source)
    target[3] += [30.0, 0.0, 0.0]
    target[7] += [0.0, -20.0, 5.0]
    first = fit_similarity(source, target)
    robust = robust_refit(source, target, first)
    assert ResidualStats.of(residual_vectors(first, source, target)).rmse > 5.0
    assert robust.kept.sum() == 8 and not robust.kept[3] and not robust.kept[7]
    assert robust.stats.rmse < 1e-9 and robust.similarity.scale == pytest.approx(TRUE_SCALE, rel=1e-12)


def test_synthetic_exact_similarity_end_to_end(tmp_path: Path) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(c[None])[0] for n, c in centres.items()})
    result = align_workspace(load_workspace(root), AlignParameters(
        ReferenceOptions(gnss_source="file", gnss_file=gnss)))
    s = result.summary
    assert s["source"] == "file" and s["n_common"] == 20 and s["n_without_gnss"] == 0
    assert s["rmse_m"] < 1e-6 and s["max_m"] < 1e-6 and s["robust_rmse_m"] < 1e-6
    assert s["scale"] == pytest.approx(TRUE_SCALE, rel=1e-9)
    # The fit's ENU origin is the median position, a few metres from FRAME's: the tangent planes differ by ~1e-6 rad
    assert np.allclose(np.array(s["similarity"]["rotation"]), TRUE_ROTATION, atol=1e-5)
    assert s["n_oos"] == 2 and s["oos_rmse_m"] < 1e-6
    held = hashed_holdout(centres, 0.1, 42)
    assert s["held_out"] == held
    rows = {row["name"]: row for row in result.rows}
    assert all(rows[n]["in_sample"] is False and rows[n]["held_out"] for n in held)
    assert sum(row["in_sample"] for row in result.rows) == 18


def test_synthetic_bend_shows_injected_rmse(tmp_path: Path) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    names = sorted(centres)
    metric = true_metric(np.array([centres[n] for n in names]))
    displacement = bend(metric, amplitude=0.5)
    injected = float(np.sqrt(np.mean(np.sum(displacement ** 2, axis=1))))
    assert 0.05 < injected < 0.5
    gnss = write_gnss_file(tmp_path / "gnss.txt", dict(zip(names, metric + displacement, strict=True)))
    s = align_workspace(load_workspace(root), AlignParameters(ReferenceOptions(gnss_file=gnss))).summary
    assert s["rmse_m"] == pytest.approx(injected, rel=1e-6)
    injected_v = float(np.sqrt(np.mean(displacement[:, 2] ** 2)))
    assert s["rmse_v_m"] == pytest.approx(injected_v, rel=1e-6)
    assert s["scale"] == pytest.approx(TRUE_SCALE, rel=1e-6)
    assert s["oos_rmse_m"] is not None and s["oos_rmse_m"] > 0.01  # the bend shows out of sample too


def test_partial_coverage_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    kept = sorted(centres)[5:]
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(centres[n][None])[0] for n in kept})
    run = run_cli(capsys, "align", root, "--gnss", gnss, "--json", "-")
    assert run.code == 0, run.stderr
    document = run.json()
    s = document["summary"]
    assert s["n_common"] == 15 and s["n_without_gnss"] == 5 and s["gnss_coverage"] == pytest.approx(0.75)
    assert s["without_gnss"] == sorted(centres)[:5]
    assert any(note.startswith("partial GNSS coverage: 5 of 20") for note in document["notes"])
    missing = [row for row in document["images"] if row["name"] in s["without_gnss"]]
    assert all(row["source"] is None and row["residual_m"] is None for row in missing)
    assert "partial coverage" in run.stderr


def test_cli_writes_next_to_sparse_and_respects_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    centres = centres_by_name(reconstruction)
    gnss = write_gnss_file(tmp_path / "gnss.txt", {n: true_metric(c[None])[0] for n, c in centres.items()})
    run = run_cli(capsys, "align", root, "--gnss", gnss)
    assert run.code == 0, run.stderr
    document = json.loads((root / "holdout_align.json").read_text())
    assert {"schema_version", "tool", "command", "inputs", "parameters", "status", "summary", "images"} <= set(document)
    assert document["command"] == "align" and document["status"] == "ok"
    assert SUMMARY_FIELDS <= set(document["summary"]) and ROW_FIELDS <= set(document["images"][0])
    assert document["summary"]["sample_of"]["rmse_m"] == "in_sample"
    assert document["summary"]["sample_of"]["oos_rmse_m"] == "out_of_sample"
    assert "does not certify accuracy" in run.stdout.replace("\n", " ").replace("│", " ").replace("  ", " ")
    assert run_cli(capsys, "align", root, "--gnss", gnss, "-q").code == 0  # a rerun replaces its own file
    existing = tmp_path / "mine.json"
    existing.write_text("{}")
    assert_one_line_error(run_cli(capsys, "align", root, "--gnss", gnss, "--output", existing))
    assert existing.read_text() == "{}"


@pytest.mark.parametrize("source", ["pose_priors", "exif"])
def test_brighton_gnss_rmse_in_metres(brighton_workspace: Path, capsys: pytest.CaptureFixture[str],
                                      source: str) -> None:
    """The RMSEs equal an independent ``pycolmap.estimate_sim3d`` fit in ECEF (``tests/independent_fit.py``)."""
    if not BRIGHTON_IMAGES.is_dir():
        pytest.skip(f"real capture brighton_beach not available: {BRIGHTON_IMAGES} is absent")
    run = run_cli(capsys, "align", brighton_workspace, "--image_path", BRIGHTON_IMAGES, "--gnss-source", source,
                  "--no-depth-profile", "--json", "-")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["source"] == source and s["n_common"] == 18 and s["n_without_gnss"] == 0
    names, centres = model_centres(brighton_workspace / "sparse" / "0")
    positions = (prior_positions(brighton_workspace / "database.db") if source == "pose_priors"
                 else exif_positions(BRIGHTON_IMAGES, names))
    gnss = np.array([positions[name] for name in names])
    assert s["rmse_m"] == pytest.approx(lsq_rmse(centres, gnss), abs=AGREEMENT_M)  # about 0.435 m: consumer GPS
    assert s["cv_rmse_m"] == pytest.approx(cv_rmse(names, centres, gnss), abs=AGREEMENT_M)
    held_out, oos = oos_rmse(names, centres, gnss)
    assert s["held_out"] == held_out and s["n_oos"] == 2
    assert s["oos_rmse_m"] == pytest.approx(oos, abs=AGREEMENT_M)
    assert s["rmse_h_m"] < s["rmse_m"] and s["rmse_v_m"] < s["rmse_m"] and s["robust_rmse_m"] <= s["rmse_m"]
    assert s["oos_median_m"] is not None
    assert 0.0 < s["rmse_rel_extent"] < 0.05
    images = run.json()["images"]
    assert {row["source"] for row in images} == {source}
    assert sum(not row["in_sample"] for row in images) == 2


def test_brighton_sources_agree(brighton_workspace: Path) -> None:
    workspace = load_workspace(brighton_workspace, image_path=BRIGHTON_IMAGES)
    priors = align_workspace(workspace, AlignParameters(ReferenceOptions(gnss_source="pose_priors"))).summary
    exif = align_workspace(workspace, AlignParameters(ReferenceOptions(gnss_source="exif"))).summary
    auto = align_workspace(workspace, AlignParameters()).summary
    assert auto["source"] == "pose_priors"  # first in the preference order
    for key in ("rmse_m", "oos_rmse_m", "robust_rmse_m"):
        assert priors[key] == pytest.approx(exif[key], abs=1e-3)


def test_reference_alone_needs_no_gnss(temple_workspace: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "align", temple_workspace, "--reference",
                  DATA / "temple_ring" / "ground_truth" / "colmap_text", "--json", "-", "-q")
    assert run.code == 0, run.stderr
    s = run.json()["summary"]
    assert s["source"] is None and s["rmse_m"] is None and s["n_common"] == 0
    assert s["median_centre_err"] < 0.005


def test_images_without_gps_is_bad_input(temple_workspace: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "align", temple_workspace, "--gnss-source", "exif",
                  "--image_path", DATA / "temple_ring" / "images", "--json", "-")
    assert_one_line_error(run)
    assert "only 0 of 19 registered images have a GNSS position" in run.stderr


@pytest.mark.parametrize(("lines", "extra", "message"), [
    ([f"{A} 47.1 8.5 400", f"{B} 47.1 8.5"], (), "line 2: expected 4 fields"),
    ([f"{A} 47.1 8.5 400", "nosuch.png 47.1 8.5 400"], (), "unknown image 'nosuch.png'"),
    ([f"{A} 47.1 8.5 400", f"{B} 47.2 8.5 400"], (), "only 2 of 20 registered images"),
    ([f"{A} NaN 8.5 400"], (), "non-finite coordinate"),
    ([f"{A} 400000 5150000 400"], ("--crs", "EPSG:999999"), "unknown coordinate reference system"),
    ([f"{A} 47.1 8.5 400"], ("--gnss-source", "exif"), "cannot be combined"),
])
def test_bad_gnss_input(tmp_path: Path, capsys: pytest.CaptureFixture[str], lines: list[str],
                        extra: tuple[str, ...], message: str) -> None:
    root, reconstruction = synthetic_model(tmp_path / "ws")
    assert A in centres_by_name(reconstruction)
    gnss = tmp_path / "gnss.txt"
    gnss.write_text("\n".join(lines) + "\n")
    run = run_cli(capsys, "align", root, "--gnss", gnss, *extra, "--json", "-")
    assert_one_line_error(run)
    assert message in run.stderr


def test_no_gnss_source_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, _ = synthetic_model(tmp_path / "ws")
    assert_one_line_error(run_cli(capsys, "align", root, "--json", "-"))


def test_help_has_examples(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "align", "--help")
    assert run.code == 0 and "Examples:" in run.stdout and "--gnss-source" in run.stdout
