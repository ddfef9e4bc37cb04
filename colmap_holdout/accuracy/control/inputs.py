"""The GCP step of ``align``: read ``--gcps`` and ``--checkpoints``, triangulate, and judge under the right reference.

``--checkpoints NAMES`` (comma-separated) names checkpoints of the ``--gcps`` file;
``--checkpoints FILE`` is a second gcp_list.txt, with its own CRS header, whose points
(``chk1``, ``chk2``, ... when unnamed) are all checkpoints.
"""

from __future__ import annotations

from collections.abc import Collection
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
from colmap_holdout.accuracy.control.gcps import (
    GcpList,
    SurveyPoint,
    gcp_list_for,
    parse_gcp_list,
    place_gcps,
    survey_points,
)
from colmap_holdout.accuracy.control.names import match_image_names, measured_lines, name_warnings
from colmap_holdout.accuracy.gnss.datum import DatumTransform, inspect_transform
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import Delivery
from colmap_holdout.io.workspace import registered_images


def checkpoint_source(text: str | None) -> tuple[set[str] | None, Path | None]:
    """``--checkpoints``: the names it gives, or the file it names (an existing file, or a path-like value)."""
    if text is None:
        return None, None
    path = Path(text)
    if path.is_file():
        return None, path
    if "/" in text or "\\" in text or path.suffix.lower() in (".txt", ".csv"):
        raise BadInputError(f"--checkpoints {text}: no such file")
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise BadInputError(f"--checkpoints {text!r}: expected comma-separated GCP names or a gcp_list.txt file")
    if len(set(names)) != len(names):
        raise BadInputError(f"--checkpoints {text!r}: a name is given twice")
    return set(names), None


def gcp_lists(options: ReferenceOptions, delivery: Delivery | None) -> tuple[list[GcpList], set[str] | None]:
    """The GCP lists to read (``--gcps`` or the delivery's own, then a checkpoint file) and the named checkpoints."""
    names, path = checkpoint_source(options.checkpoints)
    lists = [gcp_list for gcp_list in (gcp_list_for(options.gcps, delivery),) if gcp_list is not None]
    if path is not None:
        lists.append(parse_gcp_list(path, "--checkpoints", "chk"))
    if options.checkpoints is not None and not lists:
        raise BadInputError("--checkpoints needs GCPs: give --gcps FILE (or --checkpoints FILE)")
    if names is not None and not lists:
        raise BadInputError("--checkpoints NAMES needs --gcps FILE")
    return lists, names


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
             held: Collection[str] = ()) -> GcpOutcome | None:
    """Every GCP triangulated and judged; None when there are no GCPs at all.

    ``held`` names the images the delivery holds beyond the registered ones (the database's):
    an observation naming one of those is unregistered, not unknown. The summary gains
    ``gcp_input_warnings`` (image names matched by case or unknown, points not measured)
    and ``gcp_transforms`` (each list's datum transformation, :mod:`.datum`).
    """
    lists, names = gcp_lists(options, delivery)
    if not lists:
        return None
    named = names is not None or any(gcp_list.what == "--checkpoints" for gcp_list in lists)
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
