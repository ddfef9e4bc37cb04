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


def die_with_parent(sig: int = signal.SIGKILL) -> None:
    """Have this process receive ``sig`` when its parent exits (call first thing in the child)."""
    parent = os.getppid()
    if not (sys.platform.startswith("linux") and _set_pdeathsig(sig)):
        _watch_parent(parent, sig)
    if os.getppid() != parent:  # the parent died before the request took effect
        os.kill(os.getpid(), sig)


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
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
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
