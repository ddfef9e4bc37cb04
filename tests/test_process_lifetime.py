"""No interrupted run leaves a process behind.

- SIGKILL on the parent of ``check --workers 2`` or ``sweep --workers 2``: every process the
  pool started (fork server, workers, their children) is gone 5 s later.
- SIGINT or SIGTERM on ``remap --mapper global`` during mapping: exit 130 within 2 s, no
  staging folder, no child process, no output.

Processes are found by reading ``/proc`` (Linux only).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from colmap_holdout.sample import sample_workspace

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux only)")

CLI = [sys.executable, "-m", "colmap_holdout"]
#: How long the pool's processes may outlive their SIGKILLed owner.
POOL_GRACE_S = 5.0
#: How long ``remap --mapper global`` may take to exit after SIGINT or SIGTERM.
INTERRUPT_LIMIT_S = 2.0


def proc_stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of a live process, None when it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return fields[0], int(fields[1])


def alive(pid: int) -> bool:
    """True while ``pid`` runs (a zombie waiting for its reaper counts as gone)."""
    stat = proc_stat(pid)
    return stat is not None and stat[0] not in ("Z", "X")


def descendants(root: int) -> set[int]:
    """Every live process below ``root``."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            stat = proc_stat(int(entry.name))
            if stat is not None and stat[0] not in ("Z", "X"):
                parents[int(entry.name)] = stat[1]
    found: set[int] = set()
    frontier = {root}
    while frontier:
        frontier = {pid for pid, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def wait_for(condition: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


def sample_copies(folder: Path, count: int) -> list[Path]:
    """``count`` private copies of the bundled sample workspace."""
    source = sample_workspace()
    copies = []
    for index in range(count):
        target = folder / f"flight{index:02d}"
        shutil.copytree(source, target)
        copies.append(target)
    return copies


def assert_pool_dies_with_its_owner(args: list[str], workers_busy: Callable[[set[int]], bool],
                                    cwd: Path) -> None:
    """Start ``args``, SIGKILL it once ``workers_busy(descendants)``, and find every descendant gone."""
    owner = subprocess.Popen(CLI + args, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        pool: set[int] = set()

        def busy() -> bool:
            pool.update(descendants(owner.pid))
            assert owner.poll() is None, "the command finished before its pool could be killed: give it more work"
            return workers_busy(descendants(owner.pid))

        wait_for(busy, 120, "the pool's workers")
        pool.update(descendants(owner.pid))
        owner.kill()
        owner.wait()
        time.sleep(POOL_GRACE_S)
        left = sorted(pid for pid in pool if alive(pid))
        assert not left, f"still running {POOL_GRACE_S} s after SIGKILL: {[(p, cmdline(p)) for p in left]}"
    finally:
        if owner.poll() is None:
            owner.kill()
            owner.wait()
        for pid in descendants(owner.pid):
            os.kill(pid, signal.SIGKILL)


def at_least_two_workers(pool: set[int]) -> bool:
    """The fork server and two workers forked from it are up (they all carry the server's command line)."""
    return sum("multiprocessing.forkserver" in cmdline(pid) for pid in pool) >= 3


def test_sigkill_on_check_workers_leaves_no_process(tmp_path: Path) -> None:
    copies = sample_copies(tmp_path, 40)  # about 0.3 s each: the batch runs for several seconds
    listing = tmp_path / "deliveries.txt"
    listing.write_text("".join(f"{c}\n" for c in copies))
    args = ["check", "--from-file", str(listing), "--workers", "2", "--summary", str(tmp_path / "s.csv"), "-q"]
    assert_pool_dies_with_its_owner(args, at_least_two_workers, tmp_path)


def test_sigkill_on_sweep_workers_leaves_no_process(tmp_path: Path) -> None:
    (workspace,) = sample_copies(tmp_path, 1)
    args = ["sweep", str(workspace), "--mode", "corruption", "--levels", "0.6,0.8", "--workers", "2",
            "-o", str(tmp_path / "sweep"), "-q"]  # two corrupted maps: each takes tens of seconds
    assert_pool_dies_with_its_owner(args, at_least_two_workers, tmp_path)


def global_child_of(pid: int) -> int | None:
    """The pid of the global mapper's child process below ``pid``, if it has started."""
    for child in descendants(pid):
        if "colmap_holdout.remap.global_child" in cmdline(child):
            return child
    return None


@pytest.mark.parametrize("how", ["SIGINT to the process group (Ctrl-C)", "SIGTERM to the command"])
def test_interrupted_global_mapper_exits_130_and_leaves_nothing(how: str, tmp_path: Path) -> None:
    (workspace,) = sample_copies(tmp_path, 1)
    output = tmp_path / "remapped"
    command = subprocess.Popen(CLI + ["remap", str(workspace), "--mapper", "global", "-o", str(output), "-q"],
                               cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               start_new_session=True)
    try:
        wait_for(lambda: global_child_of(command.pid) is not None or command.poll() is not None, 60,
                 "the global mapper's child process")
        child = global_child_of(command.pid)
        assert child is not None, "remap finished before its mapping child was seen"
        time.sleep(1.0)  # inside pycolmap's global mapping, which returns to Python only between stages
        assert alive(child), "the mapping finished before the interrupt: use a larger workspace"
        sent = time.monotonic()
        if how.startswith("SIGINT"):
            os.killpg(command.pid, signal.SIGINT)
        else:
            command.send_signal(signal.SIGTERM)
        command.wait(timeout=30)
        took = time.monotonic() - sent
    finally:
        if command.poll() is None:
            os.killpg(command.pid, signal.SIGKILL)
            command.wait()
    stderr = command.stderr.read().decode() if command.stderr else ""
    assert command.returncode == 130, stderr
    assert took <= INTERRUPT_LIMIT_S, f"exit took {took:.2f} s"
    assert not alive(child), "the mapping child outlived its parent"
    assert not output.exists(), "an interrupted remap left an output"
    assert sorted(p.name for p in tmp_path.iterdir()) == [workspace.name], "a staging folder was left behind"


def test_a_failing_global_mapper_child_reports_its_error(tmp_path: Path) -> None:
    from colmap_holdout.remap.mapping import MappingSettings, run_mapping

    (tmp_path / "database.db").write_bytes(b"not a database")
    with pytest.raises(RuntimeError, match="global mapping failed: "):
        run_mapping(tmp_path / "database.db", tmp_path / "sparse", MappingSettings(mapper="global"))
    assert not [p for p in (tmp_path / "sparse").iterdir() if p.name.isdigit()]


def test_the_fork_server_guard_does_nothing_outside_the_fork_server() -> None:
    from colmap_holdout.io.lifetime import imported_by_fork_server

    assert not imported_by_fork_server()
