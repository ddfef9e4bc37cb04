"""Run every command on a copy of the bundled sample and keep its outputs, normalised.

``python tests/golden/make_golden.py`` rewrites ``tests/golden/outputs/``; the test
``tests/test_golden_outputs.py`` reruns the same commands and compares byte for byte. A
change that alters an output on purpose regenerates them in the same commit, so the diff
shows exactly what changed.
"""

from __future__ import annotations

import csv
import io
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
OUTPUTS = HERE / "outputs"

#: (output file name, command arguments); {ws} is the sample copy, {out} the scratch folder.
#: ``align`` and ``check`` skip the depth profile: its bundle adjustments stop after a number of
#: iterations that can differ by one across CPUs, which no float tolerance absorbs. The profile's
#: figures are tested as properties instead (``tests/accuracy/test_depth.py``).
RUNS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("score.json", ("score", "{ws}", "--output", "{out}/score.json", "-q")),
    ("score_no_barrier.json", ("score", "{ws}", "--no-barrier", "--output", "{out}/score_no_barrier.json", "-q")),
    ("align.json", ("align", "{ws}", "--no-depth-profile", "--output", "{out}/align.json", "-q")),
    ("check.json", ("check", "{ws}", "--tolerance", "10", "--no-depth-profile", "--output", "{out}/check.json",
                    "-q")),
    ("stability.json", ("remap", "{ws}", "--train-only", "--threads", "1", "-o", "{out}/remapped", "-q")),
    ("subsample.json", ("subsample", "{ws}", "--every", "2", "-o", "{out}/sub", "-q")),
    ("corrupt.json", ("corrupt", "{ws}", "--fraction", "0.3", "--seed", "5", "-o", "{out}/cor", "-q")),
    ("graph.json", ("graph", "{ws}", "--output", "{out}/graph.json", "-q")),
    ("sweep_tau.csv", ("sweep", "{ws}", "--mode", "tau", "--levels", "2,3", "-o", "{out}/sweep", "-q")),
    ("stats.json", ("stats", "{out}/sweep/sweep.csv", "--x", "confidence", "--y", "median_rot_err_deg",
                    "--output", "{out}/stats.json", "-q")),
)

#: Where a command writes inside a folder it creates, per output name.
PRODUCED_IN = {
    "stability.json": "remapped/holdout_stability.json",
    "subsample.json": "sub/holdout_subsample.json",
    "corrupt.json": "cor/holdout_corrupt.json",
    "sweep_tau.csv": "sweep/sweep.csv",
}


def normalise(text: str, workspace: Path, scratch: Path) -> str:
    """Replace the run's own folders with placeholders."""
    for folder, name in ((scratch, "<out>"), (workspace, "<ws>")):
        text = text.replace(str(folder.resolve()), name).replace(str(folder), name)
    return re.sub(r'"(elapsed|seconds)[a-z_]*":\s*[0-9.eE+-]+', r'"\1": 0', text)


def blank_runtimes(text: str) -> str:
    """A CSV table with its wall-clock column emptied."""
    rows = list(csv.DictReader(io.StringIO(text)))
    if not rows or "runtime_s" not in rows[0]:
        return text
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows({**row, "runtime_s": ""} for row in rows)
    return buffer.getvalue()


def run_all(executable: list[str], scratch: Path) -> dict[str, str]:
    """Every run's normalised output text, keyed by output name."""
    from colmap_holdout.sample import sample_workspace

    workspace = scratch / "ws"
    shutil.copytree(sample_workspace(), workspace)
    texts: dict[str, str] = {}
    for name, args in RUNS:
        argv = [a.format(ws=workspace, out=scratch) for a in args]
        done = subprocess.run([*executable, *argv], capture_output=True, text=True, check=False)
        if done.returncode not in (0, 1, 5):
            raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {done.stderr}")
        produced = scratch / PRODUCED_IN.get(name, name)
        text = normalise(produced.read_text(), workspace, scratch)
        texts[name] = blank_runtimes(text) if name.endswith(".csv") else text
    return texts


def main() -> None:
    OUTPUTS.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        texts = run_all([sys.executable, "-m", "colmap_holdout"], Path(folder))
    for name, text in texts.items():
        if name.endswith(".json"):
            json.loads(text)
        (OUTPUTS / name).write_text(text)
        print(f"wrote {OUTPUTS / name}")


if __name__ == "__main__":
    main()
