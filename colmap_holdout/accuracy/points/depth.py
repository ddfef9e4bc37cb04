"""The depth profile (SPEC "3D points: the depth scale"): how firmly the images tie depth to the focal length.

In a nadir block at one altitude, a longer focal length puts every point deeper below
the cameras and moves no camera; the reprojection error barely changes. The profile fixes
every camera's focal length at ``k`` times its value (principal points as they are),
refines poses, points and the other intrinsics with pycolmap's bundle adjustment on a
copy of the model, and measures the reprojection RMS and the scale-free depth ratio. k = 1
is refit the same way (focal length fixed as delivered), and every part compares with that
refit. After each refit the camera GNSS part (:mod:`colmap_holdout.accuracy.points.depth_gnss`)
fits the consensus inliers' centres to their GNSS by a similarity. The figures say how far
the focal length (and so the depth) could move unseen by the images and by the camera GNSS.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pycolmap
from numpy.typing import NDArray

from colmap_holdout.accuracy.points.depth_gnss import GnssAnchor, GnssWidth, combined_tolerance
from colmap_holdout.io.observations import Observations, points_from_objects

DEFAULT_DEPTH_FACTORS = (0.9, 1.1)
#: A 1% rise in reprojection RMS: a candidate constant, not a validated one.
DEFAULT_DEPTH_EPSILON = 0.01
MAX_ITERATIONS = 100
FOCAL_TOLERANCE_CAP = 0.2
#: The profile also runs at the focal prior when the focal length differs from it by more than this.
PRIOR_DIFFERENCE = 0.01
EPSILON_NOTE = ("depth profile: epsilon (--depth-epsilon, {epsilon:g}: a {percent:g}% rise in reprojection RMS) is "
                "a candidate constant, not a validated one")


@dataclass(frozen=True)
class ModelGeometry:
    """What the profile measures on one model: reprojection RMS, depth ratio and the median camera-to-point depth."""

    reproj_rms_px: float
    depth_ratio: float
    median_depth: float


@dataclass(frozen=True)
class ProfileRun:
    """One bundle adjustment with the focal lengths fixed: ``factor`` times the delivered ones."""

    factor: float
    geometry: ModelGeometry | None
    iterations: int
    termination: str
    usable: bool
    gnss_rmse_m: float | None = None  # the consensus inliers' similarity fit to their GNSS after the refit

    def to_dict(self, reference: ModelGeometry, depth: float) -> dict[str, object]:
        """The run as one JSON row: its RMS rise and depth (``depth`` times its ratio) relative to the k = 1 refit."""
        g = self.geometry
        ratio = g.depth_ratio / reference.depth_ratio if g is not None else None
        return {"factor": self.factor, "reproj_rms_px": g.reproj_rms_px if g else None,
                "rms_rise": g.reproj_rms_px / reference.reproj_rms_px - 1 if g else None,
                "depth_ratio": g.depth_ratio if g else None, "depth_ratio_rel": ratio,
                "depth_m": depth * ratio if ratio is not None else None, "gnss_rmse_m": self.gnss_rmse_m,
                "iterations": self.iterations, "termination": self.termination, "usable": self.usable}


@dataclass(frozen=True)
class ObservationIndex:
    """The observations of points with track length 2 or more, and their rows in the point table."""

    observations: Observations
    keep: NDArray[np.bool_]
    rows: NDArray[np.intp]

    @classmethod
    def of(cls, observations: Observations, reconstruction: pycolmap.Reconstruction) -> ObservationIndex:
        """Index a model's observation table once: BA moves points, never tracks."""
        ids, inverse, counts = np.unique(observations.point_ids, return_inverse=True, return_counts=True)
        keep = counts[inverse] >= 2
        table = points_from_objects(reconstruction)
        return cls(observations, keep, table.index_of(observations.point_ids))


def point_positions(reconstruction: pycolmap.Reconstruction, index: ObservationIndex) -> NDArray[np.float64]:
    """Every observation's 3D point position, in the model's current state."""
    table = points_from_objects(reconstruction)
    return table.xyz[index.rows]


