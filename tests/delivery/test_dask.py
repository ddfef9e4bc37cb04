"""``check --dask-scheduler``: a LocalCluster on loopback (2 worker processes) gives the local run's results."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_batch import sample_copies
from test_check import SAMPLE_OOS_RMSE_M
from tolerance import assert_same_data

from colmap_holdout.accuracy.options import ReferenceOptions
from colmap_holdout.delivery.batch import CheckJob, Target, run_batch
from colmap_holdout.delivery.check import OUTPUT_NAME, CheckParameters
from colmap_holdout.io.parallel import DASK_CONNECT_TIMEOUT_S, DaskExecutor, InlineExecutor

#: One xdist worker runs this module, so its module-scoped fixtures are built once.
pytestmark = pytest.mark.xdist_group("dask")

distributed = pytest.importorskip("distributed", reason="dask.distributed not installed (the 'dask' extra)")


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    """The address of a 2-worker LocalCluster on 127.0.0.1 (separate processes, no dashboard)."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, protocol="tcp") as cluster:
        yield cluster.scheduler_address


def test_dask_results_identical_to_local(scheduler: str, tmp_path: Path) -> None:
    folders = sample_copies(tmp_path / "local", 4) + sample_copies(tmp_path / "dask", 4)
    for group in (folders[:4], folders[4:]):
        (group[2] / "sparse" / "0" / "points3D.bin").write_bytes(b"")
    params = CheckParameters(tolerance_m=0.45, tolerance_given=True,
                             # bundle adjustment may differ in the last bits between runs
                             options=ReferenceOptions(depth_profile=False))

    def jobs(group: list[Path]) -> list[CheckJob]:
        return [CheckJob(Target(folder, folder / OUTPUT_NAME), params) for folder in group]

    local = run_batch(jobs(folders[:4]), InlineExecutor())
    remote = run_batch(jobs(folders[4:]), DaskExecutor(scheduler))
    assert [r.verdict for r in remote] == ["ERROR", "FAIL", "FAIL", "FAIL"]
    assert "truncated model file" in (remote[0].error or "")

    def same(row: object, root: Path) -> dict[str, object]:
        data = dict(vars(row))
        for key in ("workspace", "output", "error"):
            if data[key] is not None:
                data[key] = str(data[key]).replace(str(root), "ROOT")
        return data
    assert [same(r, tmp_path / "local") for r in local] == [same(r, tmp_path / "dask") for r in remote]
    for a, b in zip(folders[:4], folders[4:], strict=True):
        if a.joinpath(OUTPUT_NAME).exists():
            left = json.loads(a.joinpath(OUTPUT_NAME).read_text().replace(str(tmp_path / "local"), "ROOT"))
            right = json.loads(b.joinpath(OUTPUT_NAME).read_text().replace(str(tmp_path / "dask"), "ROOT"))
            assert left == right
    assert_same_data(remote[1].oos_rmse_m, SAMPLE_OOS_RMSE_M, "oos_rmse_m")


def test_cli_with_dask(scheduler: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from helpers import run_cli
    sample_copies(tmp_path, 2)
    run = run_cli(capsys, "check", str(tmp_path / "ws*"), "--dask-scheduler", scheduler, "--summary",
                  tmp_path / "s.csv", "--tolerance", "12")
    assert run.code == 0, run.stderr
    assert "batch verdict: PASS (2 PASS)" in run.stdout
    assert (tmp_path / "s.csv").read_text().count("\n") == 3


def test_unreachable_scheduler_is_bad_input(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from helpers import run_cli
    sample_copies(tmp_path, 2)
    started = time.monotonic()
    run = run_cli(capsys, "check", str(tmp_path / "ws*"), "--dask-scheduler", "tcp://127.0.0.1:9",
                  "--dask-timeout", "1")
    assert run.code == 2 and "cannot reach the Dask scheduler" in run.stderr
    assert time.monotonic() - started < DASK_CONNECT_TIMEOUT_S  # --dask-timeout, not the default, was waited
