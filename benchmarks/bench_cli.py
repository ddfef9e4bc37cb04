"""Benchmark of batch use: the fixed cost of a ``colmap-holdout`` call, and checking 200 workspaces.

Measured side by side in one run, every command in a fresh process:

1. start-up: ``colmap-holdout --help`` against ``python -c "import pycolmap"`` (the floor:
   no command can start faster than the library it is built on);
2. ``score --sample`` and ``check --sample`` (with their terminal output, and with ``-q``; a
   ``check`` runs when it exits with its verdict: the sample's is UNVERIFIED, exit 5)
   against the floor plus the library call's own time (``load_workspace`` + ``score_workspace``
   / ``check_workspace``, timed in a fresh process after its imports, so the first call pays
   what the command's first call pays, e.g. pyproj for the GNSS);
3. 200 copies of the sample (real copies, not hard links: ``--skip-done`` hashes each one):
   a bash loop calling ``check`` once per workspace, against one ``check --workers 2`` call
   over the same 200, against a ``--skip-done`` rerun of that call.

Each round runs every command once, in turn, so a slow spell of the shared machine hits
them alike; figures are medians over the rounds with their range, and each ratio is the
median of the per-round ratios. Beside the wall time, the CPU time of the single calls
(user + system of the child) is shown: on a machine whose cores are busy with other work,
wall time includes waiting for a core, CPU time does not. The targets (issue 14) are on
wall time and printed beside the figures; the script exits 1 when one is missed.

The package's bytecode is compiled first (``compileall``, as ``pip install`` does), because
with ``PYTHONDONTWRITEBYTECODE=1`` an editable install would recompile every module on every
call; ``--no-compile`` measures the tree as it is.

    python benchmarks/bench_cli.py [--rounds 9] [--batch-rounds 3] [--workspaces 200] [--workers 2]
"""

from __future__ import annotations

import argparse
import compileall
import csv
import json
import os
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import colmap_holdout
from colmap_holdout.sample import sample_workspace

PYTHON = sys.executable
CLI = str(Path(PYTHON).with_name("colmap-holdout")) if Path(PYTHON).with_name("colmap-holdout").exists() \
    else (shutil.which("colmap-holdout") or "colmap-holdout")
LIBRARY = r"""
import sys, time
from colmap_holdout import CheckParameters, ScoreParameters, check_workspace, load_workspace, score_workspace
from colmap_holdout.sample import sample_workspace
start, cpu = time.perf_counter(), time.process_time()
workspace = load_workspace(sample_workspace())
if sys.argv[1] == "score":
    score_workspace(workspace, ScoreParameters())
else:
    check_workspace(workspace, CheckParameters())
print(time.perf_counter() - start, time.process_time() - cpu)
"""
#: Exit codes of a ``check`` that ran: its verdict (0 PASS, 1 FAIL, 5 UNVERIFIED; the sample's 3D points are
#: UNVERIFIED, exit 5). Anything else (2 bad input, 70 internal error, ...) means the benchmark cannot run.
VERDICT_CODES = (0, 1, 5)
TARGET_HELP = 1.5
TARGET_SINGLE = 1.5
TARGET_SPEEDUP = 1.8
TARGET_SKIP_DONE_S = 2.0


def timed(command: Sequence[str], cwd: Path, expect: Callable[[int], bool] = lambda code: code == 0) \
        -> tuple[float, float]:
    """Wall time and CPU time (user + system, its children included) of one fresh process, output discarded."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    code = subprocess.run(list(command), cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if not expect(code):
        raise SystemExit(f"{shlex.join(command)} exited {code}")
    return elapsed, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def expected_codes(command: Sequence[str]) -> Callable[[int], bool]:
    """What counts as a run of ``command``: a verdict for ``check`` (also inside a bash command), else exit 0."""
    if "check" in command or any(" check " in part for part in command):
        return lambda code: code in VERDICT_CODES
    return lambda code: code == 0


def wall(command: Sequence[str], cwd: Path) -> float:
    """Wall time of one fresh process."""
    return timed(command, cwd, expected_codes(command))[0]


def library_time(which: str, cwd: Path) -> tuple[float, float]:
    """The library call's own wall and CPU time, in a fresh process after its imports."""
    answer = subprocess.run([PYTHON, "-c", LIBRARY, which], cwd=cwd, capture_output=True, text=True, check=True)
    elapsed, used = answer.stdout.strip().splitlines()[-1].split()
    return float(elapsed), float(used)


def spread(values: Sequence[float]) -> str:
    """Median and range."""
    return f"{statistics.median(values):7.3f} s  ({min(values):.3f}-{max(values):.3f})"


