#!/usr/bin/env python3
"""Write every command output shown in docs/ from the current code, or check that the pages still show it.

Each output is an entry of the registry (``scripts/docs_entries.py``): the commands a page
shows, the hidden setup they run in, the excerpt the page keeps. The file
``docs/outputs/NAME.txt`` holds the ``$ command`` lines and their output, and the pages
include it inside a code fence (``--8<-- "outputs/NAME.txt"``, pymdownx.snippets), so a page
can show neither another command nor an older output. README.md, which GitHub renders
without the extension, carries its block between ``<!-- docs_outputs: NAME -->`` and
``<!-- /docs_outputs -->``, filled in the same way.

Every entry runs in a scratch folder laid out like a checkout (``scripts/`` linked in, the
shared data at ``../shared``), with the virtual environment's ``python`` and
``colmap-holdout`` first on the PATH and this checkout's package first on PYTHONPATH, at the
entry's terminal width. Paths are written user-neutral: the scratch folder and the checkout
as ``~/colmap-holdout``, the shared data as ``~/shared``.

    python scripts/docs_outputs.py                  # write every output (about 10 minutes)
    python scripts/docs_outputs.py --fast           # only the fast ones
    python scripts/docs_outputs.py --only check_sample align_sample
    python scripts/docs_outputs.py --check          # regenerate into a temporary folder and compare
    python scripts/docs_outputs.py --list

``--check`` compares with durations, COLMAP's log stamps, long decimals and spacing
normalised (``docs_excerpt.comparable``) and exits 1 naming each file that differs, with a
short diff. An entry whose data in ../shared/data is absent is skipped, and says so.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from docs_entries import ENTRIES, FIXTURES, Entry, Fixture  # noqa: E402
from docs_excerpt import ExcerptError, comparable, excerpt, replace_keeping_columns  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
OUTPUTS = DOCS / "outputs"
README = REPO / "README.md"
SHARED = Path(os.environ.get("COLMAP_HOLDOUT_SHARED", REPO.parent / "shared")).resolve()
#: The folder a scratch run stands in for, as the pages show it.
CHECKOUT = "~/colmap-holdout"
#: Paths that must never reach a page.
FORBIDDEN = re.compile(r"/tmp/|pytest-of-|site-packages|/var/folders/")
#: A fast entry should stay under this much CPU: the suite regenerates the fast ones.
FAST_CPU_S = 5.0
INLINE = re.compile(r"(<!-- docs_outputs: (?P<name>[\w-]+) -->\n```\n)(?P<body>.*?)(```\n<!-- /docs_outputs -->)", re.S)


class EntryError(RuntimeError):
    """An entry could not be written: a command failed, exited otherwise, or an excerpt matched nothing."""


@dataclass(frozen=True)
class Outcome:
    """One entry's written text (None when skipped or failed), why, and what it cost."""

    entry: Entry
    text: str | None
    skipped: str | None
    seconds: float
    cpu: float
    error: str | None = None


def missing_data(needs: Iterable[str]) -> str | None:
    """Why an entry cannot run here (its data under ../shared/data is absent), or None."""
    for name in needs:
        if not (SHARED / "data" / name).exists():
            return f"needs ../shared/data/{name}, which is absent"
    return None


def environment(width: int) -> dict[str, str]:
    """The commands' environment: this checkout's package, the venv's tools first, a fixed terminal width."""
    env = {key: value for key, value in os.environ.items() if not key.startswith(("PYTEST", "COV_"))}
    venv_bin = str(Path(sys.executable).parent)
    env.update({
        "PATH": venv_bin + os.pathsep + env.get("PATH", ""),
        "PYTHONPATH": str(REPO),
        "PYTHONUNBUFFERED": "1",  # stdout and stderr interleave as on a terminal
        "COLUMNS": str(width),  # rich's width when the output is not a terminal
        "LINES": "50",
        "TERM": "dumb",
        "NO_COLOR": "1",
        "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
        "NO_MKDOCS_2_WARNING": "1",
    })
    env.pop("FORCE_COLOR", None)
    return env


