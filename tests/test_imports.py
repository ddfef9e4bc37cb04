"""Start-up cost: every command imports only what it uses (issue 14).

A batch script calls ``colmap-holdout`` once per workspace, so a module imported at
start-up is paid once per workspace. Each check here runs in a fresh interpreter
(``sys.modules`` of this test process is full of everything) and lists the heavy modules
that must not be loaded, so the cost cannot creep back.
"""

from __future__ import annotations

import inspect
import json
import subprocess
import sys
from pathlib import Path

import click
import pytest

from colmap_holdout.commands import COMMANDS, cli

#: The modules that cost most to import (seconds measured on the 2-core CI machine).
HEAVY = (
    "scipy.stats",   # 0.43 s: stats (correlation, AUROC bootstrap)
    "statsmodels",   # meta-analysis and power in stats
    "networkx",      # 0.11 s: graph
    "matplotlib",    # plot
    "dask",          # --dask-scheduler only
    "distributed",
    "pyproj",        # 0.05 s: GNSS frames and CRSs in align/check/report/sweep
    "laspy",         # --reference-surface only (the surface extra)
    "rasterio",
    "plyfile",       # PLY products (the surface extra)
)

#: Heavy modules each command's module may load when imported, and why. None may: every
#: heavy module is imported by the library function that needs it, when it runs.
ALLOWED_AT_IMPORT: dict[str, tuple[str, ...]] = {name: () for name in COMMANDS}

#: ``score`` and ``check`` are what a batch loop calls once per workspace; their modules also
#: leave out rich (it draws the tables and the bar, and a ``--quiet`` or ``--json -`` run draws
#: nothing) and multiprocessing (only ``check --workers N`` starts a pool).
LOOP_COMMANDS_ALSO_WITHOUT = ("rich", "multiprocessing")


def loaded_after(code: str, cwd: Path | None = None) -> set[str]:
    """The names in ``sys.modules`` of a fresh interpreter after running ``code``."""
    script = ("import atexit, json, sys\n"
              "atexit.register(lambda: sys.__stderr__.write('MODULES=' + json.dumps(sorted(sys.modules)) + '\\n'))\n"
              + code)
    answer = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=cwd, timeout=120)
    lines = [line for line in answer.stderr.splitlines() if line.startswith("MODULES=")]
    assert lines, f"no module list (exit {answer.returncode}): {answer.stderr[-2000:]}"
    return set(json.loads(lines[-1].removeprefix("MODULES=")))


def heavy_in(modules: set[str]) -> set[str]:
    """The heavy modules (or their submodules) among ``modules``."""
    return {name for name in HEAVY if any(m == name or m.startswith(name + ".") for m in modules)}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_importing_a_command_loads_no_heavy_module(name: str) -> None:
    modules = loaded_after(f"import colmap_holdout.commands.{name}")
    assert f"colmap_holdout.commands.{name}" in modules
    assert heavy_in(modules) <= set(ALLOWED_AT_IMPORT[name]), f"{name} imports {heavy_in(modules)} at start-up"


def test_importing_a_command_loads_no_other_command() -> None:
    modules = loaded_after("import colmap_holdout.commands.score")
    others = {f"colmap_holdout.commands.{name}" for name in COMMANDS if name != "score"}
    assert not modules & others


def top_level(modules: set[str], names: tuple[str, ...]) -> set[str]:
    """The modules of ``modules`` that are, or are inside, one of the packages ``names``."""
    return {m for m in modules if m.split(".")[0] in names}


@pytest.mark.parametrize("name", ["score", "check"])
def test_the_commands_of_a_batch_loop_do_not_load_rich_or_multiprocessing(name: str) -> None:
    modules = loaded_after(f"import colmap_holdout.commands.{name}")
    assert not top_level(modules, LOOP_COMMANDS_ALSO_WITHOUT)


def test_help_imports_no_command_and_not_pycolmap() -> None:
    modules = loaded_after("from colmap_holdout.commands import main\n"
                           "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n")
    assert not {m for m in modules if m.startswith("colmap_holdout.commands.")}
    assert "pycolmap" not in modules and "numpy" not in modules
    assert not heavy_in(modules)


def run_main(args: list[str]) -> str:
    return ("from colmap_holdout.commands import main\n"
            f"try:\n    main({args!r})\nexcept SystemExit as exc:\n    assert exc.code == 0, exc.code\n")


def test_a_quiet_score_run_loads_no_heavy_module_and_not_rich(tmp_path: Path) -> None:
    modules = loaded_after(run_main(["score", "--sample", "-q"]), cwd=tmp_path)
    assert (tmp_path / "holdout_score.json").is_file()
    assert not heavy_in(modules)
    assert not top_level(modules, LOOP_COMMANDS_ALSO_WITHOUT)


def test_a_check_run_loads_pyproj_only_for_its_gnss(tmp_path: Path) -> None:
    """The sample has GNSS pose priors: the external finding needs pyproj (its local ENU frame), nothing else.

    No image file is read either, so neither the EXIF reader nor the XMP parser is imported.
    """
    modules = loaded_after(run_main(["check", "--sample", "-q"]), cwd=tmp_path)
    assert (tmp_path / "holdout_check.json").is_file()
    assert heavy_in(modules) == {"pyproj"}
    assert not top_level(modules, LOOP_COMMANDS_ALSO_WITHOUT + ("exifread", "defusedxml"))


def test_the_static_help_table_is_each_command_docstring_first_paragraph() -> None:
    ctx = click.Context(cli, info_name="colmap-holdout")
    for name, short in COMMANDS.items():
        command = cli.get_command(ctx, name)
        assert command is not None and command.name == name
        first_paragraph = " ".join(inspect.cleandoc(command.help or "").split("\n\n")[0].split())
        assert short == first_paragraph, f"COMMANDS[{name!r}] is not the first paragraph of its docstring"


def test_help_lists_the_commands_exactly_as_an_eager_group_would() -> None:
    ctx = click.Context(cli, info_name="colmap-holdout", max_content_width=100)
    lazy = ctx.make_formatter()
    cli.format_commands(ctx, lazy)
    commands = {name: cli.get_command(ctx, name) for name in COMMANDS}
    eager_group = click.Group("colmap-holdout", commands={k: v for k, v in commands.items() if v is not None})
    eager_ctx = click.Context(eager_group, info_name="colmap-holdout", max_content_width=100)
    eager = eager_ctx.make_formatter()
    click.Group.format_commands(eager_group, eager_ctx, eager)
    assert lazy.getvalue() == eager.getvalue()
    assert all(f"  {name} " in lazy.getvalue() for name in COMMANDS)


def test_an_unknown_command_is_one_line_exit_2() -> None:
    answer = subprocess.run([sys.executable, "-m", "colmap_holdout", "scroe"], capture_output=True, text=True)
    assert answer.returncode == 2
    assert answer.stderr.strip() == "colmap-holdout: error: No such command 'scroe'."
