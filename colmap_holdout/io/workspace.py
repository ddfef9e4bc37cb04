"""Loading a workspace: its models, the scored model and its database (SPEC "Terms")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pycolmap

from colmap_holdout.db import image_names
from colmap_holdout.errors import BadInputError
from colmap_holdout.io.delivered import FORMAT_COLMAP, Delivery
from colmap_holdout.io.model_files import check_binary_counts, find_model_folders, model_format
from colmap_holdout.io.models import ModelSummary, choose_scored
from colmap_holdout.io.observations import Observations, PointTable
from colmap_holdout.io.opensfm import locate_delivery, read_delivery


@dataclass
class Workspace:
    """A loaded workspace: every model's summary, the scored model, and the database's images."""

    root: Path
    database_path: Path | None
    image_path: Path | None
    models: list[ModelSummary]
    scored: ModelSummary
    reconstruction: pycolmap.Reconstruction
    database_images: list[str] | None
    delivery: Delivery | None = None  # an OpenSfM dataset's or ODM project's extras (None: COLMAP)

    @property
    def format(self) -> str:
        """``colmap``, ``opensfm`` or ``odm``."""
        return self.delivery.format if self.delivery is not None else FORMAT_COLMAP

    def source_inputs(self) -> dict[str, Any]:
        """The JSON ``inputs`` entries naming the format and, for a delivery, the files read."""
        if self.delivery is None:
            return {"format": FORMAT_COLMAP}
        return {"format": self.delivery.format, "files": self.delivery.listed_files(self.root)}

    def observation_tables(self) -> tuple[Observations, PointTable] | None:
        """A delivery's observations and points (bad input without tracks.csv); None for COLMAP (read on demand)."""
        if self.delivery is None:
            return None
        if self.delivery.tables is None:
            raise BadInputError(f"no tracks.csv beside {self.delivery.reconstruction_file}: score needs the "
                                "observations (align runs on the cameras alone)")
        return self.delivery.tables

    @property
    def registered_names(self) -> list[str]:
        """Names of the scored model's registered images, sorted."""
        return registered_names(self.reconstruction)

    @property
    def registration_rate(self) -> float | None:
        """Registered images of the scored model over images in the database (None without one)."""
        if not self.database_images:
            return None
        return self.scored.n_registered / len(self.database_images)


def registered_images(reconstruction: pycolmap.Reconstruction) -> dict[str, pycolmap.Image]:
    """Registered images keyed by name."""
    return {reconstruction.image(i).name: reconstruction.image(i) for i in reconstruction.reg_image_ids()}


def registered_names(reconstruction: pycolmap.Reconstruction) -> list[str]:
    """Sorted names of the registered images; duplicate names are bad input."""
    names = [reconstruction.image(image_id).name for image_id in reconstruction.reg_image_ids()]
    if len(set(names)) != len(names):
        duplicate = next(name for name in names if names.count(name) > 1)
        raise BadInputError(f"the model registers image name {duplicate!r} more than once")
    return sorted(names)


def read_model(path: Path) -> pycolmap.Reconstruction:
    """Read a binary or text model with pycolmap; any failure is bad input."""
    if not path.is_dir():
        raise BadInputError(f"model folder not found: {path}")
    fmt = model_format(path)
    if fmt is None:
        raise BadInputError(f"not a COLMAP model (no cameras/images/points3D .bin or .txt): {path}")
    if fmt == "bin":
        check_binary_counts(path)
    try:
        return pycolmap.Reconstruction(path)
    except (ValueError, RuntimeError, IndexError, MemoryError, OSError, TypeError) as exc:
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise BadInputError(f"cannot read model {path}: {first_line}") from exc


def output_root(model_path: Path) -> Path:
    """Where a model's outputs go: the folder that holds its ``sparse/``."""
    if model_path.parent.name == "sparse":
        return model_path.parent.parent
    if model_path.name == "sparse":
        return model_path.parent
    return model_path.parent


def discover_models(workspace: Path | None, input_path: Path | None) -> tuple[Path, list[tuple[int, Path]]]:
    """The output root and the numbered model folders named by the arguments."""
    if input_path is not None:
        if not input_path.is_dir():
            raise BadInputError(f"--input_path not found: {input_path}")
        folders = find_model_folders(input_path)
        if not folders:
            raise BadInputError(f"no COLMAP model in --input_path {input_path}")
        return output_root(input_path), folders
    if workspace is None:
        raise BadInputError("give a WORKSPACE folder or --input_path")
    if not workspace.is_dir():
        raise BadInputError(f"workspace not found: {workspace}")
    sparse = workspace / "sparse"
    if sparse.is_dir():
        folders = find_model_folders(sparse)
    elif model_format(workspace):
        folders = [(0, workspace)]
    else:
        raise BadInputError(f"not a COLMAP workspace (no sparse/ folder): {workspace}")
    if not folders:
        raise BadInputError(f"no COLMAP model in {sparse}")
    return workspace, folders


def load_workspace(workspace: Path | None = None, *, input_path: Path | None = None,
                   database_path: Path | None = None, image_path: Path | None = None) -> Workspace:
    """Load every model, pick the scored one, and read the database's image list if there is one.

    An OpenSfM dataset, an ODM project or a reconstruction JSON as ``--input_path`` is read
    by :mod:`colmap_holdout.io.opensfm` (layout, then files, then the model) into the same
    workspace, with no database.
    """
    layout = locate_delivery(workspace, input_path)
    if layout is not None:
        read = read_delivery(layout)
        images = image_path or layout.image_path
        return Workspace(layout.root, None, images if images is not None and images.is_dir() else None, read.models,
                         read.scored, read.reconstruction, read.image_names, read.delivery)
    root, folders = discover_models(workspace, input_path)
    if database_path is None and workspace is not None and (workspace / "database.db").is_file():
        database_path = workspace / "database.db"
    if image_path is None and workspace is not None and (workspace / "images").is_dir():
        image_path = workspace / "images"
    database_images = image_names(database_path) if database_path is not None else None

    summaries: list[ModelSummary] = []
    loaded: dict[int, pycolmap.Reconstruction] = {}
    for index, folder in folders:
        reconstruction = read_model(folder)
        summary = ModelSummary(index, folder, reconstruction.num_reg_images(), reconstruction.num_points3D())
        summaries.append(summary)
        best = choose_scored(summaries)
        loaded = {best.index: reconstruction if best is summary else loaded[best.index]}
    scored = choose_scored(summaries)
    if scored.n_registered == 0:
        raise BadInputError(f"the model has no registered images: {scored.path}")
    return Workspace(root, database_path, image_path, summaries, scored, loaded[scored.index], database_images)
