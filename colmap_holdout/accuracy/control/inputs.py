"""The GCP step of ``align``: read ``--gcps`` and ``--checkpoints``, triangulate, and judge under the right reference.

``--checkpoints NAMES`` (comma-separated) names checkpoints of the ``--gcps`` file;
``--checkpoints FILE`` is a second gcp_list.txt, with its own CRS header, whose points
(``chk1``, ``chk2``, ... when unnamed) are all checkpoints.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap

from colmap_holdout.accuracy.control.frame import CameraReference, GcpOutcome, GcpRequest, judge_gcps
from colmap_holdout.accuracy.control.gcps import GcpList, gcp_list_for, parse_gcp_list, place_gcps, survey_points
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


def gcp_step(reconstruction: pycolmap.Reconstruction, options: ReferenceOptions, delivery: Delivery | None,
             camera: CameraReference | None, model_frame: str | None, seed: int) -> GcpOutcome | None:
    """Every GCP triangulated and judged; None when there are no GCPs at all."""
    lists, names = gcp_lists(options, delivery)
    if not lists:
        return None
    named = names is not None or any(gcp_list.what == "--checkpoints" for gcp_list in lists)
    in_sample = options.gcps_in_sample and not named
    frame = options.model_frame or (model_frame if options.gcps_in_sample else None)
    control = frame is None and (named or camera is None)
    points, unit = survey_points(lists, names, options.gcp_height_unit, with_swapped=control)
    centres = np.array([image.projection_center() for image in registered_images(reconstruction).values()],
                       dtype=np.float64).reshape(-1, 3)
    request = GcpRequest(named, frame, in_sample, options.checkpoint_accuracy, unit, centres)
    return judge_gcps(place_gcps(reconstruction, points, seed), camera, request)
