"""The cameras against their GNSS: the consensus fit, the cross-validation, the residual shapes, as delivered."""

from colmap_holdout.accuracy.cameras.consensus import Consensus, ConsensusOptions, consensus_fit
from colmap_holdout.accuracy.cameras.crossval import CrossValidation, cross_validate
from colmap_holdout.accuracy.cameras.delivered import Delivered, ModelFrame, deliver, parse_model_frame
from colmap_holdout.accuracy.cameras.shapes import ResidualShapes, residual_shapes

__all__ = [
    "Consensus", "ConsensusOptions", "CrossValidation", "Delivered", "ModelFrame", "ResidualShapes", "consensus_fit",
    "cross_validate", "deliver", "parse_model_frame", "residual_shapes",
]