def ratio_line(label: str, ratios: Sequence[float], target: float, higher_is_better: bool = False) -> bool:
    """Print the median per-round ratio against its target; True when met."""
    middle = statistics.median(ratios)
    met = middle >= target if higher_is_better else middle <= target
    sign = ">=" if higher_is_better else "<="
    print(f"  {label:46s} {middle:6.2f}x  (rounds {min(ratios):.2f}-{max(ratios):.2f})  "
          f"target {sign} {target}x: {'met' if met else 'MISSED'}")
    return met


def bench_single(scratch: Path, rounds: int) -> bool:
    """Start-up and the sample commands against the floor (and the library time)."""
    commands: dict[str, list[str]] = {
        "floor: python -c 'import pycolmap'": [PYTHON, "-c", "import pycolmap"],
        "colmap-holdout --help": [CLI, "--help"],
        "score --sample": [CLI, "score", "--sample"],
        "score --sample -q": [CLI, "score", "--sample", "-q"],
        "check --sample": [CLI, "check", "--sample"],
        "check --sample -q": [CLI, "check", "--sample", "-q"],
    }
    times: dict[str, list[float]] = {name: [] for name in commands}
    cpu: dict[str, list[float]] = {name: [] for name in commands}
    library: dict[str, list[float]] = {"score": [], "check": []}
    library_cpu: dict[str, list[float]] = {"score": [], "check": []}
    for command in commands.values():  # warm the page cache
        wall(command, scratch)
    for _ in range(rounds):
        for name, command in commands.items():
            elapsed, used = timed(command, scratch, expected_codes(command))
            times[name].append(elapsed)
            cpu[name].append(used)
        for which in library:
            elapsed, used = library_time(which, scratch)
            library[which].append(elapsed)
            library_cpu[which].append(used)
    print(f"\nsingle calls ({rounds} rounds, fresh processes, output to /dev/null): wall time, then CPU time")
    for name, values in times.items():
        print(f"  {name:46s} {spread(values)}   CPU {spread(cpu[name])}")
    for which, values in library.items():
        print(f"  {'library: load_workspace + ' + which + '_workspace':46s} {spread(values)}   "
              f"CPU {spread(library_cpu[which])}")
    floor_name = "floor: python -c 'import pycolmap'"
    floor = times[floor_name]
    met = ratio_line("--help / floor", [h / f for h, f in zip(times["colmap-holdout --help"], floor, strict=True)],
                     TARGET_HELP)
    for which in ("score", "check"):
        for suffix in ("", " -q"):
            name = f"{which} --sample{suffix}"
            ratios = [t / (f + lib) for t, f, lib in zip(times[name], floor, library[which], strict=True)]
            ok = ratio_line(f"{name} / (floor + library)", ratios, TARGET_SINGLE)
            cpu_ratios = [t / (f + lib) for t, f, lib in zip(cpu[name], cpu[floor_name], library_cpu[which],
                                                             strict=True)]
            print(f"  {'  the same in CPU time':46s} {statistics.median(cpu_ratios):6.2f}x  "
                  f"(rounds {min(cpu_ratios):.2f}-{max(cpu_ratios):.2f})")
            if which == "score" and suffix == "":
                met &= ok
    return met


def make_copies(root: Path, count: int) -> list[Path]:
    """``count`` real copies of the bundled sample (database and model)."""
    source = sample_workspace()
    folders = []
    for index in range(count):
        folder = root / f"flight{index:04d}"
        shutil.copytree(source, folder)
        folders.append(folder)
    return folders


def summary_counts(path: Path) -> tuple[dict[str, int], int]:
    """Verdict counts and reused rows of a summary CSV."""
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["verdict"]] = counts.get(row["verdict"], 0) + 1
    return counts, sum(row["reused"] == "True" for row in rows)


def sample_verdict(scratch: Path) -> str:
    """The verdict ``check --sample`` gives (every copy of the sample must get the same)."""
    answer = subprocess.run([CLI, "check", "--sample", "-q", "--json", "-"], cwd=scratch, capture_output=True,
                            text=True)
    if answer.returncode not in VERDICT_CODES:
        raise SystemExit(f"check --sample exited {answer.returncode}: {answer.stderr.strip()}")
    return str(json.loads(answer.stdout)["summary"]["verdict"])


