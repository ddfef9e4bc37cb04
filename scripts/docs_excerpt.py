"""Excerpts of terminal output by content, and the normalisations of ``scripts/docs_outputs.py``.

rich wraps a long line of a panel or a table cell onto several physical lines. The
selectors here work on **logical lines**: a physical line and the lines it wrapped onto, so
a pattern matches whatever the terminal width, and a kept line is never cut in half:

- in a panel (``│ text │``), a line continues the one above when it does not start with a
  space (an item) or a finding's headline, and the word it starts with did not fit on the
  line above (rich wraps greedily);
- in a table, a row with a blank cell continues the row above (a wrapped key or value);
- plain text continues when the line above ended in the space rich leaves where it broke
  it, or filled the width.

A selector that matches nothing is an error that names it: the output changed, and the
registry (``scripts/docs_entries.py``) must follow.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

#: A panel's content line: ``│ `` text `` │`` with no other vertical rule.
PANEL = re.compile(r"^│ (?P<content>[^│┃]*) │$")
#: A table row: vertical rules with at least one inside.
ROW = re.compile(r"^[│┃].*[│┃].*[│┃]$")
#: A finding's headline, a section heading or the caveat inside a check panel: never a continuation.
HEADLINE = re.compile(r"^([A-Z][A-Za-z0-9 ]*: (PASS|FAIL|UNVERIFIED|WARNING|ERROR|NO SCORE)\b|[a-z]+:$|A passing )")
#: Marks where lines of an output were left out.
GAP = "..."


class ExcerptError(ValueError):
    """A selector matched nothing in the output it was given."""


@dataclass(frozen=True)
class Group:
    """One logical line: physical lines ``start`` to ``stop`` (exclusive) and their joined text."""

    start: int
    stop: int
    text: str


def first_word(text: str) -> str:
    """The first whitespace-separated word of ``text`` ('' when blank)."""
    words = text.split()
    return words[0] if words else ""


def continues(previous: str, line: str, width: int) -> bool:
    """Whether physical ``line`` is a wrapped continuation of physical ``previous``."""
    above, below = PANEL.match(previous), PANEL.match(line)
    if above and below:
        content, upper = below["content"], above["content"].rstrip()
        inner = len(below["content"])
        if not content.strip() or content[0] == " " or HEADLINE.match(content) or not upper:
            return False
        return len(upper) + 1 + len(first_word(content)) > inner
    if ROW.match(previous) and ROW.match(line) and not above and not below:
        cells = re.split(r"[│┃]", line)[1:-1]
        if len(cells) != len(re.split(r"[│┃]", previous)[1:-1]):
            return False
        return any(not cell.strip() for cell in cells) and any(cell.strip() for cell in cells)
    if previous[:1] in "│┃╭╰┏┗┡└┌├╞" or line[:1] in "│┃╭╰┏┗┡└┌├╞" or not line.strip():
        return False
    return previous.endswith(" ") or len(previous) >= width


def joined(lines: Sequence[str]) -> str:
    """The text of a logical line: a panel's contents joined by single spaces, other lines as they are."""
    parts = []
    for line in lines:
        panel = PANEL.match(line)
        parts.append(panel["content"].strip() if panel else line.strip())
    return " ".join(part for part in parts if part)


def groups(lines: Sequence[str], width: int, starts: frozenset[int] = frozenset()) -> list[Group]:
    """The logical lines of ``lines``, in order; a physical line in ``starts`` always begins one."""
    found: list[Group] = []
    start = 0
    for index in range(1, len(lines) + 1):
        if index == len(lines) or index in starts or not continues(lines[index - 1], lines[index], width):
            found.append(Group(start, index, joined(lines[start:index])))
            start = index
    return found


@dataclass(frozen=True)
class Line:
    """Every logical line whose text matches ``pattern`` (``re.search``), each with ``after`` more."""

    pattern: str
    after: int = 0

    def select(self, found: Sequence[Group]) -> set[int]:
        hits = [k for k, group in enumerate(found) if re.search(self.pattern, group.text)]
        if not hits:
            raise ExcerptError(f"no line matches {self.pattern!r}")
        return {k + j for k in hits for j in range(self.after + 1) if k + j < len(found)}


@dataclass(frozen=True)
class Span:
    """From the first logical line matching ``start`` up to the next one matching ``stop`` (not included).

    ``stop`` None runs to the end; ``through`` True includes the line matching ``stop``.
    """

    start: str
    stop: str | None = None
    through: bool = False

    def select(self, found: Sequence[Group]) -> set[int]:
        first = next((k for k, group in enumerate(found) if re.search(self.start, group.text)), None)
        if first is None:
            raise ExcerptError(f"no line matches the start {self.start!r}")
        if self.stop is None:
            return set(range(first, len(found)))
        last = next((k for k in range(first + 1, len(found)) if re.search(self.stop, found[k].text)), None)
        if last is None:
            raise ExcerptError(f"no line after {self.start!r} matches the stop {self.stop!r}")
        return set(range(first, last + 1 if self.through else last))


