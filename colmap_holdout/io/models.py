"""The models a workspace holds and the rule that picks the scored one (SPEC "Terms")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class ModelSummary:
    """One model found in the workspace (a ``sparse/N`` folder, or a component of a reconstruction JSON)."""

    index: int
    path: Path
    n_registered: int
    n_points3D: int


def choose_scored(models: list[ModelSummary]) -> ModelSummary:
    """The model with the most registered images; ties go to the lowest folder number."""
    return min(models, key=lambda m: (-m.n_registered, m.index))
