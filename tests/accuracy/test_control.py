"""Survey control (SPEC "Survey control: GCPs as the reference") on the bundled sample with its GNSS removed.

The GCPs are 3D points of the sample's own model with their exact projections, surveyed
through the sample's camera-GNSS similarity in UTM 15N, with 5 cm of seeded noise
(``tests/georeferenced.py``). Without camera GNSS the control GCPs fix the frame.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from georeferenced import Sample, read_sample, without_gnss, write_checkpoints
from helpers import assert_one_line_error, run_cli

from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("control")

#: Per-axis survey noise of these GCPs (metres), and a seed whose 12 GCPs hold no control outlier.
NOISE_M = 0.05
SEED = 2
COUNT = 12
CHECKPOINTS = ("cp00", "cp03", "cp06", "cp09")


@pytest.fixture(scope="module")
def sample() -> Sample:
    return read_sample()


@pytest.fixture(scope="module")
def bare(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sample with its pose priors deleted: no camera GNSS at all."""
    return without_gnss(tmp_path_factory.mktemp("bare") / "ws")


@pytest.fixture(scope="module")
def gcps(sample: Sample, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("gcps") / "gcp_list.txt"
    write_checkpoints(path, sample, COUNT, SEED, NOISE_M)
    return path


def umeyama(source: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The least-squares similarity target ~ s R source + t (Umeyama 1991), written out here, not the tool's."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    a, b = source - mu_s, target - mu_t
    u, d, vt = np.linalg.svd(b.T @ a / len(source))
    sign = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    rotation = u @ sign @ vt
    scale = float(np.trace(np.diag(d) @ sign) / np.mean(np.sum(a ** 2, axis=1)))
    return scale, rotation, mu_t - scale * rotation @ mu_s


def mapped(fit: tuple[float, np.ndarray, np.ndarray], points: np.ndarray) -> np.ndarray:
    scale, rotation, translation = fit
    return scale * points @ rotation.T + translation


def rms3(vectors: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(vectors ** 2, axis=1))))


def arrays(rows: list[dict[str, Any]]) -> tuple[list[str], np.ndarray, np.ndarray]:
    done = [row for row in rows if row["triangulated"]]
    return ([row["gcp"] for row in done], np.array([row["model_xyz"] for row in done]),
            np.array([row["survey_enu_m"] for row in done]))


def summary_of(capsys: pytest.CaptureFixture[str], command: str, *args: str | Path) -> tuple[int, dict[str, Any]]:
    run = run_cli(capsys, command, *args, "--no-depth-profile", "--json", "-", "-q")
    assert run.code in (0, 1, 5), run.stderr
    return run.code, run.json()