@dataclass(frozen=True)
class Head:
    """The first ``count`` logical lines."""

    count: int

    def select(self, found: Sequence[Group]) -> set[int]:
        return set(range(min(self.count, len(found))))


@dataclass(frozen=True)
class Tail:
    """The last ``count`` logical lines."""

    count: int

    def select(self, found: Sequence[Group]) -> set[int]:
        return set(range(max(0, len(found) - self.count), len(found)))


Selector = Line | Span | Head | Tail


def anchored_starts(lines: Sequence[str], selectors: Sequence[Selector]) -> frozenset[int]:
    """The physical lines that a selector's ``^``-anchored pattern matches: each begins a logical line.

    In a panel of unindented lines a full line followed by one whose first word is long
    reads as a wrapped line; a pattern anchored at a line's start says which it is.
    """
    patterns = [pattern for selector in selectors for pattern in (
        (selector.pattern,) if isinstance(selector, Line) else (selector.start, selector.stop)
        if isinstance(selector, Span) else ()) if pattern and pattern.startswith("^")]
    return frozenset(k for k, line in enumerate(lines) if k and any(re.search(p, joined([line])) for p in patterns))


def excerpt(text: str, keep: Sequence[Selector | str], width: int) -> str:
    """The lines of ``text`` the selectors keep (a bare string is a :class:`Line`), ``...`` for each cut.

    With no selector the whole text is kept.
    """
    lines = text.splitlines()
    if not keep:
        return text
    selectors = [Line(selector) if isinstance(selector, str) else selector for selector in keep]
    found = groups(lines, width, anchored_starts(lines, selectors))
    chosen: set[int] = set()
    for selector in selectors:
        chosen |= selector.select(found)
    out: list[str] = []
    previous = -1
    for k in sorted(chosen):
        if k != previous + 1:
            out.append(GAP)
        out.extend(lines[found[k].start:found[k].stop])
        previous = k
    if previous != len(found) - 1:
        out.append(GAP)
    return "\n".join(out) + "\n"


BORDER_AFTER = re.compile(r"[│┃]")


def replace_keeping_columns(line: str, old: str, new: str) -> str:
    """``line`` with ``old`` replaced by ``new``; in a boxed line the cell keeps its width.

    A shorter replacement is padded with spaces before the next vertical rule, a longer one
    takes spaces from there, so the rules of a panel or a table stay in their columns.
    """
    if old not in line:
        return line
    if not (line.endswith("│") or line.endswith("┃")):
        return line.replace(old, new)
    out = line
    position = out.find(old)
    while position >= 0:
        out = out[:position] + new + out[position + len(old):]
        rule = BORDER_AFTER.search(out, position + len(new))
        if rule is not None:
            shift = len(old) - len(new)
            cut = rule.start()
            if shift > 0:
                out = out[:cut] + " " * shift + out[cut:]
            else:
                spare = len(out[:cut]) - len(out[:cut].rstrip(" "))
                take = min(-shift, max(0, spare - 1))
                out = out[:cut - take] + out[cut:]
        position = out.find(old, position + len(new))
    return out


#: Run times and durations: "4.5 s", "(5.72 s)", "2 min 56 s", "120 ms", "1.19 s".
DURATION = re.compile(r"\b\d+(?:\.\d+)?\s?(?:ms|s|min|h)\b")
#: COLMAP's (glog) line prefix: severity, date, time, thread id.
GLOG = re.compile(r"^[IWEF]\d{8} \d\d:\d\d:\d\d\.\d+ +\d+ ", re.MULTILINE)
#: Decimals with more digits than survive across CPUs (floats out of a solver differ in the last bits).
LONG_DECIMAL = re.compile(r"(\d+\.\d{6})\d+")
#: Load averages that benchmarks and sweeps print.
LOAD = re.compile(r"load average \d+\.\d+")


def comparable(text: str) -> str:
    """``text`` as ``--check`` compares it: durations, log stamps and long decimals normalised, spacing collapsed."""
    text = GLOG.sub("<log> ", text)
    text = DURATION.sub("<t>", text)
    text = LOAD.sub("load average <l>", text)
    text = LONG_DECIMAL.sub(r"\1", text)
    text = re.sub(r"([─━═┄┅])\1+", r"\1", text)
    return "\n".join(re.sub(r"[ \t]+", " ", line).rstrip() for line in text.splitlines()) + "\n"
