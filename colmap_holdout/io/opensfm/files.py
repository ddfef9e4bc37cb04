"""Reading a delivery's files, each once, in one pass (the reader's second step, after the layout).

:func:`read_files` takes the reconstruction JSON, picks the scored component (the largest
by shots), and reads tracks.csv, reference_lla.json, the component's ``exif/`` files and
ground_control_points.json as they are (JSON by :mod:`.jsonfile`, tracks.csv by
:mod:`.tracks`); :mod:`colmap_holdout.io.opensfm.model` then converts them without touching
a file.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from colmap_holdout.errors import BadInputError
from colmap_holdout.io.models import ModelSummary, choose_scored
from colmap_holdout.io.opensfm.jsonfile import read_json
from colmap_holdout.io.opensfm.layout import GCP_JSON_NAME, REFERENCE_NAME, TRACKS_NAME, DeliveryLayout
from colmap_holdout.io.opensfm.tracks import TrackRows, read_tracks, read_tracks_fast


def read_components(path: Path) -> list[dict[str, Any]]:
    """The reconstruction JSON's components (a list of objects with ``cameras`` and ``shots``)."""
    data = read_json(path)
    if not isinstance(data, list) or not all(isinstance(c, dict) and isinstance(c.get("shots"), dict)
                                             and isinstance(c.get("cameras"), dict) for c in data):
        raise BadInputError(f"{path}: not an OpenSfM reconstruction (a list of components with cameras and shots)")
    if not data:
        raise BadInputError(f"{path}: the reconstruction holds no component")
    return data


@dataclass(frozen=True)
class DeliveryFiles:
    """Every file of a delivery as read: the components, the scored one, its tracks, reference, exif and GCPs."""

    layout: DeliveryLayout
    components: list[dict[str, Any]]
    models: list[ModelSummary]
    scored: ModelSummary
    tracks: TrackRows | None
    reference: Any | None  # reference_lla.json
    exif: dict[str, Any]  # exif/NAME.exif of the scored component's shots, by shot name
    exif_paths: dict[str, Path]  # the files those were read from
    gcps: Any | None  # ground_control_points.json

    @property
    def component(self) -> dict[str, Any]:
        """The scored component."""
        return self.components[self.scored.index]


def read_files(layout: DeliveryLayout) -> DeliveryFiles:
    """Read the delivery's files once each; the tracks only of the scored component's shots' name width.

    pyarrow parses tracks.csv on a second thread (it releases the GIL) while the reconstruction
    JSON is parsed; a file it declines is read after that, as before, with the same errors in the
    same order.
    """
    tracks_path = layout.optional(TRACKS_NAME)
    with ThreadPoolExecutor(max_workers=1) as pool:
        fast = pool.submit(read_tracks_fast, tracks_path) if tracks_path is not None else None
        components = read_components(layout.reconstruction)
        models = [ModelSummary(index, layout.reconstruction, len(c["shots"]), len(c.get("points") or {}))
                  for index, c in enumerate(components)]
        scored = choose_scored(models)
        if scored.n_registered == 0:
            raise BadInputError(f"the reconstruction has no shots: {layout.reconstruction}")
        shots = components[scored.index]["shots"]
        tracks = fast.result() if fast is not None else None
    if tracks is None and tracks_path is not None:
        tracks = read_tracks(tracks_path, max(len(name.encode()) for name in shots) + 1)
    reference, gcps = (read_json(path) if (path := layout.optional(name)) is not None else None
                       for name in (REFERENCE_NAME, GCP_JSON_NAME))
    exif_paths = layout.exif_of(sorted(shots))
    exif = {name: read_json(path) for name, path in exif_paths.items()}
    return DeliveryFiles(layout, components, models, scored, tracks, reference, exif, exif_paths, gcps)
