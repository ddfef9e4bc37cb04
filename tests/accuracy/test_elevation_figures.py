"""States, NVA/VVA figures, warnings and verdicts of the elevation test (SPEC "Each checkpoint on each surface" on).

Every figure is compared with a direct numpy computation written here; every warning
with its code and, where SPEC gives it, its exact wording.
"""

from __future__ import annotations

import math

import elevation_scenes as scenes
import numpy as np
import pytest

from colmap_holdout.accuracy.elevation import (
    FAIL,
    PASS,
    UNVERIFIED,
    CoordinatePrecision,
    ElevationSettings,
    SurfaceCheckpoints,
    SurfaceHeights,
    SurfaceInfo,
    dz_figures,
    evaluate_surface,
    float32_step,
    products_verdict,
    surface_verdict,
    tin_heights,
)
from colmap_holdout.accuracy.elevation.result import CLOUD, POINTS3D

SPEC_ENTRY_KEYS = {"surface", "kind", "path", "frame", "verdict", "warnings", "warning_codes", "n_measured",
                   "n_no_surface", "n_steep", "n_excluded", "n_control", "coordinate_resolution_m", "rmse_all_m",
                   "nva", "vva"}
NVA_KEYS = {"n", "mean_m", "std_m", "rmse_m", "nmad_m", "max_abs_m", "p95_abs_m", "nva_95_m", "product_rmse_m"}
ROW_KEYS = {"surface", "name", "e", "n", "z_survey", "z_surface", "dz_m", "code", "state", "reason", "slope",
            "n_used", "vegetated"}
OFFSET_TEXT = ("every point sits 10.1 m below: a constant offset, as from ellipsoidal against geoid heights, a wrong "
               "vertical datum, or the depth trade of 3D points")
INFO = SurfaceInfo("cloud.laz", CLOUD, None, "EPSG:32633")


def given_heights(dz: list[float], slopes: list[float] | None = None, reasons: list[str | None] | None = None
                  ) -> tuple[SurfaceCheckpoints, SurfaceHeights]:
    """Checkpoints at height 100 and a surface at 100 + dz (NaN where a reason is given)."""
    count = len(dz)
    reasons = reasons or [None] * count
    z_surface = np.array([100.0 + d if r is None else math.nan for d, r in zip(dz, reasons, strict=True)])
    points = SurfaceCheckpoints(tuple(f"p{i}" for i in range(count)), np.arange(count, dtype=float),
                                np.zeros(count), np.full(count, 100.0), (None,) * count)
    heights = SurfaceHeights(z_surface, np.array(slopes or [0.01] * count), np.full(count, 3, dtype=np.int64),
                             tuple(reasons), (None,) * count)
    return points, heights


def direct_figures(dz: np.ndarray, vertical: float | None, nva: bool) -> dict[str, float | int | None]:
    rmse = float(np.sqrt(np.mean(dz ** 2)))
    figures: dict[str, float | int | None] = {
        "n": len(dz), "mean_m": float(np.mean(dz)), "std_m": float(np.std(dz, ddof=1)), "rmse_m": rmse,
        "nmad_m": 1.4826 * float(np.median(np.abs(dz - np.median(dz)))), "max_abs_m": float(np.max(np.abs(dz))),
        "p95_abs_m": float(np.percentile(np.abs(dz), 95)),
        "product_rmse_m": math.sqrt(rmse ** 2 + vertical ** 2) if vertical is not None else None}
    if nva:
        figures["nva_95_m"] = 1.96 * rmse
    return figures


