"""The shape of the camera residuals: planted faults on a synthetic lawnmower flight, read back with their size.

Each scene is a survey flight in ENU metres (flight lines flown in opposite directions,
a turn between them), the camera centres are the true positions through the inverse of a
known similarity, and the GNSS positions are the true ones plus seeded noise plus the
planted fault. The residuals are those of the real consensus fit (pycolmap LO-RANSAC and
least-squares refits), as ``align`` computes them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from test_align import TRUE_ROTATION, TRUE_SCALE, TRUE_TRANSLATION

from colmap_holdout.accuracy.cameras.consensus import consensus_fit
from colmap_holdout.accuracy.cameras.shapes import (
    ORDER_NAME,
    ORDER_TIME,
    ResidualShapes,
    capture_order,
    is_smooth,
    lag1_autocorr,
    residual_shapes,
    shape_warnings,
    slope_through_origin,
    slope_with_intercept,
)

SPEED_M_S = 12.0
INTERVAL_S = 2.0
LINES, PER_LINE = 6, 12
LINE_SPACING_M = 50.0
TURN_S = 20.0
HEIGHT_M = 80.0


@dataclass(frozen=True)
class Flight:
    """True positions, capture times, per-image velocity and image names of a lawnmower flight."""

    names: list[str]
    enu: np.ndarray
    times: np.ndarray
    velocity: np.ndarray

    @property
    def rho2(self) -> np.ndarray:
        """Squared horizontal distance from the centroid, over its maximum (0 at the centre, 1 at the edge)."""
        rho2 = np.sum((self.enu[:, :2] - self.enu[:, :2].mean(axis=0)) ** 2, axis=1)
        return rho2 / rho2.max()


def lawnmower() -> Flight:
    """LINES lines of PER_LINE images, SPEED_M_S along east then back west, INTERVAL_S apart, a turn between."""
    enu, times, velocity = [], [], []
    t = 0.0
    for line in range(LINES):
        direction = 1.0 if line % 2 == 0 else -1.0
        for k in range(PER_LINE):
            along = k if direction > 0 else PER_LINE - 1 - k
            enu.append([along * SPEED_M_S * INTERVAL_S, line * LINE_SPACING_M, HEIGHT_M])
            velocity.append([direction * SPEED_M_S, 0.0, 0.0])
            times.append(t)
            t += INTERVAL_S
        t += TURN_S
    names = [f"IMG_{1000 + i}.JPG" for i in range(len(enu))]
    return Flight(names, np.array(enu), np.array(times), np.array(velocity))


def model_centres(true_enu: np.ndarray) -> np.ndarray:
    """Camera centres in model units: the true positions through the inverse of the known similarity."""
    return ((true_enu - TRUE_TRANSLATION) @ TRUE_ROTATION) / TRUE_SCALE


def shapes_of(flight: Flight, gnss: np.ndarray, threshold_m: float, seed: int = 42,
              model_offset: np.ndarray | None = None, times: bool = True) -> tuple[ResidualShapes, np.ndarray]:
    """The consensus fit of the model to ``gnss`` and the shapes of its residuals; also the outlier mask."""
    true_model = flight.enu + (model_offset if model_offset is not None else 0.0)
    consensus = consensus_fit(model_centres(true_model), gnss, threshold_m, seed)
    assert consensus.vectors is not None
    outliers = ~consensus.inliers
    shapes = residual_shapes(flight.names, consensus.vectors, gnss, list(flight.times) if times else None, outliers)
    return shapes, outliers


def noise(n: int, sigma: float, seed: int) -> np.ndarray:
    """Seeded Gaussian GNSS noise, per axis."""
    return np.random.default_rng(seed).normal(0.0, sigma, size=(n, 3))


def test_tag_delay_on_opposite_lines_is_read_back() -> None:
    flight = lawnmower()
    delay = 0.5  # the tag is the position 0.5 s after the exposure
    gnss = flight.enu + delay * flight.velocity + noise(len(flight.names), 1.0, 3)
    shapes, outliers = shapes_of(flight, gnss, threshold_m=15.0)
    assert not outliers.any()
    assert shapes.order_from == ORDER_TIME
    assert shapes.timing.slope == pytest.approx(delay, abs=0.05)
    assert shapes.timing.significant and abs(shapes.timing.t) > 10
    assert shapes.speed_median_m_s == pytest.approx(SPEED_M_S, rel=0.05)
    assert shapes.antenna_offset_m == pytest.approx(delay * SPEED_M_S, abs=0.6)
    # the end images of the flight have no neighbour on one side: no velocity
    assert shapes.timing.n == len(flight.names) - 2
    summary = shapes.summary()
    warning, = shape_warnings(summary)
    assert warning.startswith(f"the GNSS tags lag the exposures by {summary['timing_offset_s']:.2f} ± ")
    assert "m ahead of the camera along the airframe" in warning
    assert not summary["dome_significant"]


def test_tag_lead_has_the_opposite_sign() -> None:
    flight = lawnmower()
    gnss = flight.enu - 0.3 * flight.velocity + noise(len(flight.names), 1.0, 4)
    shapes, _ = shapes_of(flight, gnss, threshold_m=15.0)
    assert shapes.timing.slope == pytest.approx(-0.3, abs=0.05)
    warning, = shape_warnings(shapes.summary())
    assert "lead the exposures" in warning and "behind the camera" in warning


def test_dome_is_read_back() -> None:
    flight = lawnmower()
    dome = 3.0  # the model's edge sits 3 m higher than its centre (a mis-estimated radial distortion)
    bent = np.zeros_like(flight.enu)
    bent[:, 2] = dome * flight.rho2
    gnss = flight.enu + noise(len(flight.names), 0.2, 5)  # RTK-float-like heights: se(dome_m) ~ 0.08 m
    shapes, outliers = shapes_of(flight, gnss, threshold_m=5.0, model_offset=bent)
    assert not outliers.any()
    assert shapes.dome_m == pytest.approx(dome, abs=0.3)
    assert shapes.dome.t is not None and shapes.dome.t > 3 and shapes.dome.significant
    assert not shapes.timing.significant
    warning, = shape_warnings(shapes.summary())
    assert warning.startswith(f"the block is dome-shaped: its edge sits {shapes.dome_m:.1f} m above GNSS "
                              "relative to its centre")


def test_bowl_is_negative() -> None:
    flight = lawnmower()
    bent = np.zeros_like(flight.enu)
    bent[:, 2] = -2.0 * flight.rho2
    shapes, _ = shapes_of(flight, flight.enu + noise(len(flight.names), 0.2, 6), 5.0, model_offset=bent)
    assert shapes.dome_m == pytest.approx(-2.0, abs=0.3) and shapes.dome.significant
    assert "bowl-shaped: its edge sits" in shape_warnings(shapes.summary())[0]


def test_drift_over_the_first_six_images_is_one_smooth_run() -> None:
    flight = lawnmower()
    gnss = flight.enu + noise(len(flight.names), 0.5, 7)
    converging = [40.0, 32.0, 25.0, 19.0, 14.0, 10.0, 3.0, 1.0]  # a fix still converging after start-up
    gnss[: len(converging), 2] += converging
    shapes, outliers = shapes_of(flight, gnss, threshold_m=5.0)
    assert list(np.flatnonzero(outliers)) == [0, 1, 2, 3, 4, 5]
    run, = shapes.runs
    assert run.smooth and run.names == tuple(flight.names[:6]) and run.start == 0
    assert run.residual_m[0] == pytest.approx(40.0, abs=2.0) and run.residual_m[1] == pytest.approx(10.0, abs=2.0)
    # model minus GNSS: the GNSS sits above the camera, so the vertical residual is negative
    assert run.residual_v_m[0] == pytest.approx(-40.0, abs=2.0) and run.residual_v_m[1] == pytest.approx(-10.0, abs=2.0)
    as_json = run.to_dict()
    assert as_json["first"] == flight.names[0] and as_json["last"] == flight.names[5] and as_json["count"] == 6


def test_unrelated_consecutive_outliers_are_a_run_but_not_smooth() -> None:
    flight = lawnmower()
    gnss = flight.enu + noise(len(flight.names), 0.5, 8)
    gnss[20] += [30.0, 0.0, 0.0]
    gnss[21] += [0.0, -25.0, 5.0]
    gnss[22] += [-20.0, 10.0, -8.0]
    gnss[40] += [0.0, 0.0, 30.0]  # alone: not a run
    gnss[41, 1] += 0.0
    shapes, outliers = shapes_of(flight, gnss, threshold_m=5.0)
    assert list(np.flatnonzero(outliers)) == [20, 21, 22, 40]
    run, = shapes.runs
    assert run.names == tuple(flight.names[20:23]) and not run.smooth


def test_clean_flight_shows_nothing_significant() -> None:
    flight = lawnmower()
    shapes, outliers = shapes_of(flight, flight.enu + noise(len(flight.names), 1.0, 9), threshold_m=5.0)
    assert not outliers.any() and shapes.runs == []
    assert not shapes.timing.significant and not shapes.dome.significant
    assert shape_warnings(shapes.summary()) == []
    # white noise: the lag-1 autocorrelations are small
    assert shapes.autocorr_enu is not None
    assert all(value is not None and abs(value) < 0.3 for value in shapes.autocorr_enu)


def test_false_alarms_over_fifty_clean_seeds() -> None:
    flight = lawnmower()
    timing = dome = 0
    for seed in range(50):
        shapes, outliers = shapes_of(flight, flight.enu + noise(len(flight.names), 1.0, 100 + seed), 5.0)
        timing += shapes.timing.significant
        dome += shapes.dome.significant
    # at 3 standard errors a Gaussian fires 0.27% of the time: about 0.1 in 50
    assert timing <= 3 and dome <= 3


def test_drifting_residuals_are_time_correlated() -> None:
    flight = lawnmower()
    walk = np.cumsum(noise(len(flight.names), 0.3, 10), axis=0)  # a slowly wandering consumer fix
    shapes, _ = shapes_of(flight, flight.enu + walk, threshold_m=50.0)
    assert shapes.autocorr_enu is not None and all(value is not None and value > 0.5
                                                   for value in shapes.autocorr_enu)


def test_without_times_the_order_is_by_name_and_there_is_no_timing_offset() -> None:
    flight = lawnmower()
    gnss = flight.enu + 0.5 * flight.velocity + noise(len(flight.names), 1.0, 3)
    shapes, _ = shapes_of(flight, gnss, threshold_m=15.0, times=False)
    assert shapes.order_from == ORDER_NAME and shapes.order_note == "no capture times: images ordered by name"
    assert shapes.timing.slope is None and shapes.timing.reason == "no capture times: the velocity needs them"
    assert shapes.dome.slope is not None  # the dome needs no time
    assert all(row["along_m"] is None and row["speed_m_s"] is None for row in shapes.rows())


def test_capture_order_by_time_then_by_name() -> None:
    assert capture_order(["c", "a", "b"], [3.0, 2.0, 1.0]) == ([2, 1, 0], ORDER_TIME, None)
    assert capture_order(["c", "a", "b"], [1.0, 1.0, 0.0])[0] == [2, 1, 0]  # a tie: by name
    order, source, note = capture_order(["c", "a", "b"], [1.0, None, 0.0])
    assert order == [1, 2, 0] and source == ORDER_NAME and note is not None and "1 of 3 images" in note


def test_smoothness_rule() -> None:
    ramp = np.array([[0.0, 0.0, 80.0], [0.0, 0.0, 70.0], [0.0, 0.0, 60.0], [0.0, 0.0, 50.0]])
    assert is_smooth(ramp)
    assert not is_smooth(ramp[[0, 2, 1, 3]])  # not monotonic
    jump = np.array([[0.0, 0.0, 80.0], [79.0, 0.0, 0.0], [0.0, 0.0, 60.0]])
    assert not is_smooth(np.array([[80.0, 0.0, 0.0], [0.0, 75.0, 0.0], [0.0, 0.0, 70.0]]))  # steps > half range
    assert not is_smooth(jump)


def test_an_evenly_drifting_run_of_3_is_smooth() -> None:
    """SPEC: for a run of 3 no step may exceed the range; the half-range rule sat on its boundary."""
    even = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.2], [0.0, 0.0, 0.1]])  # steps 0.1, half of the range 0.2
    assert is_smooth(even) and is_smooth(even[::-1])
    uneven = np.array([[0.0, 0.0, 8.0], [0.0, 0.0, 6.9], [0.0, 0.0, 6.0]])  # a 1.1 m step, over half the 2 m range
    assert is_smooth(uneven)
    assert not is_smooth(np.vstack([uneven, [[0.0, 0.0, 5.9]]]))  # 4 images: half the range again (1.05 m)
    assert not is_smooth(np.array([[0.0, 0.0, 8.0], [0.0, 8.0, 0.0], [6.0, 0.0, 0.0]]))  # steps beyond the range


def test_fits_are_exact_on_exact_lines() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0])
    through = slope_through_origin(x, 2.5 * x)
    assert through.slope == pytest.approx(2.5, abs=1e-12) and through.se == pytest.approx(0.0, abs=1e-12)
    line = slope_with_intercept(x, 1.0 - 0.5 * x)
    assert line.slope == pytest.approx(-0.5, abs=1e-12) and line.t == -np.inf and line.significant
    assert lag1_autocorr(np.array([1.0, -1.0, 1.0, -1.0])) == pytest.approx(-0.75)
    assert lag1_autocorr(np.array([2.0, 2.0, 2.0])) is None
    assert slope_through_origin(np.zeros(5), x[:1].repeat(5)).slope is None


def test_too_few_inliers_give_reasons_not_figures() -> None:
    flight = lawnmower()
    few = slice(0, 7)
    shapes = residual_shapes(flight.names[few], noise(7, 1.0, 1), flight.enu[few], list(flight.times[few]),
                             np.zeros(7, dtype=bool))
    assert shapes.timing.slope is None and shapes.timing.reason is not None and "needs 8" in shapes.timing.reason
    assert shapes.dome_m is None and shapes.dome.reason == "7 inliers: the dome needs 8"
    assert not shapes.timing.significant and not shapes.dome.significant