def bench_batch(scratch: Path, count: int, workers: int, rounds: int, loop: bool = True) -> bool:
    """A bash loop of ``check`` against one ``--workers`` call against a ``--skip-done`` rerun.

    CPU time is shown for the loop and the rerun, whose work is all in processes that are
    waited for; the pool's workers are children of the fork server, whose CPU time is not
    reliably reported to this process.
    """
    verdict = sample_verdict(scratch)
    root = scratch / "deliveries"
    root.mkdir()
    started = time.perf_counter()
    make_copies(root, count)
    size = sum(f.stat().st_size for f in root.rglob("*") if f.is_file()) / 1e9
    print(f"\n{count} copies of the sample ({size:.2f} GB, made in {time.perf_counter() - started:.1f} s); "
          f"{rounds} rounds; each check's verdict: {verdict}")
    each = (f"for w in deliveries/*/; do {shlex.quote(CLI)} check \"$w\" -q; "
            "c=$?; case $c in 0|1|5) ;; *) exit $c;; esac; done")
    batch = f"{shlex.quote(CLI)} check deliveries/*/ --workers {workers} -q --summary summary.csv --force"
    commands = {
        "bash loop: check per workspace": ["bash", "-c", each],
        f"check --workers {workers} (one call)": ["bash", "-c", batch],
        f"check --workers {workers} --skip-done (rerun)": ["bash", "-c", batch + " --skip-done"],
    }
    if not loop:
        del commands["bash loop: check per workspace"]
    for name, command in commands.items():
        print(f"  {name}: {command[-1]}")
    times: dict[str, list[float]] = {name: [] for name in commands}
    cpu: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(rounds):
        for name, command in commands.items():
            for result in root.glob("*/holdout_check.json"):
                if "skip-done" not in name:
                    result.unlink()  # every check computes afresh; the rerun reuses the batch's results
            elapsed, used = timed(command, scratch, expected_codes(command))
            times[name].append(elapsed)
            cpu[name].append(used)
            counts, reused = summary_counts(scratch / "summary.csv") if "loop" not in name else ({}, 0)
            if "skip-done" in name and reused != count:
                raise SystemExit(f"--skip-done reused {reused} of {count} workspaces")
            if counts and counts != {verdict: count}:
                raise SystemExit(f"verdicts {counts}, expected the sample's {verdict} for all {count}")
    for name, values in times.items():
        used = "" if "one call" in name else f"   CPU {spread(cpu[name])}"
        print(f"  {name:46s} {spread(values)}  ({statistics.median(values) / count * 1000:.0f} ms per workspace)"
              f"{used}")
    names = list(commands)
    met = True
    if loop:
        speedups = [loop_s / batch_s for loop_s, batch_s in zip(times[names[0]], times[names[1]], strict=True)]
        met = ratio_line(f"speed-up of --workers {workers} over the loop", speedups, TARGET_SPEEDUP,
                         higher_is_better=True)
    skip = statistics.median(times[names[-1]])
    skip_met = skip <= TARGET_SKIP_DONE_S
    print(f"  {'--skip-done rerun of ' + str(count):46s} {skip:6.2f} s  target <= {TARGET_SKIP_DONE_S:g} s: "
          f"{'met' if skip_met else 'MISSED'}")
    return met and skip_met


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=9, help="rounds of the single calls")
    parser.add_argument("--batch-rounds", type=int, default=3, help="rounds of the 200-workspace runs")
    parser.add_argument("--workspaces", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-batch", action="store_true", help="only the single calls")
    parser.add_argument("--skip-single", action="store_true", help="only the 200-workspace runs")
    parser.add_argument("--no-loop", action="store_true", help="leave the bash loop out of the 200-workspace runs")
    parser.add_argument("--no-compile", action="store_true", help="do not compile the package's bytecode first")
    args = parser.parse_args()
    package = Path(colmap_holdout.__file__).parent
    if not args.no_compile:
        compileall.compile_dir(package, quiet=1)
        print(f"compiled the bytecode of {package} (as pip install does)")
    else:
        flag = os.environ.get("PYTHONDONTWRITEBYTECODE", "")
        print(f"bytecode of {package} as it is (PYTHONDONTWRITEBYTECODE={flag})")
    print(f"{CLI}; python {sys.version.split()[0]}; {os.cpu_count()} cores; "
          f"load average {os.getloadavg()[0]:.2f} at the start")
    with tempfile.TemporaryDirectory(prefix="bench_cli.") as folder:
        scratch = Path(folder)
        met = True if args.skip_single else bench_single(scratch, args.rounds)
        if not args.skip_batch:
            met &= bench_batch(scratch, args.workspaces, args.workers, args.batch_rounds, loop=not args.no_loop)
    print(f"\nload average {os.getloadavg()[0]:.2f} at the end")
    sys.exit(0 if met else 1)


if __name__ == "__main__":
    main()
