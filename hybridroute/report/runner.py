"""Run many specs, in parallel worker processes.

Processes, not threads: the symbolic time bounds use SIGPROF (:mod:`hybridroute.timebox`), which
is delivered only to a process's main thread, and sympy holds the GIL. Workers come from a
``forkserver`` that has imported sympy, scipy, matplotlib and hybridroute once
(:mod:`hybridroute.report.preload`): each worker then starts in milliseconds, instead of paying
about a second of imports, and inherits no state from the caller (no threads, no open files).
Where there is no forkserver (Windows), workers are spawned. ``jobs=1`` runs in the calling
process, which is then the one whose main thread is bounded.

Results are returned sorted by path, whatever order they finish in.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from hybridroute.processes import context, default_jobs, exit_with, stop_helpers

from .judge import judge
from .outcome import Report, SpecResult
from .worker import evaluate_spec

#: called in the caller's process after each spec: (result, number done, total)
OnResult = Callable[[SpecResult, int, int], None]


def _context() -> multiprocessing.context.BaseContext:
    return context(["hybridroute.report.preload"])


def _exit_with(caller: int, family_jobs: int = 1) -> None:
    """The worker initializer: exit with the caller (:func:`hybridroute.processes.exit_with`), mark
    the process as one that runs specs only, so a hard CPU limit may end it (worker.cpu_limit), and
    give a declared family its share of the jobs (worker.FAMILY_JOBS)."""
    exit_with(caller)
    from . import worker

    worker.IN_POOL = True
    worker.FAMILY_JOBS = family_jobs


def family_share(requested: int, running: int) -> int:
    """Worker processes for the declared family of one spec: ``report --jobs`` divided among the
    specs that run at once (at least 1), so that a report never runs more than ``--jobs``
    processes busy at a time: one spec alone gets every job, two specs with --jobs 2 get one each."""
    return max(1, requested // max(1, running))


def _crashed(path: str, why: str) -> SpecResult:
    message = f"internal error: {why}"
    return SpecResult(path=path, name=os.path.splitext(os.path.basename(path))[0], stage="worker", error=message,
                      cases=judge(expect=None, spec_error=message))


#: evaluates one spec: (path, timeout, plots) -> SpecResult; a module-level function, so that it pickles
Evaluate = Callable[[str, "float | None", bool], SpecResult]


def _pool(jobs: int, family_jobs: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=jobs, mp_context=_context(), initializer=_exit_with,
                               initargs=(os.getpid(), family_jobs))


def _in_pool(paths: Sequence[str], jobs: int, args: tuple[float | None, bool], evaluate: Evaluate,
             done: Callable[[SpecResult], None], family_jobs: int = 1) -> list[str]:
    """Run ``paths`` in one pool; returns the paths left unfinished because a worker died."""
    with _pool(jobs, family_jobs) as pool:
        pending: dict[Future[SpecResult], str] = {pool.submit(evaluate, p, *args): p for p in paths}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    path = pending.pop(fut)
                    try:
                        done(fut.result())
                    except BrokenProcessPool:
                        # A worker died (killed, out of memory, a crash in C code): the pool is gone and
                        # every unfinished spec with it; which one killed it is not known.
                        return sorted([path, *pending.values()])
                    except Exception as exc:  # a result that could not be sent back (pickling)
                        done(_crashed(path, f"{type(exc).__name__}: {exc}"))
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return []


def run_specs(paths: Sequence[str], jobs: int | None = None, timeout: float | None = None, plots: bool = True,
              on_result: OnResult | None = None, evaluate: Evaluate = evaluate_spec) -> Report:
    """Evaluate every spec in ``paths`` (see :func:`hybridroute.report.worker.evaluate_spec`).

    Args:
        paths: spec files.
        jobs: worker processes (None: :func:`default_jobs`); 1 runs in this process.
        timeout: wall-clock seconds allowed per spec (None: no bound).
        plots: whether to draw figures.
        on_result: progress callback, called in this process as each spec finishes.
        evaluate: what is run for each spec (a module-level function; tests replace it).

    Returns:
        the :class:`Report`, sorted by path. A spec's declared family runs on its share of
        ``jobs`` (:func:`family_share`). When a worker dies, the specs it took down with it are
        run again, each in a process of its own, so that only the spec that kills its process gets
        an error row and the batch goes on.
    """
    paths = sorted(paths)
    requested = jobs or default_jobs()
    jobs = min(requested, len(paths)) or 1
    results: list[SpecResult] = []

    def done(result: SpecResult) -> None:
        results.append(result)
        if on_result is not None:
            on_result(result, len(results), len(paths))

    if jobs == 1:
        from . import worker

        saved, worker.FAMILY_JOBS = worker.FAMILY_JOBS, family_share(requested, 1)
        try:
            for p in paths:
                done(evaluate(p, timeout, plots))
        finally:
            worker.FAMILY_JOBS = saved
    else:
        try:
            share = family_share(requested, jobs)
            for path in _in_pool(paths, jobs, (timeout, plots), evaluate, done, share):
                if _in_pool([path], 1, (timeout, plots), evaluate, done, family_share(requested, 1)):
                    done(_crashed(path, "the worker process running this spec died (killed, out of memory, out "
                                        "of CPU time in compiled code, or a crash in compiled code)"))
        finally:
            stop_helpers()
    return Report(tuple(sorted(results, key=lambda r: r.path)))
