"""OpenSfM datasets and OpenDroneMap projects, read in one pass (SPEC "OpenSfM and OpenDroneMap deliveries").

The steps run one way: :mod:`.layout` finds where the files are, :mod:`.files` reads each
once, and :mod:`.model` converts them into the scored component's pycolmap model (cameras
from :mod:`.cameras`) and the delivery's extras. :mod:`colmap_holdout.io.workspace` calls
:func:`read_delivery` and builds the :class:`Workspace`; nothing here calls back into it.
:mod:`.points` turns the tracks into pycolmap 3D points for the depth profile only.
"""

from colmap_holdout.io.opensfm.layout import DeliveryLayout, locate_delivery, reject_without_database
from colmap_holdout.io.opensfm.model import DeliveredModel, read_delivery

__all__ = ["DeliveredModel", "DeliveryLayout", "locate_delivery", "read_delivery", "reject_without_database"]
