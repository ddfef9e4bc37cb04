"""The package's version and the caveat every verdict carries (imported from the bottom layer up)."""

__version__ = "0.1.0"

CAVEAT = (
    "A passing self-consistency score does not certify accuracy: it flags fragmentation, "
    "but it cannot see a coherent global distortion. Only an external reference "
    "(GNSS, GCPs, a scale bar) can."
)
