"""The findings of a check, one module each with its own rules: completeness, consistency, cameras, 3D points.

- **Completeness**: the registration rate, the number of models and the share of the
  registered images that sit in the scored model. FAIL below ``min_registration`` or when
  the delivery is split into several models.
- **Internal consistency**: the hold-out score. No evaluable score is a FAIL; a confidence
  below 1.0 or a held-out view that failed is a fragmentation WARNING; otherwise PASS,
  worded "internally consistent", never "accurate".
- **External accuracy** (the cameras): FAIL whenever the consensus fit finds an outlier
  (each is named with its residual) or finds no consensus at all. Otherwise the
  cross-validation RMSE over every consensus inlier (``cv_rmse_m``), or with
  ``--model-frame`` the RMSE of the model as delivered (no fit), against a tolerance in
  metres; where the GCPs fix the frame, the checkpoints. PASS within, FAIL beyond,
  UNVERIFIED without any external reference.
- **3D points**: the GCP checkpoints and a reference surface decide: PASS within the
  tolerance, FAIL beyond it. Without them the depth profile decides: FAIL when the camera
  GNSS puts the focal length elsewhere, PASS when ``depth_uncertainty_m`` (plus that
  offset) is within the tolerance, otherwise UNVERIFIED. A red focal drift and a
  barometric ratio off by more than 5% are warnings.
"""

from colmap_holdout.delivery.findings.completeness import completeness_finding
from colmap_holdout.delivery.findings.consistency import internal_finding
from colmap_holdout.delivery.findings.external import external_finding, no_reference_finding
from colmap_holdout.delivery.findings.finding import FAIL, PASS, UNVERIFIED, WARNING, Finding, overall_verdict
from colmap_holdout.delivery.findings.points import no_points_finding, points_finding

__all__ = [
    "FAIL", "PASS", "UNVERIFIED", "WARNING", "Finding", "completeness_finding", "external_finding",
    "internal_finding", "no_points_finding", "no_reference_finding", "overall_verdict", "points_finding",
]
