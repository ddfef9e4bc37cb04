"""colmap-holdout: track-leakage-free hold-out self-validation for COLMAP reconstructions.

A passing self-consistency score does not certify accuracy: it flags fragmentation and
cannot see a coherent global distortion. Only an external reference can (see ``align``).
"""

__version__ = "0.1.0"

CAVEAT = (
    "A passing self-consistency score does not certify accuracy: it flags fragmentation, "
    "but it cannot see a coherent global distortion. Only an external reference "
    "(GNSS, GCPs, a scale bar) can."
)
