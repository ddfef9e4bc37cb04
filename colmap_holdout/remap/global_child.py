"""The global mapper in a child process: ``python -m colmap_holdout.remap.global_child``.

pycolmap's ``global_mapping`` returns to Python only between its stages and takes no
cancellation token, so the process that runs it cannot answer Ctrl-C promptly. The parent
(:func:`colmap_holdout.remap.mapping.run_global_mapping`) starts this module, sends it the
job as one JSON document on standard input, and kills it when it is interrupted. The child
writes the models into ``output/N`` as pycolmap does, and an error as one line into the
job's ``error_file``; it dies with its parent.
"""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Any

from colmap_holdout.errors import describe
from colmap_holdout.io.lifetime import die_with_parent


def run_job(job: dict[str, Any]) -> None:
    """Run one global mapping described by ``job`` (see ``run_global_mapping``)."""
    import pycolmap

    from colmap_holdout.remap.mapping import MappingSettings, global_pipeline_options

    pycolmap.logging.minloglevel = int(job["log_level"])
    settings = MappingSettings(mapper="global", seed=int(job["seed"]), num_threads=int(job["num_threads"]))
    image_path = Path(job["image_path"]) if job["image_path"] is not None else None
    options = global_pipeline_options(settings, job["image_names"], image_path)
    pycolmap.global_mapping(job["database"], job["images"], job["output"], options=options)


def main() -> int:
    """Read the job, run it, and exit 0, or 1 with the error written to ``error_file``."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # a Ctrl-C reaches the whole process group: go at once
    job = json.loads(sys.stdin.read())
    try:
        run_job(job)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises it as its own error
        Path(job["error_file"]).write_text(describe(exc))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