def test_every_figure_equals_a_direct_computation() -> None:
    cloud = scenes.cloud(scenes.plane())
    xy, z, offsets = scenes.checkpoints(scenes.plane())
    codes = tuple("VVA" if i % 5 == 0 else "tree" if i % 7 == 0 else "ROAD" for i in range(40))
    points = SurfaceCheckpoints(tuple(f"cp{i:02d}" for i in range(40)), xy[:, 0], xy[:, 1], z, codes)
    settings = ElevationSettings(vertical_tolerance_m=0.1, checkpoint_vertical_m=0.02,
                                 vegetated_codes=frozenset({"TREE"}))
    result = evaluate_surface(INFO, points, tin_heights(cloud, xy), settings)
    vegetated = np.array([c in ("VVA", "tree") for c in codes])
    entry = result.to_dict()
    assert SPEC_ENTRY_KEYS <= set(entry) and set(entry) - SPEC_ENTRY_KEYS == {"verdict_reason", "notes"}
    assert set(entry["nva"]) == NVA_KEYS and set(entry["vva"]) == NVA_KEYS - {"nva_95_m"}
    for key, expected in direct_figures(offsets[~vegetated], 0.02, nva=True).items():
        assert entry["nva"][key] == pytest.approx(expected, abs=1e-6), key
    for key, expected in direct_figures(offsets[vegetated], 0.02, nva=False).items():
        assert entry["vva"][key] == pytest.approx(expected, abs=1e-6), key
    assert entry["nva"]["n"] + entry["vva"]["n"] == entry["n_measured"] == 40
    assert entry["rmse_all_m"] == pytest.approx(float(np.sqrt(np.mean(offsets ** 2))), abs=1e-6)
    rows = result.point_rows()
    assert all(set(row) - {"note"} == ROW_KEYS for row in rows)
    assert [row["vegetated"] for row in rows] == vegetated.tolist()
    assert rows[3]["dz_m"] == pytest.approx(offsets[3], abs=1e-6) and rows[3]["z_survey"] == z[3]
    assert rows[3]["dz_m"] == pytest.approx(rows[3]["z_surface"] - rows[3]["z_survey"], abs=1e-12)
    assert result.notes and "non-vegetated" in result.notes[0]


def test_figures_of_one_point_and_of_none() -> None:
    one = dz_figures(np.array([-0.04]))
    assert (one.n, one.mean_m, one.std_m, one.rmse_m, one.max_abs_m) == (1, -0.04, None, 0.04, 0.04)
    none = dz_figures(np.array([]), checkpoint_vertical_m=0.01, legacy_95=False).to_dict()
    assert none == dict.fromkeys(NVA_KEYS - {"nva_95_m"}) | {"n": 0}


def test_states_follow_specs_order() -> None:
    dz = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
    reasons: list[str | None] = ["outside the grid", None, None, "no data", None, None]
    points, heights = given_heights(dz, slopes=[0.0, 0.5, 0.5, 0.0, 0.2, 0.05], reasons=reasons)
    points = SurfaceCheckpoints(points.names, points.e, points.n, points.z, points.codes,
                                control=frozenset({"p0", "p1"}))
    settings = ElevationSettings(vertical_tolerance_m=0.1, excluded=frozenset({"p2"}))
    result = evaluate_surface(INFO, points, heights, settings)
    assert [row.state for row in result.rows] == ["control", "control", "excluded", "no_surface", "steep",
                                                   "measured"]
    assert [row.reason for row in result.rows] == ["outside the grid", None, None, "no data", None, None]
    assert (result.n_control, result.n_excluded, result.n_no_surface, result.n_steep, result.n_measured) == \
        (2, 1, 1, 1, 1)
    assert result.rows[2].dz_m == pytest.approx(0.03)  # an excluded blunder keeps its dz in the table
    assert result.nva.n == 1 and result.nva.mean_m == pytest.approx(0.06)
    assert result.rmse_all_m == pytest.approx(math.sqrt((0.05 ** 2 + 0.06 ** 2) / 2))


