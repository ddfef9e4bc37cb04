"""The library's layers, bottom up, and a check that no import runs against them.

A module may import from its own part, or from a part in a lower layer; never from a
part beside it or above it. ``commands`` is the top: nothing in the library imports it.
The root ``colmap_holdout/__init__.py`` re-exports the public functions, so it sits at
the top as well, and the library reads its version and caveat from ``colmap_holdout.meta``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "colmap_holdout"

#: Part of the package (its first name below ``colmap_holdout``) -> layer. The bottom layer
#: (workspace I/O, SQLite, errors) may import freely within itself; above it, a part sees
#: only itself and lower layers.
LAYERS: dict[str, int] = {
    "errors": 0, "meta": 0, "durable": 0, "sample": 0,
    "db": 1,
    "io": 2,
    "holdout": 3,
    "remap": 4, "harness": 4, "accuracy": 4,
    "delivery": 5, "experiments": 5,
    "commands": 6, "__main__": 6, "": 6,
}

#: Layers whose parts may not import each other (the bottom and the top may).
SEALED = {3, 4, 5}


def part_of(module: str, package: str) -> str:
    """``pkg.accuracy.align`` -> ``accuracy``; the package itself -> ``""``."""
    names = module.split(".")
    return names[1] if len(names) > 1 else ""


def module_name(path: Path, root: Path, package: str) -> str:
    relative = path.relative_to(root).with_suffix("")
    parts = [package, *relative.parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, module: str, package: str) -> list[tuple[int, str]]:
    """Every ``package.*`` module this file imports (at any depth), with its line."""
    is_package = path.name == "__init__.py"
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            if target == package:  # ``from pkg import part`` imports the part; any other name, the root
                found += [(node.lineno, f"{target}.{alias.name}" if alias.name in LAYERS else target)
                          for alias in node.names]
            else:  # each name, as a submodule or an attribute: ``from pkg.part import mod`` imports ``pkg.part.mod``
                found += [(node.lineno, f"{target}.{alias.name}") for alias in node.names]
    return [(line, name) for line, name in found if name == package or name.startswith(package + ".")]


def layering_violations(root: Path, package: str, layers: dict[str, int]) -> list[str]:
    """``file:line: a imports b`` for each import against the layers (or from an unknown part)."""
    problems = []
    for path in sorted(root.rglob("*.py")):
        module = module_name(path, root, package)
        source = part_of(module, package)
        for line, target in imported_modules(path, module, package):
            destination = part_of(target, package)
            if destination == source:
                continue
            where = f"{path.relative_to(root.parent)}:{line}: {source or package} imports {destination or package}"
            if source not in layers or destination not in layers:
                problems.append(f"{where} (a part with no layer)")
            elif layers[destination] > layers[source] or layers[destination] == layers[source] in SEALED:
                problems.append(where)
    return problems


def test_the_library_imports_only_downward() -> None:
    assert layering_violations(PACKAGE, "colmap_holdout", LAYERS) == []


def test_every_part_has_a_docstring_naming_its_purpose() -> None:
    for part in (p for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()):
        assert ast.get_docstring(ast.parse((part / "__init__.py").read_text())), part


def write(root: Path, relative: str, text: str = "") -> None:
    path = root / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


@pytest.fixture
def toy_package(tmp_path: Path) -> Path:
    """A small package laid out like the real one, importing only downward."""
    root = tmp_path / "toy"
    write(root, "__init__.py")
    write(root, "io/__init__.py")
    write(root, "io/files.py", "import json\n")
    write(root, "holdout/__init__.py")
    write(root, "holdout/score.py", "from toy.io.files import json\nfrom . import helper\n")
    write(root, "holdout/helper.py")
    write(root, "accuracy/__init__.py")
    write(root, "accuracy/align.py", "from toy.holdout import score\n")
    write(root, "commands/__init__.py", "from toy.accuracy.align import score\n")
    return root


def test_a_downward_package_passes(toy_package: Path) -> None:
    assert layering_violations(toy_package, "toy", LAYERS) == []


@pytest.mark.parametrize(("relative", "text", "expected"), [
    ("holdout/score.py", "from toy.commands import render\n", "toy/holdout/score.py:1: holdout imports commands"),
    ("io/files.py", "def f():\n    import toy.holdout.score\n", "toy/io/files.py:2: io imports holdout"),
    ("holdout/helper.py", "from ..accuracy import align\n", "toy/holdout/helper.py:1: holdout imports accuracy"),
    ("accuracy/align.py", "from toy import CAVEAT\n", "toy/accuracy/align.py:1: accuracy imports toy"),
])
def test_a_planted_upward_import_fails(toy_package: Path, relative: str, text: str, expected: str) -> None:
    write(toy_package, relative, text)
    assert layering_violations(toy_package, "toy", LAYERS) == [expected]


def test_a_sideways_import_fails(toy_package: Path) -> None:
    write(toy_package, "remap/__init__.py")
    write(toy_package, "remap/stability.py", "from toy import accuracy\n")
    assert layering_violations(toy_package, "toy", LAYERS) == ["toy/remap/stability.py:1: remap imports accuracy"]


def unit_of(module: str) -> str:
    """A module's sub-package or top-level module in its part: ``pkg.accuracy.control.gcps`` -> ``accuracy.control``."""
    return ".".join(module.split(".")[1:3])


def unit_cycles(root: Path, package: str) -> list[list[str]]:
    """The import cycles between units (sub-packages, or a part's top-level modules), each sorted."""
    import networkx as nx

    graph = nx.DiGraph()
    for path in sorted(root.rglob("*.py")):
        source = unit_of(module_name(path, root, package))
        for _line, target in imported_modules(path, module_name(path, root, package), package):
            destination = unit_of(target)
            if destination != source and destination.split(".")[0] == source.split(".")[0]:
                graph.add_edge(source, destination)
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_no_import_cycle_between_sub_packages() -> None:
    assert unit_cycles(PACKAGE, "colmap_holdout") == []


def test_a_planted_cycle_between_sub_packages_fails(toy_package: Path) -> None:
    write(toy_package, "accuracy/gnss/__init__.py", "from toy.accuracy import align\n")
    assert unit_cycles(toy_package, "toy") == []  # one way only
    write(toy_package, "accuracy/align.py", "from toy.holdout import score\nfrom toy.accuracy.gnss import fix\n")
    assert unit_cycles(toy_package, "toy") == [["accuracy.align", "accuracy.gnss"]]