def measure(reconstruction: pycolmap.Reconstruction, index: ObservationIndex) -> ModelGeometry:
    """Reprojection RMS (track length >= 2) and the depth ratio of a model as it is."""
    xyz = point_positions(reconstruction, index)
    squared: list[NDArray[np.float64]] = []
    medians: list[float] = []
    centres = []
    for image_id, (start, end) in index.observations.spans.items():
        image = reconstruction.image(image_id)
        camera = reconstruction.camera(image.camera_id)
        pose = image.cam_from_world().matrix()
        points = xyz[start:end]
        in_camera = points @ pose[:, :3].T + pose[:, 3]
        centre = image.projection_center()
        centres.append(centre)
        if end > start:
            medians.append(float(np.median(np.linalg.norm(points - centre, axis=1))))
        keep = index.keep[start:end]
        if keep.any():
            projected = np.asarray(camera.img_from_cam(in_camera[keep]), dtype=np.float64)
            squared.append(np.sum((projected - index.observations.xy[start:end][keep]) ** 2, axis=1))
    errors = np.concatenate(squared) if squared else np.empty(0)
    errors = errors[np.isfinite(errors)]
    spread = np.asarray(centres, dtype=np.float64)
    spread_rms = float(np.sqrt(np.mean(np.sum((spread - spread.mean(axis=0)) ** 2, axis=1)))) if centres else 0.0
    depth = float(np.median(medians)) if medians else math.nan
    return ModelGeometry(float(np.sqrt(errors.mean())) if errors.size else math.nan,
                         depth / spread_rms if spread_rms > 0 else math.nan, depth)


def focal_values(camera: pycolmap.Camera, params: Sequence[float] | None = None) -> list[float]:
    """The focal-length parameters (fx, fy or f) of a camera, from ``params`` or its own."""
    values = camera.params if params is None else params
    return [float(values[i]) for i in camera.focal_length_idxs()]


def with_focal_factors(reconstruction: pycolmap.Reconstruction,
                       factors: Mapping[int, float]) -> pycolmap.Reconstruction:
    """A copy of the model with each listed camera's focal lengths (fx and fy alike) multiplied.

    The copy is moved so that its camera centres' mean is the origin: a georeferenced model
    (UTM, ECEF: coordinates of 10^5 to 10^7 m) left where it is conditions the bundle
    adjustment so badly that it stops at its iteration cap short of the minimum (the sample in
    UTM gave a depth bound 2.5 times too tight). Nothing the profile measures moves with it.
    """
    model = pycolmap.Reconstruction(reconstruction)
    centres = np.array([model.image(i).projection_center() for i in model.reg_image_ids()], dtype=np.float64)
    if len(centres):
        model.transform(pycolmap.Sim3d(1.0, pycolmap.Rotation3d(), -centres.reshape(-1, 3).mean(axis=0)))
    for camera_id, factor in factors.items():
        camera = model.camera(camera_id)
        params = np.array(camera.params, dtype=np.float64)
        for i in camera.focal_length_idxs():
            params[i] *= factor
        camera.params = params.tolist()
    return model


def adjust_fixed_focal(model: pycolmap.Reconstruction, seed: int, refine_focal: bool = False) -> tuple[int, str, bool]:
    """Bundle-adjust a model in place: focal lengths fixed (unless ``refine_focal``), principal points fixed.

    Seeded, default Ceres options, at most :data:`MAX_ITERATIONS` iterations; the gauge is
    fixed by two cameras. Returns the iterations, the termination and whether the solution
    is usable.
    """
    options = pycolmap.BundleAdjustmentOptions()
    options.refine_focal_length = refine_focal
    options.refine_principal_point = False
    options.refine_extra_params = True
    options.print_summary = False
    options.ceres.solver_options.max_num_iterations = MAX_ITERATIONS
    config = pycolmap.BundleAdjustmentConfig()
    for image_id in model.reg_image_ids():
        config.add_image(image_id)
    config.fix_gauge(pycolmap.BundleAdjustmentGauge.TWO_CAMS_FROM_WORLD)
    pycolmap.set_random_seed(seed)
    summary = pycolmap.create_default_ceres_bundle_adjuster(options, config, model).solve()
    ceres = getattr(summary, "ceres_summary", None)  # absent when there was nothing to solve
    iterations = int(ceres.num_successful_steps + ceres.num_unsuccessful_steps) if ceres is not None else 0
    return iterations, str(summary.termination_type.name), bool(summary.is_solution_usable())


