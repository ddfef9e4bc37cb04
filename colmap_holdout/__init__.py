"""colmap-holdout: track-leakage-free hold-out self-validation for COLMAP reconstructions.

A passing self-consistency score does not certify accuracy: it flags fragmentation and
cannot see a coherent global distortion. Only an external reference can (see ``align``).

The functions a notebook calls are re-exported here and imported on first use, so
``import colmap_holdout`` stays cheap::

    from colmap_holdout import ScoreParameters, load_workspace, score_workspace
    result = score_workspace(load_workspace("project"), ScoreParameters())
    result.summary["confidence"]

The layers, bottom up (``tests/test_layering.py`` keeps them): ``io``, ``db`` and
``errors``; then ``holdout``; then ``remap``, ``harness`` and ``accuracy``; then
``delivery`` and ``experiments``; then ``commands``, the only one that prints.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from colmap_holdout.meta import CAVEAT, __version__

if TYPE_CHECKING:
    from colmap_holdout.accuracy.align import AlignParameters, align_workspace
    from colmap_holdout.delivery.check import CheckParameters, CheckResult, check_workspace
    from colmap_holdout.delivery.report.html import render_report
    from colmap_holdout.experiments.sweep import SweepParameters, sweep_workspace
    from colmap_holdout.experiments.variant_sweep import VariantSettings, resolve_variant_input, sweep_variants
    from colmap_holdout.experiments.variants import Variant, load_variants
    from colmap_holdout.harness.degrade import Source, corrupt_workspace, subsample_workspace
    from colmap_holdout.holdout.score import ScoreParameters, score_workspace
    from colmap_holdout.io.result import Result
    from colmap_holdout.io.workspace import Workspace, load_workspace
    from colmap_holdout.remap.stability import RemapInput, RemapParameters, remap_workspace

#: Public name -> the module that defines it.
PUBLIC = {
    "AlignParameters": "colmap_holdout.accuracy.align",
    "align_workspace": "colmap_holdout.accuracy.align",
    "CheckParameters": "colmap_holdout.delivery.check",
    "CheckResult": "colmap_holdout.delivery.check",
    "check_workspace": "colmap_holdout.delivery.check",
    "render_report": "colmap_holdout.delivery.report.html",
    "SweepParameters": "colmap_holdout.experiments.sweep",
    "sweep_workspace": "colmap_holdout.experiments.sweep",
    "VariantSettings": "colmap_holdout.experiments.variant_sweep",
    "resolve_variant_input": "colmap_holdout.experiments.variant_sweep",
    "sweep_variants": "colmap_holdout.experiments.variant_sweep",
    "Variant": "colmap_holdout.experiments.variants",
    "load_variants": "colmap_holdout.experiments.variants",
    "Source": "colmap_holdout.harness.degrade",
    "corrupt_workspace": "colmap_holdout.harness.degrade",
    "subsample_workspace": "colmap_holdout.harness.degrade",
    "ScoreParameters": "colmap_holdout.holdout.score",
    "score_workspace": "colmap_holdout.holdout.score",
    "Result": "colmap_holdout.io.result",
    "Workspace": "colmap_holdout.io.workspace",
    "load_workspace": "colmap_holdout.io.workspace",
    "RemapInput": "colmap_holdout.remap.stability",
    "RemapParameters": "colmap_holdout.remap.stability",
    "remap_workspace": "colmap_holdout.remap.stability",
}

__all__ = [
    "CAVEAT", "__version__",
    "AlignParameters",
    "align_workspace",
    "CheckParameters",
    "CheckResult",
    "check_workspace",
    "render_report",
    "SweepParameters",
    "sweep_workspace",
    "VariantSettings",
    "resolve_variant_input",
    "sweep_variants",
    "Variant",
    "load_variants",
    "Source",
    "corrupt_workspace",
    "subsample_workspace",
    "ScoreParameters",
    "score_workspace",
    "Result",
    "Workspace",
    "load_workspace",
    "RemapInput",
    "RemapParameters",
    "remap_workspace",
]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562)."""
    if name not in PUBLIC:
        raise AttributeError(f"module 'colmap_holdout' has no attribute {name!r}")
    value = getattr(import_module(PUBLIC[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
