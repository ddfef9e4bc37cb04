"""``colmap-holdout plot``: valid, non-trivial PNG figures, and honest handling of odd input."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from helpers import assert_one_line_error, run_cli

from colmap_holdout.experiments.plot import FIGURES, plot_tables
from colmap_holdout.experiments.stats.table import load_captures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TABLE = ("level,confidence,median_rot_err_deg,error_m\n"
         "1,1.0,0.010,0.5\n2,1.0,0.012,0.9\n3,1.0,0.020,2.5\n4,0.9,0.040,9.0\n5,1.0,0.030,20.9\n6,,0.05,\n")


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (and check the signature)."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return int(width), int(height)


@pytest.fixture
def tables(tmp_path: Path) -> list[Path]:
    first = tmp_path / "siteA.csv"
    first.write_text(TABLE)
    second = tmp_path / "siteB.csv"
    second.write_text(TABLE.replace(",0.5\n", ",0.0\n"))  # a zero error cannot sit on the log axis
    return [first, second]


def test_writes_both_figures(capsys: pytest.CaptureFixture[str], tables: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "figures"
    run = run_cli(capsys, "plot", *tables, "--output", out)
    assert run.code == 0, run.stderr
    for figure in FIGURES:
        path = out / figure.filename
        assert path.stat().st_size > 10_000
        width, height = png_size(path)
        assert (width, height) == (960, 660)
    assert "(9 points, 3 row(s) not shown)" in run.stdout
    assert sorted(p.name for p in out.iterdir()) == sorted(f.filename for f in FIGURES)  # no temporary files


def test_counts_what_it_cannot_show(tables: list[Path], tmp_path: Path) -> None:
    drawn = plot_tables(load_captures(tables), tmp_path)
    assert [(d.n_points, d.n_left_out) for d in drawn] == [(9, 3), (9, 3)]


def test_existing_figures_need_force(capsys: pytest.CaptureFixture[str], tables: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "figures"
    assert run_cli(capsys, "plot", *tables, "-o", out, "-q").code == 0
    before = (out / FIGURES[0].filename).stat().st_mtime_ns
    assert_one_line_error(run_cli(capsys, "plot", *tables, "-o", out))
    assert (out / FIGURES[0].filename).stat().st_mtime_ns == before
    assert run_cli(capsys, "plot", *tables, "-o", out, "--force", "-q").code == 0


def test_skips_a_figure_whose_column_is_absent(tmp_path: Path) -> None:
    table = tmp_path / "t.csv"
    table.write_text("median_rot_err_deg,error_m\n0.01,1\n0.02,3\n")
    drawn = plot_tables(load_captures([table]), tmp_path)
    assert [d.path.name for d in drawn] == ["rot_err_vs_error.png"]


def test_bad_input(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    table = tmp_path / "t.csv"
    table.write_text("level,n_models\n1,1\n")
    run = run_cli(capsys, "plot", table, "-o", tmp_path / "out")
    assert_one_line_error(run)
    assert "none of the plotted columns" in run.stderr
    table.write_text("confidence,error_m\n1,0\n1,-2\n")
    run = run_cli(capsys, "plot", table, "-o", tmp_path / "out2")
    assert_one_line_error(run)
    assert "nothing to plot" in run.stderr
    assert_one_line_error(run_cli(capsys, "plot", tmp_path / "absent.csv", "-o", tmp_path / "out3"))
    assert_one_line_error(run_cli(capsys, "plot", table, "-o", tmp_path / "no" / "such" / "folder"))


def test_help_has_examples(capsys: pytest.CaptureFixture[str]) -> None:
    run = run_cli(capsys, "plot", "--help")
    assert run.code == 0 and "Examples:" in run.stdout
