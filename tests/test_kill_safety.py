"""SIGKILL at random moments never leaves an output that looks complete, and a rerun succeeds.

Also: two ``score`` runs at once on one workspace both finish with valid JSON.
"""

from __future__ import annotations

import hashlib
import json
import random
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers import run_cli

KILLS_PER_COMMAND = 6
CLI = [sys.executable, "-m", "colmap_holdout"]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def looks_complete_workspace(folder: Path, record: str) -> bool:
    """A finished output folder: a readable record JSON and a database that passes integrity_check."""
    document = json.loads((folder / record).read_text())
    connection = sqlite3.connect(f"file:{folder / 'database.db'}?mode=ro", uri=True)
    try:
        ok = connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    finally:
        connection.close()
    return bool(document["status"]) and ok


COMMANDS: dict[str, tuple[list[str], str]] = {
    "subsample": (["subsample", "{ws}", "--every", "2", "-o", "{out}", "-q"], "holdout_subsample.json"),
    "corrupt": (["corrupt", "{ws}", "--fraction", "0.5", "--seed", "3", "-o", "{out}", "-q"], "holdout_corrupt.json"),
    "remap": (["remap", "{ws}", "-o", "{out}", "-q", "--threads", "1"], "holdout_stability.json"),
}
#: Mapping 40 images takes seconds a run, and the test makes 13 runs: remap kills a smaller scene
#: (its kill window scales with its own duration, so the kills still land in every phase).
SCENE = {"remap": (16, 300)}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_sigkill_leaves_no_complete_looking_output(command: str, synthetic_workspace: Callable[..., Path],
                                                   tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    workspace = synthetic_workspace(*SCENE.get(command, (40, 600)))
    source_digest = digest(workspace / "database.db")
    template, record = COMMANDS[command]
    rng = random.Random(f"kill:{command}")
    started = time.monotonic()  # one whole run sets the kill window: start-up is 0.3 s, not 1.3 s, since issue 14
    subprocess.run(CLI + [a.format(ws=workspace, out=tmp_path / "timed") for a in template], check=True)
    duration = time.monotonic() - started
    outcomes = []
    for attempt in range(KILLS_PER_COMMAND):
        out = tmp_path / f"out{attempt}"
        args = [a.format(ws=workspace, out=out) for a in template]
        process = subprocess.Popen(CLI + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.2, 0.9) * duration)
        process.send_signal(signal.SIGKILL)
        process.wait()
        finished = out.exists()
        if finished:
            assert looks_complete_workspace(out, record), f"{command}: {out} exists but is incomplete"
        outcomes.append(finished)
        rerun = run_cli(capsys, *args, *(["--force"] if finished else []))  # in this process: no start-up to pay
        assert rerun.code == 0, rerun.stderr
        assert looks_complete_workspace(out, record)
        assert digest(workspace / "database.db") == source_digest
    assert not all(outcomes), f"{command}: every kill came too late to test anything"


def test_sigkill_during_score_keeps_the_previous_result_or_a_complete_new_one(
        synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(60, 800)
    result = workspace / "holdout_score.json"
    rng = random.Random("kill:score")
    command = CLI + ["score", str(workspace), "-q", "--fraction", "0.5"]
    started = time.monotonic()  # one whole run sets the kill window (and leaves a previous result to keep)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    duration = time.monotonic() - started
    for _ in range(KILLS_PER_COMMAND):
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.2, 0.9) * duration)
        process.send_signal(signal.SIGKILL)
        process.wait()
        if result.exists():
            assert json.loads(result.read_text())["status"] == "ok"  # never a truncated file
        leftovers = [p.name for p in workspace.iterdir() if p.name.startswith(".holdout_score.json.")]
        assert all(name.endswith(".tmp") for name in leftovers)  # hidden temporaries only, never the result
    rerun = subprocess.run(CLI + ["score", str(workspace), "-q"], capture_output=True, text=True, check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert json.loads(result.read_text())["summary"]["confidence"] == 1.0


def test_two_concurrent_scores_both_write_valid_json(synthetic_workspace: Callable[..., Path]) -> None:
    workspace = synthetic_workspace(60, 800)
    runs = [subprocess.Popen(CLI + ["score", str(workspace), "-q", "--fraction", "0.5"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for run in runs:
        _, stderr = run.communicate(timeout=120)
        assert run.returncode == 0, stderr
    document = json.loads((workspace / "holdout_score.json").read_text())
    assert document["status"] == "ok" and document["summary"]["confidence"] == 1.0
    assert not list(workspace.glob(".holdout_score.json.*"))


def test_ctrl_c_at_any_moment_is_exit_130_and_one_line(synthetic_workspace: Callable[..., Path]) -> None:
    """SIGINT while the command loads (pycolmap's import included) or runs: exit 130, one line, no traceback.

    A Ctrl-C inside pycolmap's import used to come out as an internal error (exit 70), or as a death
    by SIGINT (-2) after the line was printed; one after the command finished, as a death by SIGINT
    during the interpreter's shutdown. A run that finished before the signal exits 0.
    """
    workspace = synthetic_workspace(30, 400)
    command = CLI + ["score", str(workspace), "-q", "--json", "-"]
    started = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    duration = time.monotonic() - started
    codes = []
    for fraction in (0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.1):
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(fraction * duration)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        codes.append(process.returncode)
        assert process.returncode in (0, 130), (fraction, process.returncode, stderr)
        if process.returncode == 130:
            assert stderr.strip() == "colmap-holdout: error: interrupted", stderr
    assert 130 in codes, codes
