"""The registry of every command output the docs show (``scripts/docs_outputs.py`` runs it).

An :class:`Entry` is one file ``docs/outputs/NAME.txt``: the steps a page shows (each a
shell command, printed as ``$ command`` above its output, so a page cannot show a command
other than the one that ran), the fixtures and hidden commands that prepare its scratch
folder, the excerpt each step keeps (``docs_excerpt``: selectors by content, ``...`` where
lines are cut), the exit code each step must give, and whether it is fast enough for the
suite (``tests/test_docs_outputs.py``). A :class:`Fixture` is a folder built once per run
and copied into each entry that names it.

To add an output: add an entry here, run ``python scripts/docs_outputs.py --only NAME``,
include ``outputs/NAME.txt`` in a page's code fence, and read the page's prose against it.
"""

from __future__ import annotations

from dataclasses import dataclass

from docs_excerpt import Line, Selector, Span

#: The terminal width of every output: the widest a Material code block shows without
#: scrolling sideways at any window from 1000 px up (measured in Chromium screenshots of the
#: built site: 80 columns fit at a 1220 px window, the narrowest with both sidebars).
WIDTH = 80


@dataclass(frozen=True)
class Step:
    """One shell command and what of its output the page keeps (nothing given: all of it)."""

    command: str
    keep: tuple[Selector | str, ...] = ()
    exit: int = 0
    shown: bool = True


@dataclass(frozen=True)
class Fixture:
    """A folder made by shell commands (after copying in its own fixtures), built once per run."""

    commands: tuple[str, ...]
    fixtures: tuple[str, ...] = ()
    data: tuple[str, ...] = ()
    timeout: float = 1800.0


@dataclass(frozen=True)
class Entry:
    """One output file: its steps, its setup, its width; ``fast`` ones run in the suite."""

    name: str
    steps: tuple[Step, ...]
    fixtures: tuple[str, ...] = ()
    prepare: tuple[str, ...] = ()
    fast: bool = False
    data: tuple[str, ...] = ()
    width: int = WIDTH
    timeout: float = 1800.0


#: The last lines of a check: the panel's end, what was written, the verdict line.
CHECK_END = Span(r"^╰", None)

FIXTURES: dict[str, Fixture] = {
    "gcps": Fixture(("python scripts/sample_checkpoints.py gcp_list.txt",)),
}

ENTRIES: tuple[Entry, ...] = (
    Entry("check_sample", (Step("colmap-holdout check --sample", exit=5, keep=(
        Span(r"^╭─ CHECK", r"^Internal consistency:"), CHECK_END)),)),
)
