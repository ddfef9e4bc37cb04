"""DerSimonian-Laird pooling with I^2 and HKSJ: by hand, against statsmodels, and the paper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from statsmodels.stats.meta_analysis import combine_effects

from colmap_holdout.experiments.stats.meta import dersimonian_laird

#: The paper's five captures (continuous median rot_err vs RTK error): r and n per capture.
PAPER_R = [0.98, 0.27, 0.07, -0.15, -0.57]
PAPER_N = [5, 9, 10, 8, 8]


def dl_by_hand(rs: list[float], ns: list[int]) -> dict[str, float]:
    """The DerSimonian-Laird formulas written out (Borenstein et al. 2009, ch. 12 and 16)."""
    z = [math.atanh(r) for r in rs]
    w = [n - 3.0 for n in ns]
    k = len(rs)
    z_fe = sum(wi * zi for wi, zi in zip(w, z, strict=True)) / sum(w)
    q = sum(wi * (zi - z_fe) ** 2 for wi, zi in zip(w, z, strict=True))
    c = sum(w) - sum(wi * wi for wi in w) / sum(w)
    tau2 = max(0.0, (q - (k - 1)) / c)
    w_re = [1.0 / (1.0 / wi + tau2) for wi in w]
    z_re = sum(wi * zi for wi, zi in zip(w_re, z, strict=True)) / sum(w_re)
    se = math.sqrt(1.0 / sum(w_re))
    # Hartung-Knapp: weighted residual variance, t with k - 1 df
    var_hk = sum(wi * (zi - z_re) ** 2 for wi, zi in zip(w_re, z, strict=True)) / ((k - 1) * sum(w_re))
    t = stats.t.ppf(0.975, k - 1)
    return {"re_r": math.tanh(z_re), "low": math.tanh(z_re - 1.959964 * se), "high": math.tanh(z_re + 1.959964 * se),
            "hk_low": math.tanh(z_re - t * math.sqrt(var_hk)), "hk_high": math.tanh(z_re + t * math.sqrt(var_hk)),
            "i2": max(0.0, (q - (k - 1)) / q), "tau2": tau2, "q": q}


def test_three_studies_match_the_formulas_by_hand() -> None:
    rs, ns = [0.6, 0.1, 0.45], [20, 30, 15]
    pool = dersimonian_laird(rs, ns)
    hand = dl_by_hand(rs, ns)
    assert hand["tau2"] > 0  # a heterogeneous example: the random-effects branch
    assert pool.re_r == pytest.approx(hand["re_r"], rel=1e-9)
    assert pool.re_ci == pytest.approx((hand["low"], hand["high"]), rel=1e-6)
    assert pool.hksj_ci == pytest.approx((hand["hk_low"], hand["hk_high"]), rel=1e-9)
    assert pool.i2 == pytest.approx(hand["i2"]) and pool.tau2 == pytest.approx(hand["tau2"])


def test_matches_statsmodels_combine_effects_output() -> None:
    rs, ns = [0.6, 0.1, 0.45], [20, 30, 15]
    z = np.arctanh(rs)
    result = combine_effects(z, 1.0 / (np.array(ns) - 3.0), method_re="dl")
    pool = dersimonian_laird(rs, ns)
    assert pool.re_r == pytest.approx(math.tanh(result.mean_effect_re))
    assert pool.re_ci == pytest.approx(tuple(np.tanh(result.conf_int(use_t=False)[1])))
    assert pool.hksj_ci == pytest.approx(tuple(np.tanh(result.conf_int(use_t=True)[3])))
    assert pool.i2 == pytest.approx(result.i2) and pool.q == pytest.approx(result.q)


def test_homogeneous_studies_truncate_tau2_to_zero() -> None:
    rs, ns = [0.30, 0.32, 0.31], [40, 50, 45]  # Q < k - 1: statsmodels' raw tau^2 is negative
    z = np.arctanh(rs)
    with np.errstate(invalid="ignore"):
        raw = combine_effects(z, 1.0 / (np.array(ns) - 3.0), method_re="dl")
    assert raw.tau2 < 0
    pool = dersimonian_laird(rs, ns)
    hand = dl_by_hand(rs, ns)
    assert pool.tau2 == 0.0 and pool.i2 == 0.0
    assert pool.re_r == pytest.approx(math.tanh(raw.mean_effect_fe)) == pytest.approx(hand["re_r"])
    assert pool.re_ci == pytest.approx((hand["low"], hand["high"]), rel=1e-6)
    assert pool.hksj_ci == pytest.approx((hand["hk_low"], hand["hk_high"]), rel=1e-9)


def test_reproduces_the_papers_random_effects_pool() -> None:
    # k = 5: r_RE = +0.23, 95% CI [-0.45, +0.75], I^2 = 69%, HKSJ [-0.76, +0.90]
    pool = dersimonian_laird(PAPER_R, PAPER_N)
    assert pool.re_r == pytest.approx(0.23, abs=0.005)
    assert pool.re_ci == pytest.approx((-0.45, 0.75), abs=0.005)
    assert pool.i2 == pytest.approx(0.69, abs=0.005)
    assert pool.hksj_ci == pytest.approx((-0.76, 0.90), abs=0.005)
    # k = 4 (without GUT): r_RE = -0.08, CI [-0.45, +0.32], I^2 = 0%
    four = dersimonian_laird(PAPER_R[1:], PAPER_N[1:])
    assert four.re_r == pytest.approx(-0.08, abs=0.005)
    assert four.re_ci == pytest.approx((-0.45, 0.32), abs=0.005)
    assert four.i2 == 0.0


def test_needs_two_captures() -> None:
    with pytest.raises(ValueError):
        dersimonian_laird([0.5], [10])
