"""Plumbing shared by the commands: workspace from options, output paths, emitting results."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from colmap_holdout.errors import BadInputError, HoldoutError, NoEvaluableViewsError, internal_error_message
from colmap_holdout.holdout.score import Progress
from colmap_holdout.holdout.split import read_holdout_list
from colmap_holdout.io.output import resolve_output, to_json, write_json_atomic
from colmap_holdout.io.result import STATUS_ERROR, STATUS_NO_EVALUABLE, Result
from colmap_holdout.io.workspace import Workspace, load_workspace
from colmap_holdout.sample import sample_workspace

if TYPE_CHECKING:
    from rich.console import Console

T = TypeVar("T")


def load_from_options(workspace: Path | None, input_path: Path | None, database_path: Path | None,
                      image_path: Path | None, sample: bool) -> Workspace:
    """Load the workspace the options name (``--sample`` for the bundled one)."""
    if sample:
        if workspace is not None or input_path is not None:
            raise BadInputError("--sample cannot be combined with WORKSPACE or --input_path")
        workspace = sample_workspace()
    return load_workspace(workspace, input_path=input_path, database_path=database_path, image_path=image_path)


def explicit_holdout(holdout: tuple[str, ...], holdout_list: Path | None) -> tuple[str, ...]:
    """Names from ``--holdout`` and ``--holdout-list`` together."""
    names = list(holdout)
    if holdout_list is not None:
        names += read_holdout_list(holdout_list)
        if not names:
            raise BadInputError(f"--holdout-list {holdout_list} names no image")
    return tuple(names)


def output_folder(workspace: Workspace, sample: bool) -> Path:
    """Default output folder: next to sparse/, or the current folder for the bundled sample."""
    return Path.cwd() if sample else workspace.root


def planned_output(default: Path, output: Path | None, json_target: str | None, force: bool) -> Path | None:
    """Decide where the JSON goes before any work starts (None: stdout)."""
    if json_target == "-":
        return None
    return resolve_output(default, output, force)


def console_for(json_target: str | None) -> Console:
    """Human output goes to stderr when stdout carries the JSON."""
    from rich.console import Console

    return Console(stderr=json_target == "-", highlight=False)


def with_progress(console: Console | None, run: Callable[[Progress | None], T]) -> T:
    """``run(progress)`` with a transient bar of the held-out views on a terminal ``console``.

    A transient bar shows nothing when the output is not a terminal (a batch script's log)
    or with ``--quiet`` (no console): then none is drawn and rich's progress is not imported.
    """
    if console is None or not console.is_terminal:
        return run(None)
    from rich.progress import Progress as Bar

    with Bar(console=console, transient=True) as bar:
        task = bar.add_task("re-localising held-out views", total=None)
        return run(lambda done, total: bar.update(task, completed=done, total=total))


@contextmanager
def recording_errors(destination: Path | None, command: str, workspace: Workspace,
                     parameters: dict[str, Any]) -> Iterator[None]:
    """An internal error during the computation replaces the command's result with ``status: error``.

    A stale result from an earlier run must never outlive a run that failed: a script
    reading the file would take the old, possibly perfect, score for the new one.
    """
    def record(status: str, note: str) -> None:
        if destination is not None:
            inputs = {"workspace": str(workspace.root), "model": str(workspace.scored.path)}
            failed = Result(command, inputs, parameters, status, {"confidence": None}, "rows", [], [note])
            write_json_atomic(destination, failed.to_dict())

    try:
        yield
    except NoEvaluableViewsError as exc:
        record(STATUS_NO_EVALUABLE, str(exc))
        raise
    except HoldoutError:
        raise
    except Exception as exc:
        record(STATUS_ERROR, internal_error_message(exc))
        raise


def emit(result: Result, destination: Path | None) -> None:
    """Write the JSON file atomically, or print it to stdout."""
    document = result.to_dict()
    if destination is None:
        sys.stdout.write(to_json(document))
        sys.stdout.flush()
    else:
        write_json_atomic(destination, document)


def echo_written(console: Console, destination: Path | None, quiet: bool) -> None:
    """Tell the user where the JSON went."""
    if destination is not None and not quiet:
        console.print(f"wrote {click.format_filename(str(destination))}")
