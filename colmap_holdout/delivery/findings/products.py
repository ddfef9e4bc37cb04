"""Products: the delivery's dense clouds and DSMs against surveyed check heights (SPEC "Elevation", "Verdicts").

Present when the delivery holds a product or ``--product`` names one. FAIL if any product
FAILs, else UNVERIFIED if any is (a product found but not tested is: "products not tested:
give --checkpoints"), else PASS. Each product is judged on its NVA RMSE against the
vertical tolerance, with 3 or more measured points to PASS.
"""

from __future__ import annotations

from typing import Any

from colmap_holdout.delivery.findings.finding import FAIL, PASS, PRODUCTS, UNVERIFIED, Finding


def elevation_entries(s: dict[str, Any]) -> list[dict[str, Any]]:
    """The products' ``summary.elevation`` entries (every surface but the 3D points)."""
    return [entry for entry in s.get("elevation") or [] if entry["kind"] != "points3D"]


def surface_line(entry: dict[str, Any]) -> str:
    """One surface's verdict, count and NVA figures in a line."""
    nva = entry["nva"]
    figures = (f"NVA RMSE {nva['rmse_m']:.3f} m, bias {nva['mean_m']:+.3f} m over {nva['n']} points"
               if nva["n"] else "no measured NVA point")
    counts = ", ".join(f"{entry[key]} {label}" for key, label in (
        ("n_no_surface", "without surface"), ("n_steep", "steep"), ("n_excluded", "excluded"),
        ("n_control", "control")) if entry[key])
    return f"{entry['surface']} ({entry['kind']}): {entry['verdict']} - {figures}" + (f"; {counts}" if counts else "")


def has_products(s: dict[str, Any]) -> bool:
    """Whether the delivery holds or was given a product (the Products finding is then present)."""
    return bool(elevation_entries(s) or s.get("products_untested"))


def products_finding(s: dict[str, Any], tolerance_m: float, tolerance_label: str | None = None) -> Finding:
    """The Products finding from the elevation entries and the untested products of a summary."""
    entries = elevation_entries(s)
    untested = s.get("products_untested") or []
    label = tolerance_label or f"{tolerance_m:g} m"
    lines = [f"vertical tolerance: {label} (NVA RMSE)"] + [surface_line(e) for e in entries]
    lines += [f"{u['product']}: not tested ({u['reason']})" for u in untested]
    warnings = [f"{e['surface']}: {w}" for e in entries for w in e["warnings"]]
    evidence = {"vertical_tolerance_m": tolerance_m, "products": [
        {key: e[key] for key in ("surface", "kind", "verdict", "n_measured")} | {"rmse_m": e["nva"]["rmse_m"]}
        for e in entries], "untested": untested}
    verdicts = [e["verdict"] for e in entries] + [UNVERIFIED] * len(untested)
    failed = [e for e in entries if e["verdict"] == FAIL]
    if failed:
        named = "; ".join(f"{e['surface']}: {e['verdict_reason']}" for e in failed)
        return Finding(PRODUCTS, FAIL, f"products beyond the vertical tolerance {label}: {named}", lines, evidence,
                       warnings)
    if UNVERIFIED in verdicts:
        reasons = [f"{e['surface']} ({e['verdict_reason']})" for e in entries if e["verdict"] == UNVERIFIED]
        if untested:
            reasons.append("products not tested: give --checkpoints" if all(
                u["reason"].startswith("products not tested") for u in untested)
                else ", ".join(f"{u['product']} not tested" for u in untested))
        return Finding(PRODUCTS, UNVERIFIED, "; ".join(reasons), lines, evidence, warnings)
    worst = max((e["nva"]["rmse_m"] for e in entries), default=0.0)
    return Finding(PRODUCTS, PASS, f"every product within the vertical tolerance: NVA RMSE {worst:.3f} m <= {label} "
                   f"({len(entries)} product(s))", lines, evidence, warnings)
