"""Power of a correlation test against the paper's and Cohen's values."""

from __future__ import annotations

import math

import pytest
from scipy import stats

from colmap_holdout.experiments.stats.power import min_detectable_r, n_for_r


def test_min_detectable_r_at_n_35() -> None:
    assert min_detectable_r(35) == pytest.approx(0.46, abs=0.005)


def test_n_for_r_0_3() -> None:
    assert n_for_r(0.3) == 85
    assert n_for_r(-0.3) == 85


def test_per_site_resolution_matches_the_paper() -> None:
    # "Per site (n = 8-10) only |rho| >~ 0.8 is resolvable"
    assert 0.75 < min_detectable_r(10) < min_detectable_r(8) < 0.9  # type: ignore[operator]


def test_matches_the_closed_form_fisher_z_approximation() -> None:
    z = stats.norm.ppf(0.975) + stats.norm.ppf(0.8)
    assert min_detectable_r(50) == pytest.approx(math.tanh(z / math.sqrt(47)), abs=1e-4)


def test_undefined_below_four() -> None:
    assert min_detectable_r(3) is None