def profile_run(reconstruction: pycolmap.Reconstruction, index: ObservationIndex, factors: Mapping[int, float],
                label_factor: float, seed: int, anchor: GnssAnchor | None = None) -> ProfileRun:
    """One refit with the focal lengths fixed at the given factors; no geometry when the solution is unusable.

    With an ``anchor``, also the camera GNSS RMSE of the refit model (a similarity fit, no BA).
    """
    model = with_focal_factors(reconstruction, factors)
    iterations, termination, usable = adjust_fixed_focal(model, seed)
    geometry = measure(model, index) if usable else None
    if geometry is not None and not all(map(math.isfinite, (geometry.reproj_rms_px, geometry.depth_ratio))):
        geometry, usable = None, False
    gnss = anchor.rmse_m(model) if anchor is not None and geometry is not None else None
    return ProfileRun(label_factor, geometry, iterations, termination, usable, gnss)


@dataclass(frozen=True)
class DepthProfile:
    """The delivered model's geometry, the k = 1 refit, the runs at each factor and (when it differs) at the prior."""

    delivered: ModelGeometry
    refit: ProfileRun
    runs: tuple[ProfileRun, ...]
    prior_run: ProfileRun | None
    epsilon: float
    anchor: GnssAnchor | None = None

    @property
    def usable(self) -> bool:
        """The k = 1 refit and every factor run converged to a usable solution with finite figures."""
        return bool(self.runs) and all(run.geometry is not None for run in (self.refit, *self.runs))

    @property
    def reference(self) -> ModelGeometry:
        """What every part compares with: the k = 1 refit (the delivered model while it has none)."""
        return self.refit.geometry or self.delivered

    def stiffness(self) -> float | None:
        """Mean over the factors of ``reproj_rms_px(k) / reproj_rms_px(1) - 1`` (1: the k = 1 refit)."""
        if not self.usable:
            return None
        return float(np.mean([run.geometry.reproj_rms_px / self.reference.reproj_rms_px - 1
                              for run in self.runs if run.geometry is not None]))

    def depth_per_focal(self) -> float | None:
        """Least-squares slope through k = 1 of ``depth_ratio / depth_ratio(1)`` against k."""
        if not self.usable:
            return None
        dk = np.array([run.factor - 1 for run in self.runs])
        dd = np.array([run.geometry.depth_ratio / self.reference.depth_ratio - 1
                       for run in self.runs if run.geometry is not None])
        return float(dk @ dd / (dk @ dk))

    def focal_tolerance_images(self) -> float | None:
        """``d * sqrt(epsilon / stiffness)`` with ``d`` the RMS of ``k - 1``; None (unbounded) when stiffness <= 0."""
        stiffness = self.stiffness()
        if stiffness is None or stiffness <= 0:
            return None
        d = math.sqrt(float(np.mean([(run.factor - 1) ** 2 for run in self.runs])))
        return d * math.sqrt(self.epsilon / stiffness)

    def gnss_width(self) -> GnssWidth | None:
        """The quadratic fit of ``gnss_rmse_m(k)^2`` over k = 1 and the factors (None without camera GNSS)."""
        if self.anchor is None or not self.usable:
            return None
        rmse = {run.factor: run.gnss_rmse_m for run in (self.refit, *self.runs)}
        return GnssWidth.fit(rmse, self.anchor.sigma_m, self.anchor.n)

    def focal_tolerance(self) -> float | None:
        """The images and the camera GNSS combined, ``(tol_i^-2 + tol_g^-2)^-1/2``, capped at 0.2 only after."""
        if not self.usable:
            return None
        width = self.gnss_width()
        return combined_tolerance((self.focal_tolerance_images(), width.tolerance() if width else None),
                                  FOCAL_TOLERANCE_CAP)

    def summary(self, metres_per_unit: float | None) -> dict[str, object]:
        """The profile's summary fields; depths in metres with a similarity, in model units (labelled) without."""
        scale = metres_per_unit if metres_per_unit is not None else 1.0
        depth = self.delivered.median_depth * scale
        tolerance, slope, width = self.focal_tolerance(), self.depth_per_focal(), self.gnss_width()
        uncertainty = tolerance * abs(slope) * depth if tolerance is not None and slope is not None else None
        optimum = width.optimum() if width is not None else None
        offset = (optimum - 1) * slope * depth if optimum is not None and slope is not None else None
        fields: dict[str, object] = {
            "depth_profile_status": "ok" if self.usable else "failed",
            "reproj_rms_px": self.delivered.reproj_rms_px, "depth_ratio": self.delivered.depth_ratio,
            "depth_stiffness": self.stiffness(), "depth_per_focal": slope, "focal_tolerance": tolerance,
            "focal_tolerance_images": self.focal_tolerance_images(),
            "focal_tolerance_gnss": width.tolerance() if width is not None else None,
            "focal_tolerance_gnss_raw": width.raw_tolerance() if width is not None else None,
            "focal_gnss_optimum": optimum,
            "focal_gnss_optimum_extrapolated": width.extrapolated() if width is not None else None,
            "depth_offset_gnss_m": offset,
            "depth_gnss_fit": {"a": width.a, "b": width.b, "c": width.c} if width is not None else None,
            "depth_gnss_sigma_m": self.anchor.sigma_m if self.anchor is not None else None,
            "depth_gnss_n": self.anchor.n if self.anchor is not None else 0,
            "depth_epsilon": self.epsilon, "depth_m": depth,
            "depth_units": "m" if metres_per_unit is not None else "model units",
            "depth_uncertainty_m": uncertainty,
            "depth_refit_run": self.refit.to_dict(self.reference, depth),
            "depth_runs": [run.to_dict(self.reference, depth) for run in self.runs],
            "depth_at_prior_m": None, "rms_rise_at_prior": None, "focal_factor_at_prior": None,
        }
        if self.prior_run is not None:
            row = self.prior_run.to_dict(self.reference, depth)
            fields.update(depth_at_prior_m=row["depth_m"], rms_rise_at_prior=row["rms_rise"],
                          focal_factor_at_prior=self.prior_run.factor, depth_prior_run=row)
        return fields


