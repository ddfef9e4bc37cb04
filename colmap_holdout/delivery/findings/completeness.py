"""Completeness: the registration rate, the number of models and the scored model's share of the images."""

from __future__ import annotations

from typing import Any

from colmap_holdout.delivery.findings.finding import COMPLETENESS, FAIL, PASS, UNVERIFIED, Finding


def completeness_finding(score_summary: dict[str, Any], min_registration: float,
                         images: str = "database images") -> Finding:
    """Registration rate, number of models and the scored model's share of the registered images.

    ``images`` names what the rate counts: a COLMAP database's images, an OpenSfM/ODM project's.
    """
    models = score_summary["models"]
    n_models = len(models)
    total_registered = sum(model["n_registered"] for model in models)
    scored = score_summary["n_registered"]
    share = scored / total_registered if total_registered else None
    rate = score_summary["registration_rate"]
    n_database = score_summary["n_database_images"]
    evidence = {"registration_rate": rate, "n_registered": scored, "n_database_images": n_database,
                "n_models": n_models, "scored_model": score_summary["scored_model"],
                "scored_model_share": share, "min_registration": min_registration,
                "models": [{"index": m["index"], "n_registered": m["n_registered"]} for m in models]}
    lines = [f"registration rate: {rate:.3f} ({scored}/{n_database} {images} in the scored model)"
             if rate is not None else f"registration rate: unknown (no database); {scored} images registered",
             f"models: {n_models}" + (f" (the scored model holds {share:.1%} of the {total_registered} registered "
                                      "images)" if n_models > 1 and share is not None else "")]
    problems = []
    if n_models > 1:
        sizes = ", ".join(f"sparse/{m['index']}: {m['n_registered']}" for m in models)
        problems.append(f"the delivery is split into {n_models} models ({sizes} images)")
    if rate is not None and rate < min_registration:
        problems.append(f"registration rate {rate:.3f} is below --min-registration {min_registration:g}")
    if problems:
        return Finding(COMPLETENESS, FAIL, "; ".join(problems), lines, evidence)
    if rate is None:
        return Finding(COMPLETENESS, UNVERIFIED, "one model, but no database to count the unregistered images",
                       lines, evidence)
    return Finding(COMPLETENESS, PASS, f"one model holding {rate:.1%} of the images "
                   f"(at least {min_registration:.0%} required)", lines, evidence)
