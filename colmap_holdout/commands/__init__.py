"""The ``colmap-holdout`` command line: one thin click command per module.

Exit codes are assigned here and nowhere else (SPEC "Outputs").

The group is lazy (click's documented ``LazyGroup`` pattern): a command's module is
imported only when that command runs, so ``colmap-holdout score`` never pays for the
modules of ``stats`` (scipy) or ``graph`` (networkx). ``--help`` lists the commands from
:data:`COMMANDS`, a static table of their one-line help, without importing any of them
(``tests/test_imports.py`` checks the table against each command's docstring).
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Sequence

import click

from colmap_holdout.errors import (
    BadInputError,
    CheckFailedError,
    GateNotMetError,
    NoEvaluableViewsError,
    UnverifiedError,
    internal_error_message,
)
from colmap_holdout.meta import __version__

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_BAD_INPUT = 2
EXIT_NO_SCORE = 3
EXIT_GATE = 4
EXIT_UNVERIFIED = 5
EXIT_INTERNAL = 70
EXIT_INTERRUPTED = 130


#: Every command: its module ``colmap_holdout.commands.<name>`` defines a click command of the same
#: name, and this is the first paragraph of its docstring (what ``--help`` shortens to one line).
COMMANDS = {
    "score": "Score a reconstruction by the track-leakage-free hold-out (v1).",
    "align": "Measure absolute accuracy: camera centres against GNSS, a reference model, and GCPs.",
    "subsample": "D1 sparsity: copy the database keeping every k-th image (sorted names).",
    "corrupt": "D2 match corruption: copy the database and shuffle the inliers of some verified pairs.",
    "remap": "Map the database again into the new workspace OUTPUT (OUTPUT/sparse/N).",
    "stats": "Statistics over sweep tables: does a signal track the true error?",
    "plot": "Draw the paper's figures from sweep tables: signal against true error.",
    "graph": "Profile the match graph: density, Fiedler value, articulation points, bridges.",
    "check": "Five findings per delivery: completeness, internal consistency, external accuracy, 3D points, products.",
    "report": "Write the check of a workspace as one self-contained HTML page.",
    "elevation": "Test delivered products (dense clouds, DSMs) alone at surveyed check heights.",
    "sweep": "Sweep one degradation knob: degrade (or re-score), map, score, align; one row per level.",
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use; its help comes from :data:`COMMANDS`."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        """Every command name, sorted, without importing any."""
        return sorted(set(COMMANDS) | set(super().list_commands(ctx)))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        """Import ``colmap_holdout.commands.<cmd_name>`` and return its command (None: no such command)."""
        if cmd_name in COMMANDS and cmd_name not in self.commands:
            module = importlib.import_module(f"colmap_holdout.commands.{cmd_name}")
            self.add_command(getattr(module, cmd_name))
        return super().get_command(ctx, cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list of ``--help``, as click would write it, from the static table."""
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max(len(name) for name in names)
        rows = [(name, click.Command(name, help=COMMANDS[name]).get_short_help_str(limit)) for name in names]
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="colmap-holdout")
def cli() -> None:
    """Trust checks for COLMAP structure-from-motion deliveries.

    For a delivery, run `check`: completeness, internal consistency (the hold-out
    `score`) and external accuracy (`align` against GNSS or GCPs), each with its verdict.
    A passing internal score does not certify accuracy: only an external reference can.

    \b
    Try it on the bundled sample:
      colmap-holdout score --sample
      colmap-holdout check --sample
    """



def fail(message: str, code: int) -> None:
    """One error line on stderr, then exit (bad input 2, internal error 70, interrupted 130)."""
    click.echo(f"colmap-holdout: error: {message}", err=True)
    sys.exit(code)


def conclude(message: str, code: int) -> None:
    """A result that is not an error (a FAIL or UNVERIFIED verdict, an unmet gate, no score): one line, then exit."""
    click.echo(f"colmap-holdout: {message}", err=True)
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point: run the group and map every error to its exit code.

    The bare ``colmap-holdout`` prints the help as ``--help`` does (exit 0). A verdict (FAIL,
    UNVERIFIED), an unmet gate and no score end on a plain line; ``error:`` is kept for bad
    input (2), an internal error (70) and an interruption (130).
    """
    args = list(argv) if argv is not None else sys.argv[1:]
    try:
        cli.main(args=args or ["--help"], prog_name="colmap-holdout", standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        fail(exc.format_message().replace("\n", " "), EXIT_BAD_INPUT)
    except (click.Abort, KeyboardInterrupt):
        fail("interrupted", EXIT_INTERRUPTED)
    except BadInputError as exc:
        fail(str(exc).replace("\n", " "), EXIT_BAD_INPUT)
    except NoEvaluableViewsError as exc:
        conclude(str(exc), EXIT_NO_SCORE)
    except GateNotMetError as exc:
        conclude(str(exc), EXIT_GATE)
    except CheckFailedError as exc:
        conclude(str(exc), EXIT_FAIL)
    except UnverifiedError as exc:
        conclude(str(exc), EXIT_UNVERIFIED)
    except Exception as exc:  # noqa: BLE001 - never a traceback, never a pass
        if interrupted_inside(exc):  # e.g. pycolmap turns a Ctrl-C during its import into a RuntimeError
            fail("interrupted", EXIT_INTERRUPTED)
        fail(internal_error_message(exc), EXIT_INTERNAL)


def run() -> None:
    """The console entry point: :func:`main`, with an interrupted run ending on exit code 130.

    A Ctrl-C that lands while an extension module runs Python code (pycolmap during its import)
    makes CPython kill itself with SIGINT at exit, whatever the exit code asked for: so an
    interrupted run leaves at once, its one line flushed. Once the command has finished (its
    output written), a Ctrl-C during the interpreter's shutdown is ignored, so the exit code
    stays the command's own.
    """
    try:
        main()
    except SystemExit as exc:
        if exc.code == EXIT_INTERRUPTED:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_INTERRUPTED)
        raise
    finally:  # finished: a late Ctrl-C no longer changes the exit code
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def interrupted_inside(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt lies anywhere in the exception's chain (its cause or context)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False