def depth_profile(reconstruction: pycolmap.Reconstruction, observations: Observations,
                  factors: Sequence[float] = DEFAULT_DEPTH_FACTORS, epsilon: float = DEFAULT_DEPTH_EPSILON,
                  seed: int = 0, prior_factors: Mapping[int, float] | None = None,
                  anchor: GnssAnchor | None = None) -> DepthProfile:
    """Refit the model at k = 1 and at each focal factor (and at the focal prior when ``prior_factors`` is given).

    ``prior_factors`` maps a camera id to ``prior / focal``; the run at the prior is labelled
    with their mean. ``anchor`` (the consensus inliers' GNSS) adds each refit's camera GNSS
    RMSE. The caller's model is never changed: every run works on a copy.
    """
    index = ObservationIndex.of(observations, reconstruction)
    delivered = measure(reconstruction, index)
    cameras = list(reconstruction.cameras)
    refit = profile_run(reconstruction, index, dict.fromkeys(cameras, 1.0), 1.0, seed, anchor)
    runs = tuple(profile_run(reconstruction, index, dict.fromkeys(cameras, k), k, seed, anchor) for k in factors)
    prior_run = None
    if prior_factors:
        label = float(np.mean(list(prior_factors.values())))
        prior_run = profile_run(reconstruction, index, prior_factors, label, seed, anchor)
    return DepthProfile(delivered, refit, runs, prior_run, epsilon, anchor)


def camera_heights(reconstruction: pycolmap.Reconstruction, observations: Observations,
                   to_enu: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> NDArray[np.float64]:
    """Per camera: its height above the median height of the points it observes (ENU metres).

    ``to_enu`` maps (n, 3) model coordinates to ENU metres (the similarity's ``apply``).
    """
    index = ObservationIndex.of(observations, reconstruction)
    xyz = point_positions(reconstruction, index)
    heights = []
    for image_id, (start, end) in observations.spans.items():
        if end <= start:
            continue
        centre = to_enu(np.asarray(reconstruction.image(image_id).projection_center(), dtype=np.float64).reshape(1, 3))
        ground = to_enu(xyz[start:end])
        heights.append(float(centre[0, 2] - np.median(ground[:, 2])))
    return np.asarray(heights, dtype=np.float64)
