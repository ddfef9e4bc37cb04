"""Running independent jobs: in this process, in a local process pool, or on a Dask cluster.

Every executor has one method, :meth:`Executor.run`, which applies a picklable top-level
function to each item and returns one :class:`TaskOutcome` per item, in item order. A job
that raises, or a worker that dies, gives an outcome with ``error`` set; it never stops the
other jobs. ``check`` uses this for its workspaces; a future ``sweep`` uses it for its levels.

Local pools use the ``forkserver`` start method with the library preloaded: workers start
fast (no re-import per worker) and are forked from a clean single-threaded server, never
from the caller (which may hold threads and locks, e.g. a progress bar). The pool dies with
its owner: the fork server asks the kernel for SIGKILL at the owner's death, and every worker
at the fork server's (:mod:`colmap_holdout.io.lifetime`), so a SIGKILLed ``check --workers 2``
leaves no process behind.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

from colmap_holdout.errors import BadInputError, describe
from colmap_holdout.io.lifetime import die_with_pool_parent, mark_pool_owner
from colmap_holdout.meta import install_hint

if TYPE_CHECKING:
    import multiprocessing.context
    from concurrent.futures import Future

T = TypeVar("T")
R = TypeVar("R")
OnDone = Callable[[int, "TaskOutcome[Any]"], None]
#: Imported once by the fork server, so that forked workers start with them loaded.
#: The guard comes first: the server dies with its owner (see :mod:`colmap_holdout.io.lifetime`).
PRELOAD = ["colmap_holdout.io.fork_server_guard", "colmap_holdout.delivery.check", "colmap_holdout.delivery.batch"]
DASK_EXTRA = "dask"
DASK_CONNECT_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class TaskOutcome(Generic[R]):
    """The value of one job, or why there is none."""

    index: int
    value: R | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the job returned a value."""
        return self.error is None


class Executor(Protocol):
    """Applies a function to items, one outcome per item, in item order."""

    description: str
    #: Cores this executor uses on this machine (0: the jobs run on a remote cluster).
    local_cores: int

    def run(self, fn: Callable[[T], R], items: Sequence[T], on_done: OnDone | None = None) -> list[TaskOutcome[R]]:
        """Run ``fn`` on every item; ``on_done(index, outcome)`` is called as each finishes."""
        ...


def _call(fn: Callable[[T], R], item: T, index: int) -> TaskOutcome[R]:
    try:
        return TaskOutcome(index, fn(item))
    except Exception as exc:  # noqa: BLE001 - one job's failure is its outcome, never the batch's
        return TaskOutcome(index, error=describe(exc))


def _notify(on_done: OnDone | None, outcome: TaskOutcome[Any]) -> None:
    if on_done is not None:
        on_done(outcome.index, outcome)


class InlineExecutor:
    """Every job in this process, one after the other (``--workers 1``)."""

    description = "in-process"
    local_cores = 1

    def run(self, fn: Callable[[T], R], items: Sequence[T], on_done: OnDone | None = None) -> list[TaskOutcome[R]]:
        """Run the jobs in order."""
        outcomes = []
        for index, item in enumerate(items):
            outcome = _call(fn, item, index)
            _notify(on_done, outcome)
            outcomes.append(outcome)
        return outcomes


def pool_context() -> multiprocessing.context.BaseContext:
    """A forkserver context with the library preloaded (spawn where forkserver does not exist)."""
    import multiprocessing  # imported here: a single check or score never starts a pool

    mark_pool_owner()
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOAD)
    return context


