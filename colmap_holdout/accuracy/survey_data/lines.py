"""The survey data in words: one line per figure, and the warnings (for align's reading and check's findings)."""

from __future__ import annotations

from typing import Any

from colmap_holdout.accuracy.survey_data.orientation import outlier_lines
from colmap_holdout.accuracy.survey_data.overlap import LOW_OVERLAP, LOW_SHARE_WARNING
from colmap_holdout.accuracy.survey_data.tie_points import MIN_TIE_POINTS

COMPASS_NOTE = "evidence, never a verdict: consumer gimbal yaw follows a magnetic compass"


def length(value: float, units: str) -> str:
    """A GSD: centimetres in metres' units, else model units to four significant digits."""
    return f"{100 * value:.2f} cm" if units == "m" else f"{value:.4g} model units"


def gsd_line(s: dict[str, Any]) -> str | None:
    """``GSD: median 1.66 cm (p10 .., p90 ..)``; None without survey data."""
    if s.get("gsd_median_m") is None:
        return f"GSD: none ({s['survey_data_reason']})" if s.get("survey_data_reason") else None
    units = s["survey_data_units"]
    return (f"GSD: median {length(s['gsd_median_m'], units)} (p10 {length(s['gsd_p10_m'], units)}, p90 "
            f"{length(s['gsd_p90_m'], units)}), median depth over focal length per image")


def overlap_line(s: dict[str, Any]) -> str | None:
    """The covered area, the median overlap and Pix4D's bands; or why there is no grid."""
    if s.get("overlap_median") is None:
        return f"overlap: no grid ({s['overlap_reason']})" if s.get("overlap_reason") else None
    shares = " / ".join(f"{100 * s[key]:.1f}%" for key in ("overlap_share_1", "overlap_share_2", "overlap_share_3_4",
                                                            "overlap_ge5_share"))
    return (f"overlap: median {s['overlap_median']:g} images over {s['area_covered_m2'] / 1e6:.4f} km2 covered "
            f"({s['overlap_cell_m']:.2f} m cells); at 1 / 2 / 3-4 / 5+ images: {shares}")


def tie_points_line(s: dict[str, Any]) -> str | None:
    """Tie points per image (min, median, max), the mean track length and the weakly tied count."""
    if s.get("tie_points_median") is None:
        return None
    return (f"tie points per image: min {s['tie_points_min']}, median {s['tie_points_median']:g}, max "
            f"{s['tie_points_max']}; {s['n_points3D']} points, mean track length {s['mean_track_length']:.2f}; "
            f"{s['n_weakly_tied']} weakly tied")


def orientation_line(s: dict[str, Any]) -> str | None:
    """The bias and the errors after it against the gimbal record; or why there is none."""
    if s.get("orientation_bias_deg") is None:
        return f"orientation against the gimbal record: none ({s['orientation_reason']})" \
            if s.get("orientation_reason") else None
    return (f"orientation against the gimbal record ({s['n_orientation']} images): bias "
            f"{s['orientation_bias_deg']:.1f} deg (heading {s['orientation_heading_bias_deg']:+.1f} deg) over "
            f"{s['orientation_n_bias']}; after it median {s['orientation_error_after_bias_median_deg']:.1f}, p90 "
            f"{s['orientation_error_after_bias_p90_deg']:.1f}, max {s['orientation_error_after_bias_max_deg']:.1f} "
            f"deg; {s['n_orientation_outliers']} outlier(s) beyond {s['orientation_threshold_deg']:g} deg")


def survey_lines(s: dict[str, Any]) -> list[str]:
    """GSD, overlap, tie points and orientation, one line each (those the summary has)."""
    lines = [gsd_line(s), overlap_line(s), tie_points_line(s), orientation_line(s)]
    return [line for line in lines if line]


def coverage_warnings(s: dict[str, Any]) -> list[str]:
    """Weakly tied images, a low-overlap share above 5%, and GCPs in low-overlap cells (completeness)."""
    warnings = []
    if s.get("weakly_tied"):
        shown = ", ".join(s["weakly_tied"][:10]) + (", ..." if len(s["weakly_tied"]) > 10 else "")
        warnings.append(f"{s['n_weakly_tied']} weakly tied image(s) (fewer than {MIN_TIE_POINTS} tie points, or under "
                        f"a tenth of the median {s['tie_points_median']:g}): {shown}")
    below = s.get("overlap_share_below_3")
    if below is not None and below > LOW_SHARE_WARNING:
        warnings.append(f"{100 * below:.1f}% of the covered area is seen by fewer than {LOW_OVERLAP} images "
                        f"(above {100 * LOW_SHARE_WARNING:.0f}%)")
    if s.get("gcps_low_overlap"):
        warnings.append(f"GCP(s) in cells seen by fewer than {LOW_OVERLAP} images (low_overlap): "
                        + ", ".join(s["gcps_low_overlap"]))
    return warnings


def orientation_warnings(s: dict[str, Any]) -> list[str]:
    """The orientation outliers, runs first (external accuracy); evidence, never a verdict."""
    return [f"{line} ({COMPASS_NOTE})" for line in outlier_lines(s)]