def checkout_like(root: Path, name: str = "colmap-holdout") -> Path:
    """``root/name`` with ``scripts/`` linked in and the shared data at ``root/shared``."""
    folder = root / name
    folder.mkdir(parents=True)
    (folder / "scripts").symlink_to(REPO / "scripts")
    if SHARED.is_dir():
        (root / "shared").symlink_to(SHARED)
    return folder


def short_scratch() -> Path:
    """A new folder whose ``c`` inside has a path as long as ``~/colmap-holdout``, where the base allows.

    rich wraps long lines by their length, so a path the output prints must keep its length
    when it is written user-neutral: then no line breaks where the user's would not.
    """
    base = Path("/tmp") if os.access("/tmp", os.W_OK) else Path(tempfile.gettempdir())
    room = len(CHECKOUT) - len(str(base)) - len("//c")
    if room < 4:
        return Path(tempfile.mkdtemp(prefix="docs-outputs-"))
    while True:
        folder = base / ("d" + os.urandom(8).hex())[:room]
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        return folder


def shell(command: str, cwd: Path, width: int, timeout: float) -> tuple[int, str]:
    """Run ``command`` in bash; its exit code and its stdout and stderr, interleaved."""
    try:
        run = subprocess.run(["bash", "-c", command], cwd=cwd, env=environment(width), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise EntryError(f"{command!r} took longer than {timeout:g} s") from exc
    return run.returncode, run.stdout


class Runner:
    """Runs entries in scratch folders of their own, building each fixture once."""

    def __init__(self, keep: bool = False, full: bool = False) -> None:
        self.keep = keep
        self.full = full
        self.built: dict[str, Path] = {}
        self.captured: dict[str, tuple[int, str]] = {}  # a fixture's command: its exit code and neutral output
        self.scratches: list[Path] = []

    def close(self) -> None:
        """Remove the fixtures' folders (unless they are kept)."""
        for scratch in self.scratches:
            if self.keep:
                print(f"  kept a fixture's folder: {scratch / 'c'}", flush=True)
            else:
                shutil.rmtree(scratch, ignore_errors=True)

    def fixture(self, name: str) -> Path:
        """The folder fixture ``name`` made (its own fixtures' files first), built on first use."""
        if name in self.built:
            return self.built[name]
        spec: Fixture = FIXTURES[name]
        cached = cache_folder(name, spec)
        if cached is not None and cached.is_dir():
            record = json.loads((cached.parent / f"{cached.name}.json").read_text())
            for command, (code, output) in record.items():
                self.captured.setdefault(command, (code, output))
            self.built[name] = cached
            return cached
        scratch = short_scratch()  # as long a path as an entry's, so a reused output wraps the same
        self.scratches.append(scratch)
        folder = checkout_like(scratch, "c")
        for dependency in spec.fixtures:
            copy_into(self.fixture(dependency), folder)
        for command in spec.commands:
            code, output = shell(command, folder, spec.width, spec.timeout)
            if code not in spec.exits:
                raise EntryError(f"fixture {name}: {command!r} exited {code}:\n{tail(output)}")
            self.captured.setdefault(command, (code, neutral(output, [(folder, CHECKOUT),
                                                                       (scratch / "shared", "~/shared")])))
        if cached is not None:  # minutes of work: kept for the next run of the same code
            (folder / "scripts").unlink()
            cached.parent.mkdir(parents=True, exist_ok=True)
            staging = cached.with_name(cached.name + ".partial")
            shutil.rmtree(staging, ignore_errors=True)
            shutil.copytree(folder, staging, symlinks=True)
            record = {command: self.captured[command] for command in spec.commands}
            (cached.parent / f"{cached.name}.json").write_text(json.dumps(record))
            os.replace(staging, cached)
            folder = cached
        self.built[name] = folder
        return folder

    def run(self, entry: Entry) -> Outcome:
        """Run ``entry``: its text, or why it was skipped."""
        needs = [*entry.data, *(need for name in entry.fixtures for need in fixture_data(name))]
        reason = missing_data(needs)
        if reason is not None:
            return Outcome(entry, None, reason, 0.0, 0.0)
        started, cpu = time.monotonic(), children_cpu()
        scratch = short_scratch()
        try:
            return self.run_in(entry, scratch, started, cpu)
        finally:
            if self.keep:
                print(f"  kept {entry.name}'s folder: {scratch / 'c'}", flush=True)
            else:
                shutil.rmtree(scratch, ignore_errors=True)

    def run_in(self, entry: Entry, scratch: Path, started: float, cpu: float) -> Outcome:
        """Run ``entry`` in ``scratch/c``."""
        cwd = checkout_like(scratch, "c")
        for name in entry.fixtures:
            copy_into(self.fixture(name), cwd)
        for command in entry.prepare:
            code, output = shell(command, cwd, entry.width, entry.timeout)
            if code != 0:
                raise EntryError(f"{entry.name}: setup {command!r} exited {code}:\n{tail(output)}")
        parts = []
        for step in entry.steps:
            if step.command in self.captured and entry.reuse:  # the fixture ran it: its output, not a second run
                code, output = self.captured[step.command]
            else:
                code, output = shell(step.command, cwd, entry.width, entry.timeout)
            if code != step.exit:
                raise EntryError(f"{entry.name}: {step.command!r} exited {code}, expected {step.exit}:\n"
                                 f"{tail(output)}")
            output = neutral(output, [(cwd, CHECKOUT), (scratch / "shared", "~/shared")])
            try:
                shown = excerpt(output, () if self.full else step.keep, entry.width)
            except ExcerptError as exc:
                raise EntryError(f"{entry.name}: {step.command!r}: {exc} (the output changed: update the "
                                 f"entry in scripts/docs_entries.py)\n{tail(output, 60)}") from exc
            parts.append(f"$ {step.command}\n{shown}" if step.prompt else f"{step.command}\n{shown}")
        text = "".join(part if part.endswith("\n") or not part else part + "\n" for part in parts)
        private = [str(Path.home()), str(Path(sys.prefix))]
        for line in text.splitlines():
            if FORBIDDEN.search(line) or any(path in line for path in private if len(path) > 1):
                raise EntryError(f"{entry.name}: a temporary, installation or home path is left in the output: "
                                 f"{line!r}")
        return Outcome(entry, text, None, time.monotonic() - started, children_cpu() - cpu)


def code_digest(commands: Sequence[str]) -> str:
    """sha256 of the package's sources, the scripts ``commands`` run, and the pycolmap version: a cache key part."""
    import pycolmap

    digest = hashlib.sha256(pycolmap.__version__.encode())
    scripts = [path for path in (REPO / "scripts").glob("*.py") if any(path.name in command for command in commands)]
    for path in sorted([*(REPO / "colmap_holdout").rglob("*.py"), *scripts]):
        digest.update(str(path.relative_to(REPO)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def cache_folder(name: str, spec: Fixture) -> Path | None:
    """Where a cached fixture is kept: ``tests/.cache/docs_outputs/NAME-KEY``.

    The key covers its commands, its own fixtures' specs, every source file of the package
    and the scripts they run, so any change of that code builds it again.
    """
    if not spec.cache:
        return None
    specs = [FIXTURES[part] for part in [name, *spec.fixtures]]
    commands = [command for part in specs for command in part.commands]
    key = hashlib.sha256(f"{specs}:{code_digest(commands)}".encode()).hexdigest()[:12]
    return REPO / "tests" / ".cache" / "docs_outputs" / f"{name}-{key}"


def fixture_data(name: str) -> list[str]:
    """The shared data a fixture needs, its own fixtures' included."""
    spec = FIXTURES[name]
    return [*spec.data, *(need for dependency in spec.fixtures for need in fixture_data(dependency))]


def children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def copy_into(source: Path, destination: Path) -> None:
    """Every file and folder of ``source`` into ``destination`` (its ``scripts`` link excepted)."""
    for item in source.iterdir():
        if item.name == "scripts":
            continue
        target = destination / item.name
        if item.is_dir() and not item.is_symlink():
            shutil.copytree(item, target, symlinks=True, dirs_exist_ok=True)
        else:
            shutil.copy2(item, target, follow_symlinks=False)


def neutral(output: str, places: Sequence[tuple[Path, str]]) -> str:
    """``output`` with the scratch folders, this checkout and the shared data written user-neutral."""
    pairs: list[tuple[str, str]] = []
    for path, shown in [*places, (REPO, CHECKOUT), (SHARED, "~/shared")]:
        for form in {str(path), str(path.resolve()), os.path.realpath(path)}:
            pairs.append((form, shown))
    pairs.sort(key=lambda pair: -len(pair[0]))
    lines = []
    for line in output.splitlines():
        for old, new in pairs:
            line = replace_keeping_columns(line, old, new)
        lines.append(line)
    return "\n".join(lines) + ("\n" if output.endswith("\n") else "")


def tail(output: str, count: int = 15) -> str:
    """The last ``count`` lines of an output, for an error message."""
    return "\n".join(output.splitlines()[-count:])


def select(only: Sequence[str] | None, fast: bool) -> list[Entry]:
    """The entries asked for, in registry order."""
    names = {entry.name for entry in ENTRIES}
    unknown = sorted(set(only or ()) - names)
    if unknown:
        raise SystemExit(f"unknown entries: {', '.join(unknown)} (see --list)")
    chosen = [entry for entry in ENTRIES if (not only or entry.name in only) and (entry.fast or not fast)]
    if not chosen:
        raise SystemExit("no entry selected")
    return chosen


def summary_line(outcome: Outcome) -> str:
    """One line on how an entry went: skipped and why, or its wall and CPU time."""
    entry = outcome.entry
    if outcome.error is not None:
        return f"error: {outcome.error}"
    if outcome.skipped is not None:
        return f"skipped {entry.name}: {outcome.skipped}"
    slow = ""
    if entry.fast and outcome.cpu > FAST_CPU_S:
        slow = f" (fast, but above {FAST_CPU_S:g} s of CPU: mark it slow)"
    return f"{entry.name}: {outcome.seconds:.1f} s (CPU {outcome.cpu:.1f} s){slow}"


def generate(entries: Sequence[Entry], report: bool = True, keep: bool = False, full: bool = False) -> list[Outcome]:
    """Run ``entries`` (and the fixtures they name); print one line each when ``report``.

    ``full`` keeps every line of every output (no excerpt), to write new selectors against.
    """
    runner = Runner(keep, full)
    outcomes = []
    try:
        for entry in entries:
            try:
                outcome = runner.run(entry)
            except EntryError as exc:  # the others still run: a long run is not lost to one change
                outcome = Outcome(entry, None, None, 0.0, 0.0, str(exc))
            outcomes.append(outcome)
            if report:
                print(summary_line(outcome), flush=True)
    finally:
        runner.close()
    return outcomes


def difference(name: str, kept: str | None, fresh: str) -> str | None:
    """A short diff when ``fresh`` differs from ``kept`` after normalisation, else None."""
    if kept is None:
        return f"{name}: no such file yet (run scripts/docs_outputs.py --only {name.split('.')[0]})"
    if comparable(kept) == comparable(fresh):
        return None
    diff = difflib.unified_diff(comparable(kept).splitlines(), comparable(fresh).splitlines(),
                                f"{name} (kept)", f"{name} (now)", n=1, lineterm="")
    lines = list(diff)
    more = f"\n... ({len(lines) - 24} more diff lines)" if len(lines) > 24 else ""
    return "\n".join(lines[:24]) + more


def output_file(entry: Entry) -> Path:
    """Where an entry's text is kept."""
    return OUTPUTS / f"{entry.name}.txt"


def readme_blocks(text: str) -> dict[str, str]:
    """README's generated blocks: entry name to the text inside its fence."""
    return {match["name"]: match["body"] for match in INLINE.finditer(text)}


def with_readme_blocks(text: str, fresh: dict[str, str]) -> str:
    """README's text with the blocks of the entries in ``fresh`` replaced."""
    def fill(match: re.Match[str]) -> str:
        body = fresh.get(match["name"], match["body"])
        return match[1] + body + match[4]
    return INLINE.sub(fill, text)


def included() -> dict[str, list[str]]:
    """Output file name to the pages that include it."""
    pages: dict[str, list[str]] = {}
    for page in sorted(DOCS.rglob("*.md")):
        for name in re.findall(r'^\s*--8<-- "outputs/([\w.-]+)"', page.read_text(), re.MULTILINE):
            pages.setdefault(name, []).append(str(page.relative_to(DOCS)))
    return pages


def check(outcomes: Sequence[Outcome], complete: bool) -> list[str]:
    """Every problem: an output that differs, a missing file, and (for a full run) files no entry writes."""
    problems = []
    readme = readme_blocks(README.read_text())
    for outcome in outcomes:
        if outcome.text is None:
            continue
        path = output_file(outcome.entry)
        kept = path.read_text() if path.is_file() else None
        found = difference(path.name, kept, outcome.text)
        if found:
            problems.append(found)
        if outcome.entry.name in readme:
            found = difference(f"README.md ({outcome.entry.name})", readme[outcome.entry.name], outcome.text)
            if found:
                problems.append(found)
    if complete:
        written = {output_file(entry).name for entry in ENTRIES}
        pages = included()
        for path in sorted(OUTPUTS.glob("*.txt")):
            if path.name not in written:
                problems.append(f"{path.name}: no entry writes it (remove it, or add its entry)")
        for name in sorted(written):
            stem = name.removesuffix(".txt")
            if name not in pages and stem not in readme:
                problems.append(f"{name}: no page includes it")
        for name in sorted(set(pages) - written):
            problems.append(f"{name}: included by {', '.join(pages[name])}, but no entry writes it")
    return problems


def write(outcomes: Sequence[Outcome]) -> None:
    """Write each text into docs/outputs (and README's blocks), atomically."""
    OUTPUTS.mkdir(parents=True, exist_ok=True)
    fresh = {}
    for outcome in outcomes:
        if outcome.text is None:
            continue
        path = output_file(outcome.entry)
        temporary = path.with_suffix(".tmp")
        temporary.write_text(outcome.text)
        os.replace(temporary, path)
        fresh[outcome.entry.name] = outcome.text
    text = README.read_text()
    updated = with_readme_blocks(text, fresh)
    if updated != text:
        README.write_text(updated)


def listing() -> None:
    """One line per entry: name, fast or slow, the data it needs, the pages that show it."""
    pages = included()
    for entry in ENTRIES:
        needs = [*entry.data, *(need for name in entry.fixtures for need in fixture_data(name))]
        shown = ", ".join(pages.get(output_file(entry).name, [])) or "README.md"
        data = f"  needs {', '.join(sorted(set(needs)))}" if needs else ""
        print(f"{entry.name:32} {'fast' if entry.fast else 'slow'}  {shown}{data}")


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the arguments, then write, check or list."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="regenerate and compare with docs/outputs (exit 1 on a difference)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="only these entries")
    parser.add_argument("--fast", action="store_true", help="only the fast entries")
    parser.add_argument("--list", action="store_true", help="list the entries and the pages that show them")
    parser.add_argument("--keep", action="store_true", help="keep the scratch folders (and say where they are)")
    parser.add_argument("--full", type=Path, metavar="DIR",
                        help="write the whole outputs, uncut, into DIR/NAME.txt (to write an excerpt against)")
    args = parser.parse_args(argv)
    if args.list:
        listing()
        return 0
    entries = select(args.only, args.fast)
    started = time.monotonic()
    outcomes = generate(entries, keep=args.keep, full=args.full is not None)
    skipped = sum(outcome.skipped is not None for outcome in outcomes)
    failed = [outcome.entry.name for outcome in outcomes if outcome.error is not None]
    summary = f"{len(outcomes) - skipped - len(failed)} entries in {time.monotonic() - started:.0f} s"
    summary += f", {skipped} skipped (their data is absent)" if skipped else ""
    summary += f", {len(failed)} failed ({', '.join(failed)})" if failed else ""
    if args.full is not None:
        args.full.mkdir(parents=True, exist_ok=True)
        for outcome in outcomes:
            if outcome.text is not None:
                (args.full / f"{outcome.entry.name}.txt").write_text(outcome.text)
        print(f"wrote {summary} into {args.full}, uncut")
        return 0
    if not args.check:
        write(outcomes)
        print(f"wrote {summary}")
        return 1 if failed else 0
    problems = [f"{outcome.entry.name}: {outcome.error}" for outcome in outcomes if outcome.error is not None]
    problems += check(outcomes, complete=not args.only and not args.fast)
    for problem in problems:
        print(problem)
    if problems:
        print(f"check: {len(problems)} difference(s) over {summary}: run scripts/docs_outputs.py to rewrite them, "
              "then read the pages' prose against them")
        return 1
    print(f"check: every output as the pages show it ({summary})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
