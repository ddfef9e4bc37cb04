"""The ``colmap-holdout`` command line: one thin click command per module.

Exit codes are assigned here and nowhere else (SPEC "Outputs").
"""

from __future__ import annotations

import importlib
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


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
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


#: Every command module defines a click command of the same name.
COMMAND_MODULES = ("score", "align", "subsample", "corrupt", "remap", "stats", "plot", "graph", "check", "report",
                   "sweep")


def register_commands() -> None:
    """Attach every command module's command to the group."""
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"colmap_holdout.commands.{name}")
        cli.add_command(getattr(module, name))


def fail(message: str, code: int) -> None:
    """One line on stderr, then exit."""
    click.echo(f"colmap-holdout: error: {message}", err=True)
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point: run the group and map every error to its exit code."""
    register_commands()
    try:
        cli.main(args=list(argv) if argv is not None else None, prog_name="colmap-holdout",
                 standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        fail(exc.format_message().replace("\n", " "), EXIT_BAD_INPUT)
    except (click.Abort, KeyboardInterrupt):
        fail("interrupted", EXIT_INTERRUPTED)
    except BadInputError as exc:
        fail(str(exc).replace("\n", " "), EXIT_BAD_INPUT)
    except NoEvaluableViewsError as exc:
        fail(str(exc), EXIT_NO_SCORE)
    except GateNotMetError as exc:
        fail(str(exc), EXIT_GATE)
    except CheckFailedError as exc:
        fail(str(exc), EXIT_FAIL)
    except UnverifiedError as exc:
        fail(str(exc), EXIT_UNVERIFIED)
    except Exception as exc:  # noqa: BLE001 - never a traceback, never a pass
        fail(internal_error_message(exc), EXIT_INTERNAL)