class ProcessExecutor:
    """A local pool of worker processes (``--workers N``)."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise BadInputError(f"--workers must be at least 1, got {workers}")
        self.workers = workers
        self.description = f"{workers} local worker processes"
        self.local_cores = workers

    def run(self, fn: Callable[[T], R], items: Sequence[T], on_done: OnDone | None = None) -> list[TaskOutcome[R]]:
        """Run the jobs in the pool; jobs lost to a dead worker are retried alone, each in its own process."""
        outcomes: dict[int, TaskOutcome[R]] = {}
        lost = self._pool_run(fn, list(enumerate(items)), self.workers, outcomes, on_done)
        for index in lost:  # a worker died (a crash in native code): isolate the jobs it may have taken down
            self._pool_run(fn, [(index, items[index])], 1, outcomes, on_done, isolated=True)
        return [outcomes[index] for index in range(len(items))]

    @staticmethod
    def _pool_run(fn: Callable[[T], R], jobs: list[tuple[int, T]], workers: int,
                  outcomes: dict[int, TaskOutcome[R]], on_done: OnDone | None, isolated: bool = False) -> list[int]:
        """Run ``jobs``; return the indices lost to a broken pool (recorded as errors when ``isolated``)."""
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        lost: list[int] = []
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)) or 1, mp_context=pool_context(),
                                 initializer=die_with_pool_parent) as pool:
            futures: dict[Future[TaskOutcome[R]], int] = {pool.submit(_call, fn, item, index): index
                                                          for index, item in jobs}
            for future in as_completed(futures):
                index = futures[future]
                try:
                    outcome = future.result()
                except BrokenProcessPool as exc:
                    if not isolated:
                        lost.append(index)
                        continue
                    outcome = TaskOutcome(index, error=f"the worker process died ({describe(exc)})")
                except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
                    outcome = TaskOutcome(index, error=describe(exc))
                outcomes[index] = outcome
                _notify(on_done, outcome)
        return sorted(lost)


class DaskExecutor:
    """An existing Dask cluster (``--dask-scheduler ADDRESS``); needs the ``dask`` extra."""

    def __init__(self, address: str, timeout_s: float = DASK_CONNECT_TIMEOUT_S) -> None:
        self.address = address
        self.timeout_s = timeout_s
        self.description = f"Dask scheduler {address}"
        self.local_cores = 0

    def run(self, fn: Callable[[T], R], items: Sequence[T], on_done: OnDone | None = None) -> list[TaskOutcome[R]]:
        """Submit every job to the cluster and gather the outcomes as they finish."""
        try:
            from distributed import Client
            from distributed import as_completed as dask_completed
        except ImportError:
            raise BadInputError(f"--dask-scheduler needs dask.distributed (the '{DASK_EXTRA}' extra): "
                                f"{install_hint(DASK_EXTRA)}") from None
        try:
            client = Client(self.address, timeout=self.timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise BadInputError(f"cannot reach the Dask scheduler at {self.address}: {describe(exc)}") from exc
        outcomes: dict[int, TaskOutcome[R]] = {}
        try:
            futures = client.map(_call, [fn] * len(items), list(items), list(range(len(items))), pure=False)
            index_of = {future.key: index for index, future in enumerate(futures)}
            for future, value in dask_completed(futures, with_results=True, raise_errors=False):
                index = index_of[future.key]
                if isinstance(value, TaskOutcome):
                    outcome: TaskOutcome[R] = value
                else:
                    outcome = TaskOutcome(index, error=describe(value) if isinstance(value, BaseException)
                                          else f"unexpected result {type(value).__name__}")
                outcomes[index] = outcome
                _notify(on_done, outcome)
        finally:
            client.close()
        return [outcomes[index] for index in range(len(items))]


def make_executor(workers: int = 1, dask_scheduler: str | None = None,
                  dask_timeout_s: float = DASK_CONNECT_TIMEOUT_S) -> Executor:
    """A Dask executor when a scheduler is given (waited for ``dask_timeout_s``), else a process pool, else inline."""
    if dask_scheduler is not None:
        return DaskExecutor(dask_scheduler, dask_timeout_s)
    if workers < 1:
        raise BadInputError(f"--workers must be at least 1, got {workers}")
    return InlineExecutor() if workers == 1 else ProcessExecutor(workers)
