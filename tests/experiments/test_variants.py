"""``sweep --mode variants``: the variant file, the true quality, shared extraction, sequential pairs."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pycolmap
import pytest
from conftest import DATA, require_data
from helpers import assert_one_line_error, run_cli

from colmap_holdout.errors import BadInputError
from colmap_holdout.experiments.sweep import SweepParameters
from colmap_holdout.experiments.true_quality import complete_mAA, cv_residuals, gnss_mAA
from colmap_holdout.experiments.variant_pipeline import camera_setup, extraction_key, sequential_pairing
from colmap_holdout.experiments.variant_sweep import (
    FEATURES_FOLDER,
    VariantSettings,
    execute_variants,
    plan_variants,
    resolve_variant_input,
)
from colmap_holdout.experiments.variants import BASELINE, DEFAULT_VARIANTS, Variant, load_variants

TEMPLE_IMAGES = DATA / "temple_ring" / "images"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_default_grid_is_spec() -> None:
    by_name = {v.name: v for v in DEFAULT_VARIANTS}
    assert list(by_name) == ["baseline", "budget_2048", "shallow_pyramid", "strict_matching", "sequential"]
    assert (BASELINE.max_num_features, BASELINE.pairing, BASELINE.mapper) == (8192, "exhaustive", "incremental")
    assert by_name["budget_2048"].max_num_features == 2048
    assert (by_name["shallow_pyramid"].first_octave, by_name["shallow_pyramid"].num_octaves) == (0, 3)
    assert (by_name["strict_matching"].max_ratio, by_name["strict_matching"].min_num_inliers) == (0.7, 30)
    assert (by_name["sequential"].pairing, by_name["sequential"].overlap) == ("sequential", 5)
    # the defaults are pycolmap's own
    sift = pycolmap.FeatureExtractionOptions().sift
    assert (BASELINE.first_octave, BASELINE.num_octaves) == (sift.first_octave, sift.num_octaves)
    assert BASELINE.peak_threshold == pytest.approx(sift.peak_threshold)
    assert BASELINE.max_ratio == pycolmap.FeatureMatchingOptions().sift.max_ratio
    assert BASELINE.min_num_inliers == pycolmap.TwoViewGeometryOptions().min_num_inliers


def test_toml_and_json_files_parse_with_baseline_defaults(tmp_path: Path) -> None:
    toml = write(tmp_path / "grid.toml", '[[variants]]\nname = "a"\n\n[[variants]]\nname = "b"\n'
                                         'max_num_features = 1000\npairing = "sequential"\noverlap = 3\n'
                                         'cross_check = false\nmapper = "global"\npeak_threshold = 0.01\n')
    a, b = load_variants(toml)
    assert a == Variant(name="a")
    assert (b.max_num_features, b.pairing, b.overlap, b.cross_check, b.mapper, b.peak_threshold) == (
        1000, "sequential", 3, False, "global", 0.01)
    assert b.max_ratio == BASELINE.max_ratio and b.first_octave == BASELINE.first_octave
    data = {"variants": [{"name": "x", "max_ratio": 0.75, "min_num_inliers": 20}]}
    (x,) = load_variants(write(tmp_path / "grid.json", json.dumps(data)))
    assert (x.max_ratio, x.min_num_inliers, x.max_num_features) == (0.75, 20, 8192)


@pytest.mark.parametrize(("body", "named"), [
    ('name = "a"\nmax_features = 100', "'max_features'"),
    ('name = "a"\npairing = "vocab_tree"', "pairing"),
    ('name = "a"\nmax_ratio = 1.5', "max_ratio"),
    ('name = "a"\nmax_num_features = "many"', "max_num_features"),
    ('name = "a"\nmax_num_features = 10.5', "max_num_features"),
    ('name = "a"\ncross_check = 1', "cross_check"),
    ('name = "a"\noverlap = 0', "overlap"),
    ('name = "a"\nmapper = "hierarchical"', "mapper"),
    ('name = "a b"', "'a b'"),
    ('max_ratio = 0.7', "no name"),
])
def test_bad_variant_file_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], body: str,
                                             named: str) -> None:
    grid = write(tmp_path / "grid.toml", f"[[variants]]\n{body}\n")
    output = tmp_path / "out"
    run = run_cli(capsys, "sweep", TEMPLE_IMAGES.parent, "--mode", "variants", "--variants", grid, "-o", output)
    assert_one_line_error(run)
    assert named in run.stderr
    assert not output.exists()


def test_duplicate_names_and_bad_files(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="'a' is given twice"):
        load_variants(write(tmp_path / "d.toml", '[[variants]]\nname = "a"\n[[variants]]\nname = "a"\n'))
    with pytest.raises(BadInputError, match="not valid TOML"):
        load_variants(write(tmp_path / "bad.toml", "[[variants]\n"))
    with pytest.raises(BadInputError, match="no list 'variants'"):
        load_variants(write(tmp_path / "e.json", "{}"))
    with pytest.raises(BadInputError, match="not found"):
        load_variants(tmp_path / "absent.toml")


def test_true_mAA_counts_unregistered_images_as_failures() -> None:
    names = [f"img{i}.jpg" for i in range(10)]
    errors = {name: 0.0 for name in names[:5]}  # 5 registered and perfect, 5 not registered
    assert complete_mAA(errors, names, (0.01, 0.1, 1.0)) == 0.5
    assert complete_mAA({**errors, "img5.jpg": 0.05}, names, (0.01, 0.1, 1.0)) == pytest.approx(0.5 + 0.2 / 3)
    assert complete_mAA(errors, [], (1.0,)) is None


def test_gnss_mAA_from_cv_residuals_or_null_with_reason() -> None:
    names = ["a", "b", "c", "d"]
    rows = [{"name": "a", "cv_residual_m": 0.5}, {"name": "b", "cv_residual_m": 3.0},
            {"name": "c", "cv_residual_m": None}]  # d unregistered, c without a CV residual
    value, reason = gnss_mAA(cv_residuals(rows), names, (1.0, 2.0, 5.0, 10.0))
    # a passes all 4, b passes 5 and 10: (4 + 2) / (4 * 4)
    assert (value, reason) == (pytest.approx(6 / 16), None)
    value, reason = gnss_mAA(cv_residuals([{"name": "a", "residual_m": 0.5}]), names)
    assert value is None and reason is not None and "cv_residual_m" in reason


def small_image_folder(tmp_path: Path, count: int) -> Path:
    """A folder of links to the first ``count`` temple images (a real, small capture)."""
    require_data("temple_ring")
    folder = tmp_path / "capture" / "images"
    folder.mkdir(parents=True)
    for source in sorted(TEMPLE_IMAGES.iterdir())[:count]:
        (folder / source.name).symlink_to(source)
    return folder.parent


def table_rows(database: Path, table: str, order: str) -> list[tuple[object, ...]]:
    with sqlite3.connect(f"file:{database}?mode=ro", uri=True) as connection:
        return list(connection.execute(f"SELECT * FROM {table} ORDER BY {order}"))


def matched_pairs(database: Path) -> set[tuple[str, str]]:
    with sqlite3.connect(f"file:{database}?mode=ro", uri=True) as connection:
        names = dict(connection.execute("SELECT image_id, name FROM images"))
        pairs = [int(row[0]) for row in connection.execute("SELECT pair_id FROM matches")]
    return {tuple(sorted((names[a], names[b]))) for a, b in map(pycolmap.pair_id_to_image_pair, pairs)}


def test_shared_extraction_is_reused_and_sequential_pairs_are_colmaps(tmp_path: Path) -> None:
    capture = small_image_folder(tmp_path, 7)
    variants = (Variant(name="exhaustive", max_num_features=512),
                Variant(name="sequential", max_num_features=512, pairing="sequential", overlap=3))
    params = SweepParameters(mode="variants", levels=(), seed=0)
    settings = VariantSettings(variants, max_image_size=320)
    output = tmp_path / "sweep"
    plan = plan_variants(resolve_variant_input(capture, None, None), params, settings, output)
    stages: list[tuple[str, str]] = []
    result = execute_variants(plan, on_stage=lambda name, stage: stages.append((name, stage)))
    first, second = result.rows
    # one feature database, extracted once (the stage record says so), both rows name it
    folders = list((output / FEATURES_FOLDER).iterdir())
    assert len(folders) == 1 and first["features"] == second["features"] == folders[0].name
    assert folders[0].name == extraction_key(variants[0], camera_setup(None, 320))
    assert (first["features_reused"], second["features_reused"]) == (False, True)
    assert first["extract_s"] > 0 and second["extract_s"] == 0
    assert result.summary["n_extractions"] == 1
    assert [s for s in stages if s[1] == "extract"] == [("exhaustive", "extract"), ("sequential", "extract")]
    # the same feature rows in the shared database and in both variants' copies
    shared = folders[0] / "database.db"
    keypoints = table_rows(shared, "keypoints", "image_id")
    descriptors = table_rows(shared, "descriptors", "image_id")
    for name in ("exhaustive", "sequential"):
        copy = output / "levels" / name / "mapped" / "database.db"
        assert table_rows(copy, "keypoints", "image_id") == keypoints
        assert table_rows(copy, "descriptors", "image_id") == descriptors
    # the shared database was never matched into
    assert table_rows(shared, "matches", "pair_id") == []
    # a rerun reuses both rows and extracts nothing
    before = shared.stat().st_mtime_ns
    again = execute_variants(plan_variants(resolve_variant_input(capture, None, None), params, settings, output))
    assert again.summary["reused"] == ["exhaustive", "sequential"] and again.summary["computed"] == []
    assert shared.stat().st_mtime_ns == before
    # exhaustive: every pair; sequential: exactly what COLMAP's sequential matcher gives with that overlap
    names = sorted(p.name for p in (capture / "images").iterdir())
    every = {(a, b) for i, a in enumerate(names) for b in names[i + 1:]}
    assert matched_pairs(output / "levels" / "exhaustive" / "mapped" / "database.db") == every
    direct = tmp_path / "direct.db"
    direct.write_bytes(shared.read_bytes())
    pycolmap.match_sequential(direct, pairing_options=sequential_pairing(variants[1]), device=pycolmap.Device.cpu)
    sequential = matched_pairs(output / "levels" / "sequential" / "mapped" / "database.db")
    assert sequential == matched_pairs(direct)
    # COLMAP 4.2's rule (measured): steps 1 .. overlap - 1, plus the quadratic steps 2^k for k < overlap
    steps = set(range(1, 3)) | {2 ** k for k in range(3)}
    assert steps == {1, 2, 4}
    assert sequential == {(names[i], names[i + s]) for i in range(len(names)) for s in steps if i + s < len(names)}
    assert len(sequential) < len(every)


@pytest.mark.slow
def test_two_variant_sweep_on_temple_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    require_data("temple_ring")
    gt = DATA / "temple_ring" / "ground_truth" / "colmap_text"
    grid = write(tmp_path / "grid.toml", '[[variants]]\nname = "baseline"\nmax_num_features = 512\n\n'
                                         '[[variants]]\nname = "strict"\nmax_num_features = 512\nmax_ratio = 0.6\n'
                                         'min_num_inliers = 60\n')
    output = tmp_path / "sweep"
    args = ["sweep", DATA / "temple_ring", "--mode", "variants", "--variants", grid, "--reference", gt,
            "--max-image-size", "320", "--capture", "temple_ring", "-o", output, "-q"]
    run = run_cli(capsys, *args)
    assert run.code == 0, run.stderr
    document = json.loads((output / "sweep.json").read_text())
    rows = document["levels"]
    assert [r["variant"] for r in rows] == ["baseline", "strict"] and all(r["level"] is None for r in rows)
    for row in rows:
        assert row["mode"] == "variants" and row["n_database_images"] == 19
        assert row["status"] == "ok", row["reason"]
        assert 0 < row["true_mAA"] <= row["registration_rate"] <= 1
        assert row["confidence"] is not None and row["error_source"] == "reference"
        assert row["gnss_mAA"] is None and "cv_residual_m" in row["truth_reason"]
        assert (output / row["workspace"] / "sparse").is_dir()
    assert rows[1]["features_reused"] is True and rows[1]["extract_s"] == 0
    # stats reads the table as a variant table
    stats = run_cli(capsys, "stats", output / "sweep.csv", "--json", "-")
    assert stats.code == 0, stats.stderr
    summary = stats.json()["summary"]
    assert summary["kind"] == "variants" and summary["truth"] == {"temple_ring": "true_mAA"}
    # --reevaluate re-scores the kept models without mapping again
    model = next((output / rows[0]["workspace"] / "sparse").iterdir()) / "images.bin"
    mapped_at = model.stat().st_mtime_ns
    run = run_cli(capsys, *args, "--reevaluate")
    assert run.code == 0, run.stderr
    again = json.loads((output / "sweep.json").read_text())
    assert again["summary"]["computed"] == ["baseline", "strict"]
    assert model.stat().st_mtime_ns == mapped_at
    for old, new in zip(rows, again["levels"], strict=True):
        assert new["map_s"] == old["map_s"] and new["true_mAA"] == old["true_mAA"]
        assert new["confidence"] == old["confidence"]


def test_workers_give_the_same_rows_as_one_process(tmp_path: Path) -> None:
    from colmap_holdout.io.parallel import make_executor

    capture = small_image_folder(tmp_path, 5)
    variants = (Variant(name="a", max_num_features=256), Variant(name="b", max_num_features=256, max_ratio=0.7))
    params = SweepParameters(mode="variants", levels=(), seed=0)
    settings = VariantSettings(variants, max_image_size=320)
    source = resolve_variant_input(capture, None, None)
    inline = execute_variants(plan_variants(source, params, settings, tmp_path / "inline"))
    pooled = execute_variants(plan_variants(source, params, settings, tmp_path / "pooled"), make_executor(2))
    assert pooled.summary["executor"] != inline.summary["executor"]
    keys = ("variant", "status", "n_registered", "confidence", "median_rot_err_deg", "features", "features_reused")
    assert [{k: r[k] for k in keys} for r in pooled.rows] == [{k: r[k] for k in keys} for r in inline.rows]


def test_camera_setup_comes_from_the_workspace_database(temple_workspace: Path) -> None:
    camera = camera_setup(temple_workspace / "database.db")
    assert (camera.camera_model, camera.single_camera, camera.max_image_size, camera.source) == (
        "SIMPLE_RADIAL", True, 640, "database")
    assert camera_setup(temple_workspace / "database.db", 320).max_image_size == 320
    assert camera_setup(None) == camera_setup(temple_workspace / "absent.db")
    assert (camera_setup(None).camera_model, camera_setup(None).max_image_size) == ("SIMPLE_RADIAL", 3200)


def test_a_variant_with_no_model_scores_zero_in_the_truth_columns_others_have() -> None:
    from colmap_holdout.experiments.variant_sweep import fill_failure_truth

    rows = [{"status": "ok", "true_mAA": 0.8, "gnss_mAA": None, "reason": None},
            {"status": "no_model", "true_mAA": None, "gnss_mAA": None, "reason": "mapping: no model"}]
    fill_failure_truth(rows)
    assert rows[1]["true_mAA"] == 0.0 and "every database image fails" in rows[1]["reason"]
    assert rows[1]["gnss_mAA"] is None  # no row has it: it is not invented
    assert rows[0]["true_mAA"] == 0.8


def test_a_model_with_no_measured_truth_is_a_failure_and_nothing_is_raised() -> None:
    from colmap_holdout.experiments.true_quality import COUNTED_FAILURE
    from colmap_holdout.experiments.variant_sweep import fill_failure_truth

    def row(status: str, registered: int | None, true: float | None, gnss: float | None) -> dict[str, object]:
        return {"status": status, "n_registered": registered, "true_mAA": true, "gnss_mAA": gnss,
                "error_m": None, "reason": None, "truth_reason": "no alignment: no true quality"}

    rows = [row("ok", 18, 0.7, 0.4), row("no_error", 3, None, None), row("ok", 18, 0.0, None),
            row("failed", 12, None, None), row("failed", None, None, None)]
    fill_failure_truth(rows)
    measured, unaligned, zero, crashed, lost = rows
    # measured values are never replaced (0.0 included); error_m is never filled (0.0 would be its best)
    assert (measured["true_mAA"], measured["gnss_mAA"], zero["true_mAA"]) == (0.7, 0.4, 0.0)
    assert all(r["error_m"] is None for r in rows)
    # a model with no measured truth, or whose evaluation failed, is 0.0 in both columns the capture has
    for failed in (unaligned, crashed):
        assert (failed["true_mAA"], failed["gnss_mAA"]) == (0.0, 0.0)
        assert failed["truth_reason"].startswith("no alignment: no true quality; true_mAA: " + COUNTED_FAILURE)
        assert "gnss_mAA: " + COUNTED_FAILURE in failed["truth_reason"]
    assert zero["gnss_mAA"] == 0.0
    # a row whose build was lost (no model count) is not invented either
    assert (lost["true_mAA"], lost["gnss_mAA"]) == (None, None)
    # with --reference, true_mAA is the capture's truth even when no variant could be aligned
    alone = [row("no_error", 3, None, None)]
    fill_failure_truth(alone)
    assert alone[0]["true_mAA"] is None
    fill_failure_truth(alone, reference=True)
    assert (alone[0]["true_mAA"], alone[0]["gnss_mAA"]) == (0.0, None)


def test_levels_do_not_apply_to_variants(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "sweep", TEMPLE_IMAGES.parent, "--mode", "variants", "--levels", "1,2", "-o", tmp_path / "o")
    assert_one_line_error(run)
    assert "--variants FILE" in run.stderr and not (tmp_path / "o").exists()
    run = run_cli(capsys, "sweep", TEMPLE_IMAGES.parent, "--mode", "sparsity", "--reevaluate", "-o", tmp_path / "o")
    assert_one_line_error(run)
