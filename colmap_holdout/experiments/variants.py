"""Natural pipeline variants (SPEC "Natural pipeline variants"): named sets of pycolmap options.

A variant file (``--variants FILE``, TOML or JSON) holds a list ``variants``; each entry has
a ``name`` and flat keys named as pycolmap names the options:

- SIFT extraction: ``max_num_features``, ``first_octave``, ``num_octaves``, ``peak_threshold``
  (``FeatureExtractionOptions.sift``);
- matching: ``max_ratio``, ``cross_check`` (``FeatureMatchingOptions.sift``) and
  ``min_num_inliers`` (``TwoViewGeometryOptions``);
- pairing: ``pairing`` (``exhaustive`` or ``sequential``) and ``overlap``
  (``SequentialPairingOptions.overlap``);
- mapper: ``mapper`` (``incremental`` or ``global``).

A key left out takes the ``baseline`` value; an unknown key or a bad value is bad input.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from colmap_holdout.errors import BadInputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

PAIRINGS = ("exhaustive", "sequential")
MAPPERS = ("incremental", "global")
#: The keys that decide the feature database (variants equal on these share one extraction).
EXTRACTION_KEYS = ("max_num_features", "first_octave", "num_octaves", "peak_threshold")
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


def check_variant(variant: Variant) -> None:
    """Bad input (one line naming the variant and the key) for a value pycolmap would not take."""
    where = f"variant {variant.name!r}"
    if not isinstance(variant.name, str) or not NAME_PATTERN.match(variant.name):
        raise BadInputError(f"variant name {variant.name!r}: use letters, digits, '_', '.' or '-' (at most 64)")
    rules: tuple[tuple[str, bool, str], ...] = (
        ("max_num_features", variant.max_num_features >= 1, "must be at least 1"),
        ("first_octave", -1 <= variant.first_octave <= 8, "must be between -1 and 8"),
        ("num_octaves", 1 <= variant.num_octaves <= 16, "must be between 1 and 16"),
        ("peak_threshold", 0 < variant.peak_threshold < 1, "must be in (0, 1)"),
        ("max_ratio", 0 < variant.max_ratio <= 1, "must be in (0, 1]"),
        ("min_num_inliers", variant.min_num_inliers >= 1, "must be at least 1"),
        ("pairing", variant.pairing in PAIRINGS, f"must be one of {', '.join(PAIRINGS)}"),
        ("overlap", variant.overlap >= 1, "must be at least 1"),
        ("mapper", variant.mapper in MAPPERS, f"must be one of {', '.join(MAPPERS)}"),
    )
    for key, ok, rule in rules:
        if not ok:
            raise BadInputError(f"{where}: {key} = {getattr(variant, key)!r} {rule}")


@dataclass(frozen=True)
class Variant:
    """One pipeline variant: its name and pycolmap's options (COLMAP's defaults, 8192 features)."""

    name: str = "baseline"
    max_num_features: int = 8192
    first_octave: int = -1
    num_octaves: int = 4
    peak_threshold: float = 0.02 / 3
    max_ratio: float = 0.8
    cross_check: bool = True
    min_num_inliers: int = 15
    pairing: str = "exhaustive"
    overlap: int = 10
    mapper: str = "incremental"

    def __post_init__(self) -> None:
        check_variant(self)

    @property
    def extraction(self) -> dict[str, Any]:
        """The extraction options alone (the key of the shared feature database)."""
        return {key: getattr(self, key) for key in EXTRACTION_KEYS}

    def options(self) -> dict[str, Any]:
        """Every option but the name (a finished row is reused only while these are unchanged)."""
        data = dataclasses.asdict(self)
        data.pop("name")
        return data


BASELINE = Variant()
#: The default grid: the knobs a practitioner turns (SPEC).
DEFAULT_VARIANTS: tuple[Variant, ...] = (
    BASELINE,
    Variant(name="budget_2048", max_num_features=2048),
    Variant(name="shallow_pyramid", first_octave=0, num_octaves=3),
    Variant(name="strict_matching", max_ratio=0.7, min_num_inliers=30),
    Variant(name="sequential", pairing="sequential", overlap=5),
)
OPTION_TYPES: dict[str, type] = {f.name: type(getattr(BASELINE, f.name)) for f in dataclasses.fields(Variant)}


def coerce(name: str, key: str, value: object) -> object:
    """One value of a variant file as the option's type (an int is a fine float; a bool is no number)."""
    wanted = OPTION_TYPES[key]
    where = f"variant {name!r}: {key} = {value!r}"
    if wanted is bool:
        if not isinstance(value, bool):
            raise BadInputError(f"{where} must be true or false")
        return value
    if wanted is str:
        if not isinstance(value, str):
            raise BadInputError(f"{where} must be a string")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BadInputError(f"{where} must be a number")
    if wanted is int:
        if isinstance(value, float) and not value.is_integer():
            raise BadInputError(f"{where} must be an integer")
        return int(value)
    if not math.isfinite(float(value)):
        raise BadInputError(f"{where} must be a finite number")
    return float(value)


def variant_from_entry(entry: object, index: int) -> Variant:
    """One entry of the ``variants`` list (flat keys; a missing key takes baseline's value)."""
    if not isinstance(entry, dict):
        raise BadInputError(f"variants[{index}] is not a table of options")
    name = entry.get("name")
    if not isinstance(name, str):
        raise BadInputError(f"variants[{index}] has no name (each variant needs name = \"...\")")
    known = set(OPTION_TYPES) - {"name"}
    for key in entry:
        if key != "name" and key not in known:
            raise BadInputError(f"variant {name!r}: unknown option {key!r} (known: {', '.join(sorted(known))})")
    values: dict[str, Any] = {key: coerce(name, key, value) for key, value in entry.items() if key != "name"}
    return dataclasses.replace(BASELINE, name=name, **values)


def parse_variants(data: object, source: str) -> tuple[Variant, ...]:
    """The variants of a parsed file: a list ``variants`` of entries with unique names."""
    if not isinstance(data, dict) or "variants" not in data:
        raise BadInputError(f"{source}: no list 'variants' (write [[variants]] tables in TOML, or "
                            "{\"variants\": [...]} in JSON)")
    extra = sorted(set(data) - {"variants"})
    if extra:
        raise BadInputError(f"{source}: unknown top-level key {extra[0]!r} (only 'variants')")
    entries = data["variants"]
    if not isinstance(entries, list) or not entries:
        raise BadInputError(f"{source}: 'variants' must be a non-empty list")
    variants = tuple(variant_from_entry(entry, i) for i, entry in enumerate(entries))
    names = [v.name for v in variants]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise BadInputError(f"{source}: variant {twice[0]!r} is given twice")
    return variants


def load_variants(path: Path) -> tuple[Variant, ...]:
    """Read ``--variants FILE``: JSON if it ends in ``.json``, else TOML."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BadInputError(f"--variants file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"cannot read --variants file {path}: {exc}") from None
    try:
        data: object = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise BadInputError(f"{path}: not valid {'JSON' if path.suffix.lower() == '.json' else 'TOML'}: "
                            f"{str(exc).splitlines()[0]}") from None
    return parse_variants(data, str(path))


def extraction_groups(variants: Sequence[Variant]) -> dict[str, list[Variant]]:
    """The variants by shared extraction, keyed by the first variant's name that uses it."""
    groups: dict[str, list[Variant]] = {}
    owners: dict[tuple[Any, ...], str] = {}
    for variant in variants:
        key = tuple(variant.extraction.values())
        owner = owners.setdefault(key, variant.name)
        groups.setdefault(owner, []).append(variant)
    return groups
