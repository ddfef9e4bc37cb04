"""The report draws the significant shapes of the camera residuals, and nothing for a clean scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from test_shapes import lawnmower, noise
from test_shapes_align import flown_workspace, write_timed_gnss

from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.check import CheckParameters, check_workspace
from colmap_holdout.delivery.findings.finding import FAIL
from colmap_holdout.delivery.report.html import render_report
from colmap_holdout.delivery.report.shape_plots import shape_section
from colmap_holdout.io.workspace import load_workspace


def checked(root: Path, gnss: np.ndarray, model_offset: np.ndarray | None = None) -> dict:
    """The check document of a lawnmower flight with these GNSS positions (sigma 3 m, T = 15 m)."""
    flight = lawnmower()
    names = flown_workspace(root / "ws", flight, model_offset)
    gnss_file = write_timed_gnss(root / "gnss.csv", names, gnss, flight.times)
    return check_workspace(load_workspace(root / "ws"), CheckParameters(
        options=ReferenceOptions(gnss_file=gnss_file, gnss_accuracy_m=3.0,
                                 depth_profile=False))).to_dict()


def test_every_planted_shape_is_drawn_and_named(tmp_path: Path) -> None:
    flight = lawnmower()
    dome = np.zeros_like(flight.enu)
    dome[:, 2] = 3.0 * flight.rho2
    gnss = flight.enu + 0.5 * flight.velocity + noise(len(flight.names), 0.3, 1)
    gnss[:8, 2] += [80.0, 65.0, 50.0, 38.0, 27.0, 18.0, 6.0, 2.0]  # a fix converging after start-up
    document = checked(tmp_path, gnss, dome)
    external = document["findings"][2]
    assert external["verdict"] == FAIL and external["headline"].startswith(
        "6 image(s) more than 15 m from their GNSS position under the consensus fit: a smooth run of 6 outliers")
    assert any(w.startswith("the GNSS tags lag the exposures by 0.4") for w in external["warnings"])
    assert any(w.startswith("the block is dome-shaped: its edge sits ") for w in external["warnings"])
    section = shape_section(document["align"])
    assert section.count("<svg") == 3 and section.count("<h3>") == 3
    assert section.count('fill="#fde2e1"') == 1  # the run, shaded
    # the six outliers are red in every drawing (in the speed drawing only five: the first image has no velocity)
    assert section.count('fill="#cf222e"') == 6 + 5 + 6
    assert section.count("stroke-dasharray") == 2  # the fitted lines of the timing offset and the dome
    page = render_report(document)
    assert section in page and '<h2 id="shapes">' in page


def test_a_clean_flight_draws_no_shape(tmp_path: Path) -> None:
    flight = lawnmower()
    document = checked(tmp_path, flight.enu + noise(len(flight.names), 1.0, 9))
    assert document["findings"][2]["warnings"] == ["the GNSS RMSE includes the GNSS error itself: consumer GPS "
                                                   "is good to metres, RTK to centimetres"]
    assert shape_section(document["align"]) == ""
    assert '<h2 id="shapes">' not in render_report(document)