def test_warnings_carry_their_codes_and_specs_wording() -> None:
    rng = np.random.default_rng(3)
    dz = (-10.1 + rng.normal(0, 0.01, 31)).tolist()
    points, heights = given_heights(dz)
    fused = CoordinatePrecision("fused.ply", float32_step(5_188_176), 5_188_176, "float32")
    settings = ElevationSettings(vertical_tolerance_m=0.1, checkpoint_vertical_m=0.06)
    result = evaluate_surface(SurfaceInfo("fused.ply", CLOUD, None, "model", precision=fused), points, heights,
                              settings)
    assert len(result.warnings) == len(result.warning_codes)
    texts = dict(zip(result.warning_codes, result.warnings, strict=True))
    assert texts["constant_offset"] == OFFSET_TEXT
    assert texts["float32_resolution"] == "fused.ply stores float32 coordinates up to 5,188,176: steps of 0.5 m"
    assert "systematic_bias" in texts and "checkpoint_accuracy" in texts and "few_points" not in texts
    assert result.warning_codes.count("blunder") == 31 and "p7" in result.warnings[result.warning_codes.index(
        "blunder") + 7]
    assert result.coordinate_resolution_m == 0.5 and result.verdict == FAIL
    assert float32_step(5_188_176) == 0.5 and float32_step(1000.0) == pytest.approx(6.103515625e-05)


def test_few_points_steep_share_and_low_measured_share() -> None:
    points, heights = given_heights([0.01] * 20, slopes=[0.01] * 17 + [0.3] * 3)
    result = evaluate_surface(INFO, points, heights, ElevationSettings(vertical_tolerance_m=0.1))
    assert result.warning_codes == ("few_points", "steep_share")
    assert result.verdict == PASS
    reasons: list[str | None] = [None] * 4 + ["too few points"] * 6
    sparse_points, sparse = given_heights([0.01] * 10, reasons=reasons)
    low = evaluate_surface(INFO, sparse_points, sparse, ElevationSettings(vertical_tolerance_m=0.1))
    assert "low_measured_share" in low.warning_codes
    assert low.verdict == UNVERIFIED and "4 measured NVA points of 10" in low.verdict_reason
    outside = SurfaceInfo("cloud.laz", CLOUD, None, "EPSG:32633", extent=(0.0, -1.0, 3.5, 1.0))
    inside_only = evaluate_surface(outside, sparse_points, sparse, ElevationSettings(vertical_tolerance_m=0.1))
    # the six without surface lie outside the extent: 4 of the 4 inside are measured
    assert "low_measured_share" not in inside_only.warning_codes and inside_only.verdict == PASS
    assert {row.reason for row in inside_only.rows[4:]} == {"outside the product's extent"}


@pytest.mark.parametrize(("dz", "vertical", "low_share", "verdict"), [
    ([0.05, -0.05, 0.05], None, False, PASS),
    ([0.15, -0.15, 0.15], None, False, FAIL),
    ([0.05, -0.05, 0.05], 0.09, False, FAIL),  # the product RMSE sqrt(0.05^2 + 0.09^2) is beyond 0.1
    ([0.05, 0.05], None, False, UNVERIFIED),
    ([0.2, 0.2], None, False, FAIL),
    ([], None, False, UNVERIFIED),
    ([0.05] * 5, None, True, UNVERIFIED),
    ([0.2] * 5, None, True, FAIL),  # too few points never make a failure pass
])
def test_surface_verdicts(dz: list[float], vertical: float | None, low_share: bool, verdict: str) -> None:
    figures = dz_figures(np.array(dz), vertical)
    found, reason = surface_verdict(figures, 0.1, 10, low_share)
    assert found == verdict
    assert "of 10" in reason
    if not dz:
        assert reason == "no measured NVA checkpoint (0 of 10)"


def test_the_products_rule() -> None:
    assert products_verdict([PASS, PASS]) == PASS
    assert products_verdict([PASS, UNVERIFIED]) == UNVERIFIED
    assert products_verdict([UNVERIFIED, FAIL, PASS]) == FAIL
    assert products_verdict([]) == UNVERIFIED


def test_points3d_result_is_named_and_kinded() -> None:
    points, heights = given_heights([0.01, 0.02, 0.03])
    entry = evaluate_surface(SurfaceInfo("points3D", POINTS3D, None, "camera GNSS (ENU)"), points, heights,
                             ElevationSettings(vertical_tolerance_m=0.1)).to_dict()
    assert (entry["surface"], entry["kind"], entry["path"], entry["verdict"]) == ("points3D", "points3D", None, PASS)
    assert entry["coordinate_resolution_m"] is None
