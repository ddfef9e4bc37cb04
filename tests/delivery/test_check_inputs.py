"""What ``check`` used and what it could not use (SPEC "Survey control": image names; found, not given).

On the bundled sample with ``scripts/sample_checkpoints.py``'s file (25 checkpoints, seed 3:
the sample's own 3D points with exact projections, surveyed with seeded noise), rewritten
with the mistakes real files have: image names in lower case, a misspelt image name, a
gcp_list.txt lying beside a bare model.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from georeferenced import read_sample, without_gnss, write_checkpoints
from helpers import CliRun, run_cli

from colmap_holdout.sample import sample_workspace

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("check_inputs")


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """scripts/sample_checkpoints.py's file, with its defaults (25 checkpoints, seed 3)."""
    path = tmp_path_factory.mktemp("checkpoints") / "gcp_list.txt"
    write_checkpoints(path, read_sample(), 25, 3)
    return path


def rewritten(source: Path, destination: Path, image: Callable[[str, str], str]) -> Path:
    """``source`` with each observation's image name replaced by ``image(name, gcp)``."""
    lines = source.read_text().splitlines()
    rows = [line.split() for line in lines[1:]]
    destination.write_text("\n".join([lines[0], *(" ".join([*f[:5], image(f[5], f[6]), *f[6:]]) for f in rows)])
                           + "\n")
    return destination


def check(capsys: pytest.CaptureFixture[str], output: Path, *args: str | Path) -> tuple[CliRun, dict[str, Any]]:
    """``check`` with the terminal output and the JSON it wrote."""
    run = run_cli(capsys, "check", *args, "--tolerance", "0.5", "--no-depth-profile", "--output", output)
    assert run.code in (0, 1, 5), run.stderr
    return run, json.loads(output.read_text())


def words(stdout: str) -> str:
    """The terminal text without rich's panel borders and line wrapping."""
    for border in "│╭╮╰╯─":
        stdout = stdout.replace(border, " ")
    return " ".join(stdout.split())


def squeezed(text: str) -> str:
    """The text without any whitespace (rich folds a long path anywhere)."""
    return "".join(text.split())


def gcp_figures(document: dict[str, Any]) -> dict[str, Any]:
    s = document["align"]["summary"]
    return {"verdicts": document["summary"]["findings"],
            **{key: s[key] for key in ("gcp_reference", "n_gcps_triangulated", "gcp_rmse_m", "gcp_rmse_h_m",
                                       "gcp_rmse_v_m", "gcp_cv_rmse_m", "checkpoint_rmse_m", "control_rmse_m")},
            "errors": {row["gcp"]: row["error_enu_m"] for row in s["gcp_points"]}}


