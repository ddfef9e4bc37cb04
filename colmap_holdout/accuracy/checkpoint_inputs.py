"""What ``--gcps`` and ``--checkpoints`` name, and the GCP step of ``align``.

``--checkpoints`` may be given more than once (SPEC "Survey point files"). Each value is a
file when it names an existing file, has a path separator, or ends in .txt, .csv or .xyz;
anything else is a comma-separated list of GCP names of the ``--gcps`` file. A file is a
gcp_list.txt (image-marked checkpoints, named ``chk1``, ``chk2``, ... when unnamed) or a
survey point file (coordinate-only checkpoints: they test the surfaces, never the frame).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pycolmap

from colmap_holdout.accuracy.control.frame import (
    CONTROL_REFERENCE,
    CameraReference,
    GcpOutcome,
    GcpRequest,
    judge_gcps,
)
from colmap_holdout.accuracy.control.gcps import GcpList, SurveyPoint, gcp_list_for, place_gcps, survey_points
from colmap_holdout.accuracy.control.names import match_image_names, measured_lines, name_warnings
from colmap_holdout.accuracy.elevation.survey_points import (
    GCP_LIST,
    SurveyPointFile,
    checkpoint_value_kind,
    read_checkpoint_file,
)
from colmap_holdout.accuracy.gnss.datum import DatumTransform, inspect_transform
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import Delivery
from colmap_holdout.io.workspace import registered_images

OPTION = "--checkpoints"


@dataclass(frozen=True)
class CheckpointInputs:
    """The values of ``--checkpoints``: the GCP names, the image-marked checkpoint files, the survey point files."""

    names: set[str] | None = None
    gcp_lists: list[GcpList] = field(default_factory=list)
    survey_files: list[SurveyPointFile] = field(default_factory=list)


def parsed_names(text: str) -> list[str]:
    """A comma-separated list of GCP names; empty or repeated names are bad input."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise BadInputError(f"{OPTION} {text!r}: expected comma-separated GCP names or a checkpoint file")
    if len(set(names)) != len(names):
        raise BadInputError(f"{OPTION} {text!r}: a name is given twice")
    return names


def checkpoint_files(inputs: CheckpointInputs) -> list[dict[str, object]]:
    """Each checkpoint file read, with the kind the output names (gcp_list.txt or survey points) and its count."""
    files: list[dict[str, object]] = [
        {"path": str(g.path), "kind": GCP_LIST, "n": len({o.gcp_name for o in g.observations})}
        for g in inputs.gcp_lists if g.path is not None]
    files += [{"path": str(s.path), "kind": s.kind, "n": len(s)} for s in inputs.survey_files]
    return files


def checkpoint_paths(values: Sequence[str]) -> list[str]:
    """The ``--checkpoints`` values that are files (the others are GCP names)."""
    return [text for text in values if checkpoint_value_kind(text) == "file"]


def checkpoint_inputs(values: Sequence[str], checkpoint_crs: str | None = None,
                      point_order: str | None = None) -> CheckpointInputs:
    """Every ``--checkpoints`` value read: names, gcp_list.txt files and survey point files."""
    names: list[str] = []
    lists: list[GcpList] = []
    files: list[SurveyPointFile] = []
    for text in values:
        if checkpoint_value_kind(text) == "names":
            names += parsed_names(text)
            continue
        path = Path(text)
        if not path.is_file():
            raise BadInputError(f"{OPTION} {text}: no such file")
        read = read_checkpoint_file(path, checkpoint_crs, point_order)
        (lists if isinstance(read, GcpList) else files).append(read)  # type: ignore[arg-type]
    if len(set(names)) != len(names):
        raise BadInputError(f"{OPTION}: the GCP name {next(n for n in names if names.count(n) > 1)!r} is given twice")
    if point_order is not None and not files:
        raise BadInputError("--point-order applies only to survey point files, and no --checkpoints value is one")
    return CheckpointInputs(set(names) if names else None, lists, files)


def gcp_lists(options: ReferenceOptions, delivery: Delivery | None, inputs: CheckpointInputs
              ) -> tuple[list[GcpList], set[str] | None]:
    """The GCP lists to read (``--gcps`` or the delivery's own, then the checkpoint gcp_list files) and the names."""
    lists = [gcp_list for gcp_list in (gcp_list_for(options.gcps, delivery),) if gcp_list is not None]
    lists += inputs.gcp_lists
    if inputs.names is not None and not lists:
        raise BadInputError("--checkpoints NAMES needs --gcps FILE")
    return lists, inputs.names


def list_transforms(lists: list[GcpList], points: list[SurveyPoint]) -> list[DatumTransform]:
    """Each GCP list's datum transformation to WGS84, near the median of its points."""
    transforms = []
    for gcp_list in lists:
        members = set(gcp_list.observations)
        own = [p for p in points if p.observations[0] in members] or points
        transforms.append(inspect_transform(gcp_list.crs, gcp_list.label, float(np.median([p.lon for p in own])),
                                            float(np.median([p.lat for p in own]))))
    return transforms


def transform_notes(transforms: list[DatumTransform], reference: str) -> list[str]:
    """A note for every transformation that is not exact; under the control similarity, what it absorbs."""
    common = reference == CONTROL_REFERENCE and len({t.transformation for t in transforms}) == 1
    absorbed = "; the control similarity absorbs a constant shift common to every GCP" if common else ""
    return [f"{t.describe()}{absorbed}" for t in transforms if not t.exact]


def gcp_step(reconstruction: pycolmap.Reconstruction, options: ReferenceOptions, delivery: Delivery | None,
             camera: CameraReference | None, model_frame: str | None, seed: int,
             inputs: CheckpointInputs | None = None, held: Collection[str] = ()) -> GcpOutcome | None:
    """Every GCP triangulated and judged; None when there are no GCPs at all.

    ``held`` names the images the delivery holds beyond the registered ones (the database's):
    an observation naming one of those is unregistered, not unknown. The summary gains
    ``gcp_input_warnings`` (image names matched by case or unknown, points not measured)
    and ``gcp_transforms`` (each list's datum transformation, :mod:`colmap_holdout.accuracy.gnss.datum`).
    """
    lists, names = gcp_lists(options, delivery, inputs or checkpoint_inputs(options.checkpoints))
    if not lists:
        return None
    named = names is not None or any(gcp_list.what == OPTION for gcp_list in lists)
    in_sample = options.gcps_in_sample and not named
    frame = options.model_frame or (model_frame if options.gcps_in_sample else None)
    control = frame is None and (named or camera is None)
    points, unit = survey_points(lists, names, options.gcp_height_unit, with_swapped=control)
    registered = registered_images(reconstruction)
    centres = np.array([image.projection_center() for image in registered.values()],
                       dtype=np.float64).reshape(-1, 3)
    observed = [o.image_name for gcp_list in lists for o in gcp_list.observations]
    images = match_image_names(observed, set(registered) | set(held))
    request = GcpRequest(named, frame, in_sample, options.checkpoint_accuracy, unit, centres)
    outcome = judge_gcps(place_gcps(reconstruction, points, seed, images), camera, request)
    warnings = name_warnings(observed, images) + measured_lines(outcome.rows)
    transforms = list_transforms(lists, points)
    outcome.summary.update({"gcp_input_warnings": warnings, "gcp_transforms": [t.to_dict() for t in transforms]})
    outcome.notes += warnings + transform_notes(transforms, outcome.reference)
    return outcome