def test_cross_validation_is_a_leave_one_out_umeyama(bare: Path, gcps: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    _, document = summary_of(capsys, "align", bare, "--gcps", gcps)
    s = document["summary"]
    assert s["gcp_reference"] == "control" and s["n_common"] == 0 and s["n_control"] == COUNT
    assert s["control_outliers"] == [] and s["checkpoint_rmse_m"] is None and s["gcp_rmse_m"] is None
    names, model, survey = arrays(s["gcp_points"])
    errors = np.array([mapped(umeyama(np.delete(model, i, 0), np.delete(survey, i, 0)), model[i:i + 1])[0] - survey[i]
                       for i in range(len(names))])
    assert s["gcp_cv_rmse_m"] == pytest.approx(rms3(errors), abs=1e-6) and s["gcp_cv_rmse_m"] < 0.2
    assert s["gcp_cv_rmse_v_m"] == pytest.approx(float(np.sqrt(np.mean(errors[:, 2] ** 2))), abs=1e-6)
    rows = {row["gcp"]: row for row in s["gcp_points"]}
    for name, error in zip(names, errors, strict=True):
        assert np.allclose(rows[name]["cv_error_enu_m"], error, atol=1e-6)
    full = mapped(umeyama(model, survey), model) - survey
    assert s["control_rmse_m"] == pytest.approx(rms3(full), abs=1e-6)
    assert s["n_gcp_cv"] == COUNT and s["survey_gcp_cv"]["n"] == COUNT  # the survey statistics: over the CV errors
    assert "survey_gcp" not in s
    assert s["sample_of"]["control_rmse_m"] == "in_sample" and s["sample_of"]["gcp_cv_rmse_m"] == "out_of_sample"
    assert s["gcp_height_unit"] == "m"


def test_named_checkpoints_are_measured_under_the_fit_on_the_others(bare: Path, gcps: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    _, document = summary_of(capsys, "align", bare, "--gcps", gcps, "--checkpoints", ",".join(CHECKPOINTS))
    s = document["summary"]
    assert s["gcp_reference"] == "control" and (s["n_control"], s["n_checkpoints"]) == (COUNT - 4, 4)
    names, model, survey = arrays(s["gcp_points"])
    checkpoint = np.array([name in CHECKPOINTS for name in names])
    fit = umeyama(model[~checkpoint], survey[~checkpoint])
    errors = mapped(fit, model[checkpoint]) - survey[checkpoint]
    assert s["checkpoint_rmse_m"] == pytest.approx(rms3(errors), abs=1e-6)
    assert s["gcp_rmse_m"] == s["checkpoint_rmse_m"]  # gcp_rmse_m never includes control points
    assert s["checkpoint_rmse_h_m"] == pytest.approx(float(np.sqrt(np.mean(np.sum(errors[:, :2] ** 2, 1)))), abs=1e-6)
    assert s["survey_gcp"]["n"] == 4 and s["gcp_cv_rmse_m"] is None
    roles = {row["gcp"]: row["role"] for row in s["gcp_points"]}
    assert {name for name, role in roles.items() if role == "checkpoint"} == set(CHECKPOINTS)


def test_a_shifted_control_point_is_named_and_fails_the_check(bare: Path, sample: Sample, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    shifted = tmp_path / "gcp_list.txt"
    write_checkpoints(shifted, sample, COUNT, SEED, NOISE_M, shift_enu={4: np.array([3.0, 0.0, 0.0])})
    code, document = summary_of(capsys, "check", bare, "--gcps", shifted, "--tolerance", "0.5")
    s = document["summary"]
    assert code == 1 and s["control_outliers"] == ["cp04"] and s["findings"]["external_accuracy"] == "FAIL"
    external = document["findings"][2]
    assert "control point cp04 is 3.0 m off the others" in external["headline"]
    assert "mislabelled, mis-clicked or mis-surveyed" in external["headline"]
    row = next(row for row in document["align"]["summary"]["gcp_points"] if row["gcp"] == "cp04")
    assert row["outlier"] and row["loo_error_m"] == pytest.approx(3.0, abs=0.3)


def test_too_few_gcps_is_unverified_naming_what_is_missing(bare: Path, sample: Sample, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    three = tmp_path / "gcp_list.txt"
    write_checkpoints(three, sample, 3, SEED, NOISE_M)
    code, document = summary_of(capsys, "check", bare, "--gcps", three, "--tolerance", "0.5")
    external = document["findings"][2]
    assert code == 5 and external["verdict"] == "UNVERIFIED"
    assert "needs at least 4 triangulated GCPs, got 3" in external["headline"]
    assert document["findings"][3]["verdict"] == "UNVERIFIED"


def test_camera_gnss_and_named_checkpoints_switch_to_the_control_similarity(
        gcps: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, plain = summary_of(capsys, "align", sample_workspace(), "--gcps", gcps)
    _, named = summary_of(capsys, "align", sample_workspace(), "--gcps", gcps, "--checkpoints", ",".join(CHECKPOINTS))
    p, n = plain["summary"], named["summary"]
    assert p["gcp_reference"] == "camera_gnss" and n["gcp_reference"] == "control"
    assert p["n_checkpoints"] == COUNT and p["checkpoint_rmse_m"] == p["gcp_rmse_m"] and p["n_control"] == 0
    assert p["gcp_cv_rmse_m"] is not None  # the GCP cross-validation beside the camera fit, as evidence
    assert any("consumer-grade" in note for note in plain["notes"])  # the sample's GNSS is consumer-class
    for key in ("rmse_m", "cv_rmse_m", "consensus_rmse_m"):  # the camera-GNSS figures stay, as evidence
        assert n[key] == pytest.approx(p[key], abs=1e-9)
    assert n["checkpoint_rmse_m"] < 0.2 and n["n_checkpoints"] == 4


def test_state_plane_feet_give_the_errors_of_utm_metres(sample: Sample, gcps: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    feet = tmp_path / "gcp_list_ft.txt"
    write_checkpoints(feet, sample, COUNT, SEED, NOISE_M, crs="EPSG:2251", header="EPSG:2251", height_factor=0.3048)
    _, metres = summary_of(capsys, "align", sample_workspace(), "--gcps", gcps)
    _, in_feet = summary_of(capsys, "align", sample_workspace(), "--gcps", feet)
    _, forced = summary_of(capsys, "align", sample_workspace(), "--gcps", feet, "--gcp-height-unit", "m")
    m, f = metres["summary"], in_feet["summary"]
    assert f["gcp_height_unit"] == "ft" and m["gcp_height_unit"] == "m"
    for a, b in zip(m["gcp_points"], f["gcp_points"], strict=True):
        assert np.allclose(a["error_enu_m"], b["error_enu_m"], atol=1e-3), (a["gcp"], a["error_enu_m"])
    assert forced["summary"]["gcp_height_unit"] == "m"
    assert forced["summary"]["gcp_rmse_v_m"] == pytest.approx(349, abs=10)  # ODM's issue 1932, on purpose


def bad_gcp_text(case: str, gcps: Path) -> str:
    """A broken variant of the sample's GCP file."""
    lines = gcps.read_text().splitlines()
    fields = [line.split() for line in lines[1:]]
    if case == "non_finite":
        fields[0][2] = "nan"
        return "\n".join([lines[0], *(" ".join(f) for f in fields)]) + "\n"
    if case == "latitude_first":
        from pyproj import Transformer

        to_lonlat = Transformer.from_crs("EPSG:32615", "EPSG:4326", always_xy=True)
        rows = []
        for f in fields:
            lon, lat = to_lonlat.transform(float(f[0]), float(f[1]))
            rows.append(" ".join([repr(lat), repr(lon), *f[2:]]))
        return "\n".join(["EPSG:4326", *rows]) + "\n"
    if case == "wrong_zone":
        return "\n".join(["WGS84 UTM 13N", *lines[1:]]) + "\n"
    if case == "no_geoid_grid":
        return "\n".join(["EPSG:32615+5703", *lines[1:]]) + "\n"
    raise AssertionError(case)


@pytest.mark.parametrize(("case", "args", "message"), [
    ("unknown_name", ("--checkpoints", "cp00,cp99"), "'cp99' is not a GCP"),
    ("no_header", ("--checkpoints", "{headless}"), "no CRS header"),
    ("duplicate_name", ("--checkpoints", "{same}"), "is used twice across the GCP files"),
    ("non_finite", (), "non-finite value"),
    ("latitude_first", (), "the columns must be longitude then latitude"),
    ("wrong_zone", (), "from the cameras: swapped columns, a wrong CRS or a wrong zone?"),
    ("no_geoid_grid", (), "which pyproj does not have"),
])
def test_bad_gcp_input_is_one_line(case: str, args: tuple[str, ...], message: str, gcps: Path, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    path = gcps
    if case not in ("unknown_name", "no_header", "duplicate_name"):
        path = tmp_path / "bad.txt"
        path.write_text(bad_gcp_text(case, gcps))
    headless = tmp_path / "checkpoints.txt"
    headless.write_text("\n".join(gcps.read_text().splitlines()[1:]) + "\n")
    same = tmp_path / "same.txt"
    same.write_text(gcps.read_text())
    output = tmp_path / "align.json"
    args = tuple({"{headless}": str(headless), "{same}": str(same)}.get(a, a) for a in args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = run_cli(capsys, "align", sample_workspace(), "--gcps", path, *args, "--no-depth-profile",
                      "--output", output)
    assert_one_line_error(run)
    assert message in run.stderr, run.stderr
    assert not output.exists() and not caught and "Warning" not in run.stderr


def test_swapped_columns_under_control_are_bad_input(bare: Path, gcps: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    lines = gcps.read_text().splitlines()
    swapped = tmp_path / "swapped.txt"
    swapped.write_text("\n".join([lines[0], *(" ".join([f[1], f[0], *f[2:]]) for f in
                                              (line.split() for line in lines[1:]))]) + "\n")
    run = run_cli(capsys, "align", bare, "--gcps", swapped, "--no-depth-profile", "--output", tmp_path / "a.json")
    assert_one_line_error(run)
    assert "the X and Y columns are swapped" in run.stderr and not (tmp_path / "a.json").exists()


def test_report_and_batch_csv_show_the_gcps(bare: Path, gcps: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    named = ("--gcps", gcps, "--checkpoints", ",".join(CHECKPOINTS), "--no-depth-profile", "--tolerance", "0.5")
    page = tmp_path / "report.html"
    assert run_cli(capsys, "report", bare, *named, "--output", page).code == 0
    html = page.read_text()
    assert "Ground-control points (reference: control)" in html
    assert html.count('<polygon class="gcp"') == COUNT  # every GCP on the overlap map (Survey data)...
    assert html.count('class="gcp"') == 2 * COUNT  # ...and on the GCP map
    for header in ("role", "views", "E error (m)", "N error (m)", "U error (m)", "horizontal (m)", "vertical (m)",
                   "outlier"):
        assert f"<th>{header}</th>" in html
    summary = tmp_path / "summary.csv"
    run = run_cli(capsys, "check", bare, *named, "--summary", summary, "-q")
    assert run.code == 0, run.stderr
    header, row = (line.split(",") for line in summary.read_text().splitlines())
    assert header[-11:-7] == ["gcp_reference", "n_checkpoints", "checkpoint_rmse_m", "control_outliers"]
    values = dict(zip(header, row, strict=True))
    assert values["gcp_reference"] == "control" and values["n_checkpoints"] == "4"
    assert float(values["checkpoint_rmse_m"]) < 0.2 and values["control_outliers"] == ""


def test_batched_leave_one_out_equals_one_fit_per_point() -> None:
    """The batched closed form gives, fold by fold, the residuals of the tool's own (pycolmap) similarity fit."""
    from colmap_holdout.accuracy.control.similarity import leave_one_out
    from colmap_holdout.accuracy.sim3 import fit_similarity

    rng = np.random.default_rng(7)
    model = rng.uniform(-3, 3, size=(15, 3)) + np.array([4e3, -2e3, 1e2])  # far from the origin, as ECEF is
    survey = 2.5 * model[:, [1, 0, 2]] * np.array([1, -1, 1]) + rng.normal(0, 0.05, size=(15, 3))
    expected = np.array([fit_similarity(np.delete(model, i, 0), np.delete(survey, i, 0)).apply(model[i:i + 1])[0]
                         - survey[i] for i in range(15)])
    got = leave_one_out(model, survey)
    assert got is not None and np.abs(got - expected).max() < 1e-7
    assert leave_one_out(model[:3], survey[:3]) is None
    line = np.outer(np.arange(6.0), [1.0, 2.0, 3.0])
    assert leave_one_out(line, line) is None  # collinear folds: no figure


def loo_errors(model: np.ndarray, survey: np.ndarray) -> np.ndarray:
    """Each point's error under the test's own Umeyama fit on the others."""
    return np.array([mapped(umeyama(np.delete(model, i, 0), np.delete(survey, i, 0)), model[i:i + 1])[0] - survey[i]
                     for i in range(len(model))])


def test_outlier_rule_flags_no_good_point_and_every_shift_over_50_seeds(sample: Sample) -> None:
    """SPEC: an outlier exceeds both 3 x the median leave-one-out residual and 4.5 H (H 0.05 m by default).

    The sample's own 12 points at their exact model positions, surveyed through its GNSS
    similarity with 5 cm of per-axis noise (write_checkpoints' draws, seeds 0-49). No good
    point is flagged; one shifted 3 m east is flagged, alone, in every seed. The old bound,
    3 H, flags good points here: seed 1's cp08 (0.208 m, issue 32).
    """
    from georeferenced import checkpoints

    from colmap_holdout.accuracy.control.similarity import control_fit

    model = np.array([xyz for xyz, _ in checkpoints(COUNT)])
    truth = sample.similarity.apply(model)
    flagged_by_3h = []
    for seed in range(50):
        survey = truth + np.random.default_rng(seed).normal(0.0, NOISE_M, size=(COUNT, 3))
        norms = np.linalg.norm(loo_errors(model, survey), axis=1)
        beyond_median = norms > 3 * np.median(norms)
        assert not np.any(beyond_median & (norms > 4.5 * NOISE_M)), seed  # the rule, written here
        flagged_by_3h += [(seed, int(i)) for i in np.flatnonzero(beyond_median & (norms > 3 * NOISE_M))]
        assert control_fit(model, survey, None).outliers == [], seed
        k = seed % COUNT
        shifted = survey.copy()
        shifted[k, 0] += 3.0
        fit = control_fit(model, shifted, None)
        assert fit.outliers == [k], seed
        assert np.linalg.norm(fit.outlier_residuals[k]) == pytest.approx(3.0, abs=0.3)
    assert (1, 8) in flagged_by_3h
    seed_one = truth + np.random.default_rng(1).normal(0.0, NOISE_M, size=(COUNT, 3))
    assert np.linalg.norm(loo_errors(model, seed_one)[8]) == pytest.approx(0.208, abs=0.005)


def test_gcp_cross_validation_leaves_the_control_outlier_out(bare: Path, sample: Sample, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """SPEC: named control outliers stay out of every fit and of gcp_cv_rmse_m; gcp_cv_rmse_all_m counts every point,
    the outlier measured under the fit on the kept ones."""
    shifted = tmp_path / "gcp_list.txt"
    write_checkpoints(shifted, sample, COUNT, SEED, NOISE_M, shift_enu={4: np.array([3.0, 0.0, 0.0])})
    _, document = summary_of(capsys, "align", bare, "--gcps", shifted)
    s = document["summary"]
    assert s["control_outliers"] == ["cp04"]
    names, model, survey = arrays(s["gcp_points"])
    out = names.index("cp04")
    kept = [i for i in range(len(names)) if i != out]
    errors = loo_errors(model[kept], survey[kept])
    outlier = mapped(umeyama(model[kept], survey[kept]), model[out:out + 1])[0] - survey[out]
    assert (s["n_gcp_cv"], s["n_gcp_cv_all"]) == (COUNT - 1, COUNT)
    assert s["gcp_cv_rmse_m"] == pytest.approx(rms3(errors), abs=1e-6) and s["gcp_cv_rmse_m"] < 0.2
    assert s["gcp_cv_rmse_all_m"] == pytest.approx(rms3(np.vstack([errors, outlier])), abs=1e-6)
    assert s["gcp_cv_rmse_all_m"] > 0.8 and s["survey_gcp_cv"]["n"] == COUNT - 1
    rows = {row["gcp"]: row for row in s["gcp_points"]}
    assert np.allclose(rows["cp04"]["cv_error_enu_m"], outlier, atol=1e-6)
    assert rows["cp04"]["cv_error_m"] == pytest.approx(3.0, abs=0.3)
    run = run_cli(capsys, "align", bare, "--gcps", shifted, "--no-depth-profile", "--output", tmp_path / "a.json")
    words = " ".join(run.stdout.replace("│", " ").split())
    assert (f"GCP cross-validation RMSE {s['gcp_cv_rmse_m']:.4f} m over 11 GCPs" in words
            and f"control outliers left out of every fit; all 12: {s['gcp_cv_rmse_all_m']:.4f} m" in words), words
    _, checked = summary_of(capsys, "check", bare, "--gcps", shifted, "--tolerance", "0.5")
    lines = checked["findings"][2]["lines"]
    assert f"GCP cross-validation RMSE over all 12 points, the control outliers included: " \
           f"{s['gcp_cv_rmse_all_m']:.3f} m" in lines
    assert "judged: 11 checkpoints (control: 10 points)" in lines


def state_plane_copy(utm: Path, destination: Path) -> Path:
    """A UTM 15N gcp_list.txt (metres) converted with pyproj to EPSG:2251, NAD83 Michigan North (international feet)."""
    from pyproj import Transformer

    to_feet = Transformer.from_crs("EPSG:32615", "EPSG:2251", always_xy=True)
    lines = ["EPSG:2251"]
    for line in utm.read_text().splitlines()[1:]:
        fields = line.split()
        x, y = to_feet.transform(float(fields[0]), float(fields[1]))
        lines.append(" ".join([repr(x), repr(y), repr(float(fields[2]) / 0.3048), *fields[3:]]))
    destination.write_text("\n".join(lines) + "\n")
    return destination


def test_state_plane_gcps_against_the_camera_gnss_warn_of_the_coarse_datum(sample: Sample, tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]) -> None:
    """SPEC "Coarse datum transforms": pyproj takes NAD83 to WGS84 by "NAD83 to WGS 84 (1)", good to 4 m.

    Against the camera GNSS nothing absorbs that shift: a warning on the external finding
    names it (and the missing grid, when pyproj says a better one exists). Under the
    control similarity, with every GCP on the same transformation, the fit absorbs it.
    """
    from pyproj.transformer import TransformerGroup

    utm = tmp_path / "gcp_list.txt"
    write_checkpoints(utm, sample, 25, 3)  # scripts/sample_checkpoints.py's file (its defaults)
    feet = state_plane_copy(utm, tmp_path / "gcp_list_ft.txt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        best = TransformerGroup("EPSG:2251", "EPSG:4979", always_xy=True).best_available
    _, document = summary_of(capsys, "check", sample_workspace(), "--gcps", feet, "--tolerance", "0.5")
    external = document["findings"][2]
    coarse = [w for w in external["warnings"] if "NAD83 to WGS 84 (1)" in w]
    assert len(coarse) == 1, external["warnings"]
    assert "NAD83 / Michigan North (ft) goes to WGS84 through NAD83 to WGS 84 (1), stated accuracy 4 m" in coarse[0]
    assert "against the camera GNSS (tolerance 0.5 m)" in coarse[0]
    assert ("us_noaa_mihpgn.tif" in coarse[0]) == (not best)
    assert f"External accuracy: {coarse[0]}" in document["summary"]["warnings"]
    transform = document["align"]["summary"]["gcp_transforms"][0]
    assert transform["accuracy_m"] == 4.0 and transform["transformation"] == "NAD83 to WGS 84 (1)"
    _, metres = summary_of(capsys, "check", sample_workspace(), "--gcps", utm, "--tolerance", "0.5")
    assert not any("goes to WGS84 through" in w for w in metres["summary"]["warnings"])  # WGS84 UTM: exact
    assert metres["align"]["summary"]["gcp_transforms"][0]["accuracy_m"] == 0.0
    for a, b in zip(metres["align"]["summary"]["gcp_points"], document["align"]["summary"]["gcp_points"], strict=True):
        assert np.allclose(a["error_enu_m"], b["error_enu_m"], atol=1e-3)  # a zero shift: the same errors
    _, named = summary_of(capsys, "check", sample_workspace(), "--gcps", feet, "--checkpoints", "cp00,cp05,cp10,cp15",
                          "--tolerance", "0.5")
    assert named["align"]["summary"]["gcp_reference"] == "control"
    assert not any("goes to WGS84 through" in w for w in named["summary"]["warnings"])
    assert any("NAD83 to WGS 84 (1)" in note and "the control similarity absorbs a constant shift" in note
               for note in named["align"]["notes"])