@pytest.mark.parametrize("gnss", ["camera_gnss", "no_gnss"])
def test_lower_case_image_names_give_the_same_figures_with_one_warning(
        gnss: str, checkpoints: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Windows tools write dji_0033.jpg: the unique case-insensitive match is used, and one warning counts it."""
    workspace = sample_workspace() if gnss == "camera_gnss" else without_gnss(tmp_path / "nognss")
    lower = rewritten(checkpoints, tmp_path / "lower.txt", lambda name, _: name.lower())
    _, original = check(capsys, tmp_path / "original.json", workspace, "--gcps", checkpoints)
    run, lowered = check(capsys, tmp_path / "lowered.json", workspace, "--gcps", lower)
    assert gcp_figures(lowered) == gcp_figures(original)  # the same figures, to the last digit
    assert lowered["align"]["summary"]["n_gcps_triangulated"] == 25
    n_observations = len(checkpoints.read_text().splitlines()) - 1
    warning = (f"{n_observations} GCP observations name their image in another case (e.g. dji_0033.jpg for "
               "DJI_0033.JPG): matched case-insensitively")
    assert lowered["align"]["summary"]["gcp_input_warnings"] == [warning]
    assert original["align"]["summary"]["gcp_input_warnings"] == []
    judged_by = "3D points" if gnss == "camera_gnss" else "External accuracy"  # the finding the GCPs decide
    assert f"{judged_by}: {warning}" in lowered["summary"]["warnings"]
    assert warning in words(run.stdout)


def test_a_misspelt_image_name_names_the_checkpoint_it_drops(checkpoints: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    """cp00's three image names misspelt (DJI_0033.JPG -> DJI_033.JPG): "24 of 25", cp00, the names and their match."""
    misspelt = rewritten(checkpoints, tmp_path / "misspelt.txt",
                         lambda name, gcp: name.replace("DJI_0", "DJI_") if gcp == "cp00" else name)
    images = [line.split()[5] for line in checkpoints.read_text().splitlines()[1:] if line.endswith(" cp00")]
    assert len(images) == 3
    meant = "; ".join(f"{name.replace('DJI_0', 'DJI_')}, did you mean {name}?" for name in images)
    line = (f"24 of 25 checkpoints measured; not measured: cp00 (its 3 observations name images the delivery does "
            f"not hold: {meant})")
    run, document = check(capsys, tmp_path / "check.json", "--sample", "--gcps", misspelt)
    s = document["align"]["summary"]
    assert s["gcp_input_warnings"] == [f"3 GCP observations name images the delivery does not hold: {meant}", line]
    assert f"3D points: {line}" in document["summary"]["warnings"]
    assert line in words(run.stdout)
    row = next(row for row in s["gcp_points"] if row["gcp"] == "cp00")
    assert not row["triangulated"] and row["n_usable"] == 0 and row["not_measured"] in line
    assert "GCP RMSE over 24 points" in document["findings"][3]["headline"]
    without = tmp_path / "without_cp00.txt"  # the same figures as a file that never held cp00
    without.write_text("\n".join(line for line in checkpoints.read_text().splitlines() if not line.endswith(" cp00"))
                       + "\n")
    _, dropped = check(capsys, tmp_path / "dropped.json", "--sample", "--gcps", without)
    assert s["gcp_rmse_m"] == dropped["align"]["summary"]["gcp_rmse_m"]


def test_a_gcp_list_beside_a_colmap_delivery_is_not_used_unasked(checkpoints: Path, tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """A bare model (and a COLMAP workspace) uses only the GCP files given; every file used is named with its role."""
    flat = tmp_path / "flat"
    shutil.copytree(sample_workspace() / "sparse" / "0", flat)
    shutil.copy(checkpoints, tmp_path / "gcp_list.txt")  # ./gcp_list.txt beside ./flat, where outputs go
    run, unasked = check(capsys, tmp_path / "unasked.json", "--input_path", flat)
    assert unasked["inputs"]["gcps"] is None and unasked["align"] is None  # no GNSS, no GCPs: nothing external
    assert unasked["summary"]["findings"]["external_accuracy"] == "UNVERIFIED"
    assert "GCPs:" not in run.stdout and squeezed(f"inputs: model: {flat} ╭") in squeezed(run.stdout)
    run, given = check(capsys, tmp_path / "given.json", "--input_path", flat, "--gcps", tmp_path / "gcp_list.txt")
    assert given["align"]["summary"]["gcp_reference"] == "control"
    text = words(run.stdout)
    assert squeezed(f"inputs: model: {flat} GCPs: {tmp_path / 'gcp_list.txt'} ╭") in squeezed(run.stdout)
    assert "(found, not given" not in text
    workspace = tmp_path / "workspace"
    shutil.copytree(sample_workspace(), workspace)
    shutil.copy(checkpoints, workspace / "gcp_list.txt")
    run, colmap = check(capsys, tmp_path / "workspace.json", workspace)
    assert colmap["inputs"]["gcps"] is None and "gcp_reference" not in colmap["align"]["summary"]
    assert squeezed(f"model: {workspace / 'sparse' / '0'} database: {workspace / 'database.db'} ╭") in squeezed(
        run.stdout)


def test_input_lines_name_each_file_with_its_role() -> None:
    """The inputs block, from a result's ``inputs`` and ``parameters``: given, found in a project, or the delivery's."""
    from colmap_holdout.commands.render import input_lines

    given = {"model": "ws/sparse/0", "database": "ws/database.db", "image_path": "ws/images",
             "gnss_file": "rtk.txt", "gcps": "control.txt", "checkpoints": "checkpoints.txt",
             "reference_surface": "dem.tif", "format": "colmap"}
    assert input_lines(given, {"gcps": "control.txt"}, {}) == [
        "model: ws/sparse/0", "database: ws/database.db", "images folder: ws/images", "GNSS file: rtk.txt",
        "GCPs: control.txt", "checkpoints: checkpoints.txt", "reference surface: dem.tif"]
    found = {"model": "p/opensfm/reconstruction.json", "gcps": "p/gcp_list.txt", "format": "odm"}
    assert input_lines(found, {"gcps": None}, {})[-1] == (
        "GCPs: p/gcp_list.txt (found, not given: the ODM project's own (in-sample: ODM fitted the model to it))")
    delivered = {"model": "d/reconstruction.json", "gcps": None, "format": "opensfm",
                 "files": ["reconstruction.json", "ground_control_points.json"]}
    assert input_lines(delivered, {}, {"gcp_reference": "control"})[-1] == (
        "GCPs: ground_control_points.json (the OpenSfM dataset's own)")
    assert input_lines(delivered, {}, {}) == ["model: d/reconstruction.json"]  # not used: not named
