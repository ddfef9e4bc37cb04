"""The command outputs the docs show are the current code's (``scripts/docs_outputs.py``).

The fast entries of the registry (``scripts/docs_entries.py``, a few seconds each, about
20 s of CPU together) are regenerated here and compared with ``docs/outputs/``, with run
times, paths and spacing normalised as ``--check`` does; the slow ones (the batch, the
real captures, the sweeps) are compared by ``python scripts/docs_outputs.py --check``. A
page's output edited by hand fails the comparison, and no page shows a temporary or
installation path or a changelog.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

import docs_outputs  # noqa: E402
from docs_entries import ENTRIES  # noqa: E402
from docs_excerpt import ExcerptError, Line, Span, comparable, excerpt, groups  # noqa: E402

#: One xdist worker regenerates the fast outputs once for the module.
pytestmark = pytest.mark.xdist_group("docs_outputs")

FAST = [entry for entry in ENTRIES if entry.fast]
#: A temporary folder, pytest's, an installation or the author's machine: never on a page.
PRIVATE_PATH = re.compile(r"/tmp/|pytest-of-|site-packages|/var/folders/|/work/")
#: How a page reads when it tells the history of the code instead of what it does.
CHANGELOG = re.compile(r"\buntil 20\d\d-\d\d-\d\d|since fixed|was recorded before|recorded before the|"
                       r"before this change|before this rule|after merging issues?|at the last commit",
                       re.IGNORECASE)


def pages() -> list[Path]:
    """Every page, every included output and the README."""
    return [*sorted((REPO / "docs").rglob("*.md")), *sorted((REPO / "docs" / "outputs").glob("*.txt")),
            REPO / "README.md"]


@pytest.fixture(scope="module")
def fresh() -> dict[str, str]:
    """The fast entries' outputs from the current code, by entry name (skipped ones left out)."""
    outcomes = docs_outputs.generate(FAST, report=False)
    failed = [outcome.error for outcome in outcomes if outcome.error is not None]
    assert not failed, failed
    return {outcome.entry.name: outcome.text for outcome in outcomes if outcome.text is not None}


def test_the_fast_entries_are_a_handful_of_seconds() -> None:
    assert 15 <= len(FAST) <= 40, [entry.name for entry in FAST]


@pytest.mark.parametrize("entry", FAST, ids=[entry.name for entry in FAST])
def test_a_fast_output_equals_the_page_s(entry: docs_outputs.Entry, fresh: dict[str, str]) -> None:
    if entry.name not in fresh:
        pytest.skip(f"{entry.name}: its data in ../shared/data is absent")
    kept = docs_outputs.output_file(entry).read_text()
    found = docs_outputs.difference(f"{entry.name}.txt", kept, fresh[entry.name])
    assert found is None, f"{found}\n(regenerate with python scripts/docs_outputs.py --only {entry.name})"


def test_an_output_edited_by_hand_is_caught_and_a_run_time_is_not(fresh: dict[str, str]) -> None:
    name = "score_sample"
    kept = docs_outputs.output_file(next(entry for entry in ENTRIES if entry.name == name)).read_text()
    assert docs_outputs.difference(name, kept, fresh[name]) is None
    edited = kept.replace("│ registered images                               │ 18", "│ registered images"
                          "                               │ 17", 1)
    assert edited != kept
    found = docs_outputs.difference(name, edited, fresh[name])
    assert found is not None and "-│ registered images │ 17 │" in found and "+│ registered images │ 18 │" in found
    timed = "level 1: ok (5.72 s) in 1 min 3 s\n"
    assert docs_outputs.difference(name, timed, timed.replace("5.72 s", "17.1 s").replace("1 min", "2 min")) is None
    assert comparable("0.06612701991915389\n") == comparable("0.06612701991916324\n")
    assert comparable("0.066127\n") != comparable("0.066128\n")


def test_every_output_file_is_written_by_an_entry_and_included_by_a_page() -> None:
    written = {docs_outputs.output_file(entry).name for entry in ENTRIES}
    assert len(written) == len(ENTRIES)
    on_disk = {path.name for path in (REPO / "docs" / "outputs").glob("*.txt")}
    shown = set(docs_outputs.included()) | {f"{name}.txt" for name in
                                             docs_outputs.readme_blocks((REPO / "README.md").read_text())}
    assert on_disk == written, (on_disk ^ written)
    assert shown == written, (shown ^ written)


def test_no_page_shows_a_private_path_or_a_changelog() -> None:
    for path in pages():
        text = path.read_text()
        for pattern in (PRIVATE_PATH, CHANGELOG):
            found = pattern.search(text)
            line = text[:found.start()].count("\n") + 1 if found else 0
            assert found is None, f"{path.relative_to(REPO)}:{line}: {found and found.group(0)!r}"


PANEL = """\
╭─ CHECK: UNVERIFIED (tolerance 1 m) ─────────────────╮
│ unverified findings: 3D points                      │
│                                                     │
│ Completeness: PASS - one model holding 100.0% of    │
│ the images                                          │
│   registration rate: 1.000 (18/18 database images   │
│ in the scored model)                                │
│   models: 1                                         │
│ 3D points: UNVERIFIED - the images fix the depth    │
│ scale to +-6.02 m                                   │
│   tolerance: 1 m                                    │
╰─────────────────────────────────────────────────────╯
wrote holdout_check.json
"""


def test_a_wrapped_line_is_one_logical_line_and_a_cut_is_marked() -> None:
    found = groups(PANEL.splitlines(), 55)
    texts = [group.text for group in found]
    assert "registration rate: 1.000 (18/18 database images in the scored model)" in texts
    assert "3D points: UNVERIFIED - the images fix the depth scale to +-6.02 m" in texts
    assert "models: 1" in texts and "tolerance: 1 m" in texts
    shown = excerpt(PANEL, (Span("^╭─ CHECK", "^$"), Line("registration rate"), Span("^╰", None)), 55)
    assert shown.splitlines() == [*PANEL.splitlines()[:2], "...", *PANEL.splitlines()[5:7], "...",
                                  *PANEL.splitlines()[11:]]
    with pytest.raises(ExcerptError, match="no line matches 'GNSS'"):
        excerpt(PANEL, (Line("GNSS"),), 55)
