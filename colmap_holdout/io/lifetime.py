"""Child processes that die with their parent.

A worker or a mapping child must not outlive the process that started it: a SIGKILLed
``check --workers 2`` would otherwise leave its pool running on. On Linux the kernel does it
(``prctl(PR_SET_PDEATHSIG)``), whatever the process is doing, even deep in pycolmap with the
GIL held; elsewhere a daemon thread watches the parent's pid and ends the process when the
parent is gone.

A local pool's workers are forked from a fork server, not from its owner, and each worker
holds the server's liveness pipe open, so neither would see the owner go. The chain is
therefore armed link by link: the fork server dies with the owner (it imports
:mod:`colmap_holdout.io.fork_server_guard` first), and each worker dies with the fork server.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

#: ``PR_SET_PDEATHSIG`` from ``<linux/prctl.h>``.
PR_SET_PDEATHSIG = 1
#: How often the fallback watch looks at the parent (seconds).
WATCH_INTERVAL_S = 0.5


#: The pid of a pool's owner, set before its fork server starts (the server inherits it).
OWNER_ENV = "COLMAP_HOLDOUT_POOL_OWNER"
#: The pid of the fork server, set in the server itself (the workers forked from it inherit it).
SERVER_ENV = "COLMAP_HOLDOUT_FORK_SERVER"


def die_with_parent(sig: int = signal.SIGKILL, expected: int | None = None) -> None:
    """Have this process receive ``sig`` when its parent exits (call first thing in the child).

    ``expected`` is the pid the parent must have: if it is already gone (this process was
    reparented before it got here), ``sig`` comes at once.
    """
    parent = expected if expected is not None else os.getppid()
    if not (sys.platform.startswith("linux") and _set_pdeathsig(sig)):
        _watch_parent(parent, sig)
    if os.getppid() != parent:  # the parent died before the request took effect
        os.kill(os.getpid(), sig)


def mark_pool_owner() -> None:
    """Record this process as the owner of the pool it is about to start (before the fork server starts)."""
    os.environ[OWNER_ENV] = str(os.getpid())


def arm_fork_server() -> None:
    """In the fork server: die with the pool's owner, and tell the workers forked from here who their parent is."""
    owner = os.environ.get(OWNER_ENV)
    die_with_parent(expected=int(owner) if owner else None)
    os.environ[SERVER_ENV] = str(os.getpid())


def die_with_pool_parent() -> None:
    """A pool worker's initializer: die with the fork server (or, spawned, with the owner)."""
    parent = os.environ.get(SERVER_ENV) or os.environ.get(OWNER_ENV)
    die_with_parent(expected=int(parent) if parent else None)


def imported_by_fork_server() -> bool:
    """True when called while multiprocessing's fork server imports its preload modules."""
    from multiprocessing import forkserver

    frame = sys._getframe()
    while frame is not None:
        if frame.f_code is forkserver.main.__code__:
            return True
        frame = frame.f_back  # type: ignore[assignment]
    return False


def _set_pdeathsig(sig: int) -> bool:
    """Ask the Linux kernel for ``sig`` at the parent's death; False if prctl is unavailable."""
    import ctypes  # only in a child process: the command's own start-up never pays for it

    try:  # the process's own symbols, libc's among them: ctypes.util.find_library would start ldconfig
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int, sig: int) -> None:
    """A daemon thread that sends ``sig`` to this process once it is reparented."""
    def watch() -> None:
        stop = threading.Event()
        while not stop.wait(WATCH_INTERVAL_S):
            if os.getppid() != parent:
                os.kill(os.getpid(), sig)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
