"""GCPs and checkpoints against their survey: reading, units, triangulation, the control similarity, the frame."""

from colmap_holdout.accuracy.control.frame import GcpOutcome, GcpRequest, choose_reference, judge_gcps
from colmap_holdout.accuracy.control.gcps import GcpList, GcpObservation, SurveyPoint, parse_gcp_list, place_gcps
from colmap_holdout.accuracy.control.similarity import ControlFit, control_fit
from colmap_holdout.accuracy.control.units import survey_to_wgs84

__all__ = [
    "ControlFit", "GcpList", "GcpObservation", "GcpOutcome", "GcpRequest", "SurveyPoint", "choose_reference",
    "control_fit", "judge_gcps", "parse_gcp_list", "place_gcps", "survey_to_wgs84",
]
