"""The elevation step of ``align``: which checkpoints, which surfaces, in which frame (SPEC "Elevation").

The checkpoints are every survey point file's points and the GCPs that "Survey control"
made checkpoints (control points and in-sample GCPs are listed as ``control``). The
surfaces are the model's own 3D points (with a reference frame), the delivery's own
products (COLMAP's ``dense/fused.ply`` when ``dense/sparse`` is the scored model; ODM's
cloud, EPT, DSM and DTM) unless ``--no-products``, and every ``--product``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap

from colmap_holdout.accuracy.cameras.delivered import model_to_local, parse_model_frame
from colmap_holdout.accuracy.checkpoint_inputs import CheckpointInputs, gcp_lists
from colmap_holdout.accuracy.control.frame import GcpOutcome
from colmap_holdout.accuracy.elevation.checkpoints import CheckShots, check_names, gcp_shots, survey_shots
from colmap_holdout.accuracy.elevation.delivery import ElevationOutcome, ModelFrame, ProductRequest, elevation_test
from colmap_holdout.accuracy.elevation.options import MODEL_FRAME, ElevationOptions
from colmap_holdout.accuracy.gnss.frames import LocalFrame
from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.accuracy.sim3 import Similarity
from colmap_holdout.io.workspace import Workspace

#: A found COLMAP dense cloud, and the model the undistorter wrote beside it.
FUSED = Path("dense") / "fused.ply"
DENSE_SPARSE = Path("dense") / "sparse"
#: Camera poses of two models are the same within this (the undistorter rewrites them in text/binary).
POSE_TOLERANCE = 1e-6
NO_CHECKPOINTS = "products not tested: give --checkpoints"


def same_poses(a: pycolmap.Reconstruction, b: pycolmap.Reconstruction) -> bool:
    """The same registered images (by name) at the same poses."""
    first = {a.image(i).name: a.image(i) for i in a.reg_image_ids()}
    second = {b.image(i).name: b.image(i) for i in b.reg_image_ids()}
    if first.keys() != second.keys():
        return False
    for name, image in first.items():
        ma = image.cam_from_world().matrix()
        mb = second[name].cam_from_world().matrix()
        scale = max(1.0, float(np.abs(ma[:, 3]).max()))
        if not np.allclose(ma, mb, atol=POSE_TOLERANCE * scale):
            return False
    return True


def found_fused(workspace: Workspace) -> tuple[ProductRequest | None, str | None]:
    """A COLMAP workspace's ``dense/fused.ply`` in the model frame when ``dense/sparse`` is the scored model."""
    path = workspace.root / FUSED
    if workspace.delivery is not None or not (workspace.root / "sparse").is_dir() or not path.is_file():
        return None, None
    sparse = workspace.root / DENSE_SPARSE
    reason = None
    if not sparse.is_dir():
        reason = f"no {DENSE_SPARSE} beside it to tell which model it was fused from"
    else:
        try:
            dense = pycolmap.Reconstruction(str(sparse))
        except (RuntimeError, ValueError) as exc:
            reason = f"{DENSE_SPARSE} is not a readable model ({exc})"
        else:
            if not same_poses(dense, workspace.reconstruction):
                reason = f"{DENSE_SPARSE} is not the scored model (other images or poses)"
    if reason is not None:
        return None, reason
    return ProductRequest(path, MODEL_FRAME, found=True), None


def delivery_products(workspace: Workspace, options: ElevationOptions, product_crs: str | None
                      ) -> tuple[list[ProductRequest], list[tuple[str, str]], list[str]]:
    """The products to test (found unless ``--no-products``, then given), those found but skipped with why, notes."""
    from colmap_holdout.io.products import find_products

    skipped: list[tuple[str, str]] = []
    found: list[ProductRequest] = []
    if workspace.delivery is not None:
        found = [ProductRequest(path, None, found=True) for path in find_products(workspace.root)]
    else:
        fused, reason = found_fused(workspace)
        found = [fused] if fused is not None else []
        skipped += [(str(workspace.root / FUSED), reason)] if reason else []
    if options.no_products:
        named = [str(p.path) for p in found] + [name for name, _ in skipped]
        return ([ProductRequest(path, product_crs) for path in options.products], [],
                ["products not tested (--no-products): " + ", ".join(named)] if named else [])
    given = [ProductRequest(path, product_crs) for path in options.products]
    known = {p.path.resolve() for p in given}
    return [p for p in found if p.path.resolve() not in known] + given, skipped, []


def checkpoint_sets(options: ReferenceOptions, workspace: Workspace, inputs: CheckpointInputs,
                    gcps: GcpOutcome | None) -> list[CheckShots]:
    """The survey point files, then the GCPs of every gcp_list.txt with the roles ``align`` gave them."""
    sets = [survey_shots(points, options.gcp_height_unit) for points in inputs.survey_files]
    if gcps is not None:
        roles = {row["gcp"]: row["role"] for row in gcps.rows}
        in_sample = bool(gcps.summary.get("gcp_in_sample"))
        lists, _ = gcp_lists(options, workspace.delivery, inputs)
        sets += [gcp_shots(gcp_list, gcp_list.what, roles, in_sample, options.gcp_height_unit) for gcp_list in lists]
    check_names(sets, frozenset(options.elevation.excluded))
    return sets


def model_points(workspace: Workspace) -> np.ndarray:
    """The model's 3D points (n, 3): pycolmap's, or an OpenSfM/ODM delivery's point table."""
    if workspace.delivery is not None and workspace.delivery.tables is not None:
        return np.asarray(workspace.delivery.tables[1].xyz, dtype=np.float64).reshape(-1, 3)
    return np.array([p.xyz for p in workspace.reconstruction.points3D.values()], dtype=np.float64).reshape(-1, 3)


def model_frame_of(workspace: Workspace, metric: tuple[Similarity, LocalFrame, str] | None,
                   options: ReferenceOptions, cameras_enu: np.ndarray) -> ModelFrame | None:
    """The 3D points and their transform into ENU: as delivered with ``--model-frame``, else the similarity."""
    if metric is None:
        return None
    similarity, frame, label = metric
    points = model_points(workspace)
    if options.model_frame is not None:
        declared = parse_model_frame(options.model_frame)
        return ModelFrame(points, lambda xyz: model_to_local(declared, xyz, frame), frame,
                          f"declared frame ({options.model_frame}, no fit)", cameras_enu)
    return ModelFrame(points, similarity.apply, frame, label, cameras_enu)


def elevation_step(workspace: Workspace, options: ReferenceOptions, inputs: CheckpointInputs,
                   gcps: GcpOutcome | None, metric: tuple[Similarity, LocalFrame, str] | None,
                   cameras_enu: np.ndarray, tolerance_m: float) -> ElevationOutcome | None:
    """The elevation test, or None when there is nothing to test (no checkpoint set and no product)."""
    elevation = options.elevation
    products, skipped, notes = delivery_products(workspace, elevation, elevation.product_crs)
    sets = checkpoint_sets(options, workspace, inputs, gcps)
    if not sets:
        if not products and not skipped and not notes:
            return None
        untested = skipped + [(str(p.path), NO_CHECKPOINTS) for p in products]
        return ElevationOutcome([], notes, untested)
    model = model_frame_of(workspace, metric, options, cameras_enu)
    settings = elevation.settings(tolerance_m, options.checkpoint_accuracy)
    outcome = elevation_test(sets, model, products, elevation, settings)
    outcome.notes[:0] = notes
    outcome.untested += skipped
    return outcome
