"""The bad-input corpus (tests/bad_inputs/): exit 2, one line, no output, inputs untouched."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import pytest
from bad_inputs.cases import CASES, FILES, Case
from helpers import assert_one_line_error, run_cli

EXPECTED = {
    'score_missing_path': 'workspace not found',
    'score_empty_folder': 'not a COLMAP workspace',
    'score_no_model_in_sparse': 'no COLMAP model in',
    'score_truncated_images_bin': 'cannot read model',
    'score_garbage_points_bin': 'truncated or corrupt model file',
    'score_garbage_cameras_bin': 'cannot read model',
    'score_garbage_text_model': 'cannot read model',
    'score_empty_model': 'the model has no registered images',
    'score_duplicate_image_names': 'the model registers image name',
    'score_foreign_sqlite': 'not a COLMAP database',
    'score_not_sqlite': 'not an SQLite database',
    'score_wrong_schema_version': 'cannot read images from',
    'score_unknown_holdout': 'held-out image',
    'score_empty_holdout_list': '--holdout-list',
    'score_fraction_out_of_range': 'Invalid value for',
    'score_bad_thresholds': 'Invalid value: not a comma-separated list of numbers',
    'score_existing_output': 'output exists',
    'align_gnss_malformed_row': '--gnss gnss_malformed_row.txt line 2: not a number in',
    'align_gnss_unknown_name': '--gnss gnss_unknown_name.txt line 2: unknown image',
    'align_gnss_nan': '--gnss gnss_nan.txt line 2: non-finite coordinate',
    'align_gnss_out_of_range': '--gnss gnss_out_of_range.txt line 2: latitude 95.0 / longitu',
    'align_gnss_duplicate_name': '--gnss gnss_duplicate_name.txt line 2: image',
    'align_gnss_too_few_common': 'only 2 of 20 registered images have a GNSS position',
    'align_gnss_empty': '--gnss',
    'align_unknown_epsg': '--crs: unknown coordinate reference system',
    'align_images_without_exif': 'only 0 of 20 registered images have a GNSS position',
    'align_malformed_xmp': 'image camera000001_frame000000.png: malformed XMP',
    'align_xmp_xxe': 'image camera000001_frame000000.png: XMP refused',
    'align_xmp_billion_laughs': 'image camera000001_frame000000.png: XMP refused',
    'align_gcp_malformed': '--gcps gcp_malformed.txt line 3: not a number in',
    'align_gcp_unknown_crs': '--gcps gcp_unknown_crs.txt line 1: unknown coordinate refere',
    'align_gcp_nan': '--gcps gcp_nan.txt line 2: non-finite value',
    'align_gcp_empty': '--gcps',
    'align_gcp_latitude_first': 'coordinate (46.842683024, -91.99390646) is out of range: the columns must be longi',
    'subsample_every_zero': '--every must be at least 1, got 0',
    'subsample_offset_too_big': '--offset must be in [0, --every), got 5 with --every 2',
    'subsample_empty_folder': 'database not found',
    'subsample_not_sqlite': 'not an SQLite database',
    'corrupt_fraction_too_big': '--fraction must be between 0 and 1, got 1.5',
    'corrupt_foreign_sqlite': 'not a COLMAP database',
    'corrupt_existing_output': 'output exists',
    'corrupt_no_two_view_geometries': 'the database has no verified two-view geometries',
    'corrupt_truncated_inlier_blobs': 'is corrupt (',
    'remap_no_two_view_geometries': 'the database has no verified two-view geometries',
    'remap_wrong_schema_version': 'cannot read images from',
    'stats_missing_column': 'stats_missing_column.csv: no column',
    'stats_non_numeric': 'is not numeric',
    'stats_empty_table': 'empty table',
    'graph_not_sqlite': 'not an SQLite database',
    'graph_foreign_sqlite': 'not a COLMAP database',
}


def snapshot(*roots: Path) -> dict[Path, str]:
    """sha256 of every file below the roots."""
    return {path: hashlib.sha256(path.read_bytes()).hexdigest()
            for root in roots if root.exists() for path in sorted(root.rglob("*")) if path.is_file()}


def test_corpus_is_large_enough() -> None:
    assert len(CASES) >= 30
    assert len({case.args[0] for case in CASES}) >= 6
    assert len({case.name for case in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_bad_input(case: Case, capsys: pytest.CaptureFixture[str],
                   synthetic_workspace: Callable[..., Path], tmp_path: Path) -> None:
    workspace = synthetic_workspace(20, 200)
    case.setup(workspace)
    output = tmp_path / "out"
    args = [a.format(ws=workspace, files=FILES, out=output) for a in case.args]
    before = snapshot(tmp_path, FILES)
    run = run_cli(capsys, *args)
    assert_one_line_error(run)
    assert EXPECTED[case.name] in run.stderr, run.stderr
    assert "np." not in run.stderr, f"numpy's repr in a message: {run.stderr}"  # np.float64(46.8), np.int64(3)
    assert snapshot(tmp_path, FILES) == before, "an input changed or an output was left behind"
    assert not [p for p in tmp_path.rglob("*") if p.name.startswith(".") and "partial" in p.name]
