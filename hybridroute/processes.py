"""Worker processes shared by ``report`` and ``family``: how many cores, the start method, and
workers that exit when their caller dies.

Processes, not threads: the symbolic time bounds use SIGALRM (:mod:`hybridroute.timebox`), which
is delivered only to a process's main thread, and sympy and the scipy integrators hold the GIL.
Workers come from a ``forkserver`` that has imported the modules they need once: each worker then
starts in milliseconds and inherits no state from the caller (no threads, no open files). Where
there is no forkserver (Windows), workers are spawned. This module imports no library.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Sequence


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def context(preload: Sequence[str]) -> multiprocessing.context.BaseContext:
    """A forkserver context whose server imports ``preload`` once (spawn where there is none).

    The forkserver is one per process: the first pool to start it fixes its preload.
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(preload))
        return ctx
    return multiprocessing.get_context("spawn")


def prestart(preload: Sequence[str]) -> None:
    """Start the forkserver of :func:`context` now, without waiting for it to import ``preload``.

    A pool's first worker waits for the server's imports (heyoka's engine: 0.5–1 s); started
    while the caller still reads and compiles its spec, the server is ready by the time the
    pool needs it. Nothing happens where there is no forkserver, or when it already runs."""
    ctx = context(preload)
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def running(pid: int) -> bool:
    """Whether process ``pid`` exists and has not exited (a zombie has)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True  # no /proc: os.kill said it exists


def exit_with(caller: int) -> None:
    """In a worker: exit when ``caller`` (the process that started the pool) is gone, e.g. killed
    with SIGKILL, instead of waiting forever for work that will never come.

    The caller is watched by pid, not as the parent: a forkserver's workers are its children, and
    they hold the pipe whose closing would end the forkserver, so neither would ever notice.
    """

    def watch() -> None:
        while running(caller):
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="hybridroute-caller-watch", daemon=True).start()


def stop_helpers() -> None:
    """Stop multiprocessing's forkserver and resource tracker now. Both would otherwise outlive the
    batch by up to a second, still running in its process group when the command has exited
    (a CI runner that waits for the group, or counts its processes, sees them)."""
    import importlib

    for module, name in (("multiprocessing.forkserver", "_forkserver"),
                         ("multiprocessing.resource_tracker", "_resource_tracker")):
        stop = getattr(getattr(importlib.import_module(module), name, None), "_stop", None)
        if stop is None:  # pragma: no cover - private API of CPython 3.10-3.13
            continue
        try:
            stop()
        except (OSError, ChildProcessError, AssertionError):  # already gone
            pass


__all__ = ["context", "default_jobs", "exit_with", "running", "stop_helpers"]
