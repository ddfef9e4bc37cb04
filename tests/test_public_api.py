"""What a notebook imports from ``colmap_holdout`` works, and importing the package stays cheap."""

from __future__ import annotations

import subprocess
import sys

import colmap_holdout
from colmap_holdout.sample import sample_workspace


def test_every_public_name_resolves() -> None:
    for name in colmap_holdout.__all__:
        assert getattr(colmap_holdout, name) is not None, name


def test_a_notebook_scores_the_sample_through_the_package() -> None:
    from colmap_holdout import ScoreParameters, load_workspace, score_workspace

    result = score_workspace(load_workspace(sample_workspace()), ScoreParameters())
    assert result.summary["confidence"] == 1.0
    assert result.summary["n_held_out"] == 2 and result.summary["n_trusted_points"] == 2046


def test_importing_the_package_loads_no_computation() -> None:
    code = "import sys, colmap_holdout; print(sorted(m for m in ('pycolmap', 'numpy', 'click') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_an_unknown_name_is_an_attribute_error() -> None:
    try:
        colmap_holdout.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:
        raise AssertionError("no AttributeError")
